// A calibration target spec (calibration/targets.hpp, the --board / --target grammar) as
// the simulator draws it (sim/targets.hpp): its geometry and its texture. Shared by
// `linework dataset synth --target` and `linework calibrate target`.
#pragma once

#include <string>

#include <linework/calibration/targets.hpp>
#include <linework/sim/targets.hpp>

namespace linework::apps {

struct SimTarget {
  calibration::TargetSpec spec;
  sim::TargetGeometry geometry;  ///< board = pattern + the white margin chosen
  sim::ChessboardSpec chessboard;
  sim::AprilGridSpec aprilgrid;
  sim::CircleGridSpec circles;
  /// The sim's texture of the board (the chosen margin included) at pixels_per_m.
  sim::TargetTexture texture(double pixels_per_m) const;
};

/// `spec` drawn with a white margin (white_margin: one square for a chessboard, one gap
/// but at least 20 mm for an AprilGrid, one spacing for a circle grid) or none (the
/// paper's white is the margin). ChArUco boards are not drawn by the simulator: throws
/// std::invalid_argument "WHO: ChArUco boards are not drawn yet (chessboard, aprilgrid and
/// circles are)"; and as the sim's geometry functions for a spec they refuse.
SimTarget simTarget(const calibration::TargetSpec& spec, bool white_margin, const std::string& who);

}  // namespace linework::apps
