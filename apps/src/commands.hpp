// The `linework` subcommands. Each returns the process exit status; bad user input
// (a file, an argument) is reported by throwing models::ParseError, which main()
// prints as "file:line: message" and turns into exit status 2.
#pragma once

#include <cstdint>
#include <string>

namespace linework::apps {

/// `linework models show FILE`: a readable summary of a Robot DB or Environment DB.
int modelsShow(const std::string& file);

struct ImportArgs {
  std::string input;
  std::string out_dir;
  double unit_scale = 1.0;  ///< File units to metres (0.001 for mm).
  bool merge = false;
  bool overwrite = false;
};
/// `linework models import FILE --out DIR`: CAD file to .obj/.stl/.cao + DB snippet.
int modelsImport(const ImportArgs& args);

struct InspectArgs {
  std::string robot_file;
  std::string scene_file;
  std::string feature = "Hole_RoadSide_CrossArm";
};
/// `linework inspect`: loads robot, scene and stereo calibration together and reports
/// where the target feature is relative to the tool and in each camera image.
int inspect(const InspectArgs& args);

struct RenderArgs {
  std::string robot_file;
  std::string scene_file;
  std::string view;     ///< overview | left | right; empty: overview unless eye/look_at
  std::string eye;      ///< "x,y,z", metres in the world frame (with look_at)
  std::string look_at;  ///< "x,y,z", metres in the world frame (with eye)
  int width_px = 0;     ///< 0: the view's default (1280, or the calibrated size)
  int height_px = 0;    ///< 0: the view's default (960, or the calibrated size)
  double fov_deg = 0;   ///< Vertical field of view of overview/free views; 0: 45 deg
  std::string out;      ///< PNG file
};
/// `linework render`: the simulated robot and scene rendered from a view to a PNG.
int render(const RenderArgs& args);

struct SynthArgs {
  std::string robot_file;
  std::string scene_file;
  std::string trajectory_file;
  std::string sweep;
  std::string out_dir;
  std::string perturbation_file;
  double frame_rate_hz = 10.0;
  double noise_dn = 1.0;
  bool depth = false;
  bool overwrite = false;
  std::uint64_t seed = 1;
  std::string target;    ///< --target SPEC: a calibration sweep of this target instead
  int views = 30;        ///< --views N of it
  std::string rig_file;  ///< --rig: the rig rendering it ("": the robot's stereo.yaml)
};
/// `linework dataset synth`: simulate, render and write a dataset with ground truth; with
/// --target, a stereo calibration sweep of a target with the true rig beside it.
int datasetSynth(const SynthArgs& args);

/// `linework dataset show DIR`: validate a dataset and summarise it.
int datasetShow(const std::string& dir, bool decode_images);

struct TriangulateArgs {
  std::string calib_file;
  std::string pixels_file;
  std::string out_file;
  std::string method = "optimal";
  double sigma_px = 0.5;
};
/// `linework triangulate`: raw pixel pairs to points with covariance. Exit 1 when a
/// pair could not be triangulated (its line says why).
int triangulate(const TriangulateArgs& args);

}  // namespace linework::apps
