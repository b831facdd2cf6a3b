// The `linework` subcommands. Each returns the process exit status; bad user input
// (a file, an argument) is reported by throwing models::ParseError, which main()
// prints as "file:line: message" and turns into exit status 2.
#pragma once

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

}  // namespace linework::apps
