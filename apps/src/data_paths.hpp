// Where the bundled data (default Robot DB, Environment DB) is found at run time.
#pragma once

#include <string>

namespace CLI {
class App;
}

namespace linework::apps {

/// Resolves a path relative to Linework's data folder (e.g.
/// "models/robots/lw6_boom/robot.yaml"). Looks in $LINEWORK_DATA_DIR, then in
/// <exe>/../share/linework (an install), then in the source tree the binary was
/// built from. Returns the first that exists, or the source-tree path if none does
/// (so the error message names a real-looking path).
std::string dataFile(const std::string& relative);

/// Adds --robot and --scene to `command`, defaulting to the bundled Robot DB and
/// Environment DB (through dataFile()).
void addRobotAndScene(CLI::App* command, std::string& robot_file, std::string& scene_file);

}  // namespace linework::apps
