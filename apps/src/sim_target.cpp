#include "sim_target.hpp"

#include <algorithm>
#include <stdexcept>

namespace linework::apps {

namespace lc = linework::calibration;
namespace ls = linework::sim;

ls::TargetTexture SimTarget::texture(double pixels_per_m) const {
  switch (spec.kind) {
    case lc::TargetKind::kChessboard:
      return ls::chessboardTexture(chessboard, pixels_per_m);
    case lc::TargetKind::kAprilGrid:
      return ls::aprilGridTexture(aprilgrid, pixels_per_m);
    default:
      return ls::circleGridTexture(circles, pixels_per_m);
  }
}

SimTarget simTarget(const lc::TargetSpec& s, bool white_margin, const std::string& who) {
  SimTarget t;
  t.spec = s;
  switch (s.kind) {
    case lc::TargetKind::kChessboard:
      t.chessboard = {s.cols, s.rows, s.size_m, white_margin ? s.size_m : 0.0};
      t.geometry = ls::chessboardGeometry(t.chessboard);
      break;
    case lc::TargetKind::kAprilGrid:
      t.aprilgrid.tag_cols = s.cols;
      t.aprilgrid.tag_rows = s.rows;
      t.aprilgrid.tag_size_m = s.size_m;
      t.aprilgrid.tag_spacing = s.spacing;
      t.aprilgrid.first_id = s.first_id;
      t.aprilgrid.border_bits = s.border_bits;
      t.aprilgrid.margin_m = white_margin ? std::max(0.02, s.spacing * s.size_m) : 0.0;
      t.geometry = ls::aprilGridGeometry(t.aprilgrid);
      break;
    case lc::TargetKind::kCircleGrid:
      t.circles = {s.cols,    s.rows,       s.size_m,
                   s.spacing, s.asymmetric, white_margin ? s.size_m : 0.0};
      t.geometry = ls::circleGridGeometry(t.circles);
      break;
    case lc::TargetKind::kCharuco:
      throw std::invalid_argument(who +
                                  ": ChArUco boards are not drawn yet (chessboard, aprilgrid and "
                                  "circles are)");
  }
  return t;
}

}  // namespace linework::apps
