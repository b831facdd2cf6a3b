// The `linework` executable as a user meets it: exit statuses and the first line
// of what it prints for bad input.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

struct CommandResult {
  int status = -1;
  std::string output;  // stdout and stderr together
};

CommandResult run(const std::string& args) {
  const std::string cmd = std::string(LINEWORK_EXE) + " " + args + " 2>&1";
  CommandResult r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf{};
  size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

std::string tempFile(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "linework_cli_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / name;
  std::ofstream(path) << text;
  return path.string();
}

}  // namespace

TEST(Cli, HelpListsTheSubcommands) {
  const CommandResult r = run("--help");
  EXPECT_EQ(r.status, 0);
  for (const char* sub : {"models", "inspect"}) {
    EXPECT_NE(r.output.find(sub), std::string::npos) << sub << " missing from:\n" << r.output;
  }
  const CommandResult m = run("models --help");
  EXPECT_EQ(m.status, 0);
  EXPECT_NE(m.output.find("show"), std::string::npos);
  EXPECT_NE(m.output.find("import"), std::string::npos);
}

TEST(Cli, ShowSummarisesTheDefaultRobotAndScene) {
  const CommandResult robot = run("models show models/robots/lw6_boom/robot.yaml");
  EXPECT_EQ(robot.status, 0) << robot.output;
  EXPECT_NE(robot.output.find("lw6_boom"), std::string::npos) << robot.output;
  const CommandResult scene = run("models show models/scenes/pole_crossarm/environment.yaml");
  EXPECT_EQ(scene.status, 0) << scene.output;
  EXPECT_NE(scene.output.find("Hole_RoadSide_CrossArm"), std::string::npos) << scene.output;
}

TEST(Cli, BadFilesPrintFileAndLineAndExitWith2) {
  // YAML syntax error on line 3.
  const std::string broken = tempFile("broken.yaml", "version: 1\nname: x\narm: [unclosed\n");
  CommandResult r = run("models show " + broken);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(r.output.rfind(broken + ":", 0), 0u) << r.output;
  // Neither kind of DB.
  const std::string neither = tempFile("neither.yaml", "version: 1\nname: x\n");
  r = run("models show " + neither);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.output, neither +
                          ":1:1: neither a Robot DB (no 'arm:' key) nor an Environment DB (no "
                          "'objects:' key)\n");
  // A file that does not exist.
  r = run("models show /nonexistent/robot.yaml");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.output, "/nonexistent/robot.yaml: cannot open file\n");
}

TEST(Cli, BadArgumentsExitWith2) {
  EXPECT_EQ(run("").status, 2);
  EXPECT_EQ(run("no-such-command").status, 2);
  EXPECT_EQ(run("models show").status, 2);
  EXPECT_EQ(run("models import x.obj").status, 2);  // --out is required
}

TEST(Cli, InspectLocatesTheHoleInBothImages) {
  const CommandResult r = run("inspect");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("Hole_RoadSide_CrossArm"), std::string::npos) << r.output;
  // The default set-up is meant to show the hole to both cameras.
  EXPECT_NE(r.output.find("left camera sees the hole at  pixel"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("right camera sees the hole at pixel"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("OUTSIDE"), std::string::npos) << r.output;
}
