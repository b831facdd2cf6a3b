#include "data_paths.hpp"

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <filesystem>

namespace linework::apps {

std::string dataFile(const std::string& relative) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (const char* env = std::getenv("LINEWORK_DATA_DIR")) {
    const fs::path p = fs::path(env) / relative;
    if (fs::exists(p, ec)) return p.string();
  }
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path p = exe.parent_path().parent_path() / "share" / "linework" / relative;
    if (fs::exists(p, ec)) return p.string();
  }
  return (fs::path(LINEWORK_SOURCE_DIR) / relative).string();
}

namespace {
constexpr const char* kDefaultRobot = "models/robots/lw6_boom/robot.yaml";
constexpr const char* kDefaultScene = "models/scenes/pole_crossarm/environment.yaml";
}  // namespace

void addRobotAndScene(CLI::App* command, std::string& robot_file, std::string& scene_file) {
  robot_file = dataFile(kDefaultRobot);
  scene_file = dataFile(kDefaultScene);
  command->add_option("--robot", robot_file, "Robot DB")->capture_default_str();
  command->add_option("--scene", scene_file, "Environment DB")->capture_default_str();
}

}  // namespace linework::apps
