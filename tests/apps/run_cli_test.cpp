// `linework run`, `agent`, `send`, `mmi` as a user runs them: exit status and texts, the
// agents as separate processes on loopback, and the loss of the hardware process.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <thread>

#include <linework/system/run.hpp>

#include "support/cli.hpp"
#include "support/files.hpp"

extern char** environ;

namespace ls = linework::system;
using linework::testing::readText;
using linework::testing::runLinework;
using linework::testing::testTempDir;
using linework::testing::writeText;

namespace {

const char* kFindMoveP =
    "Find/Hole/Hole_RoadSide_CrossArm/Auto\n"
    "MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/1/0/0/0/0/1/0/0/0/0/1/-8.5/0/0/0/1/"
    "FALSE\n";

// A `linework agent ...` process, its output in a file; SIGTERM on destruction.
struct AgentProcess {
  pid_t pid = -1;
  std::string log;
  AgentProcess(const std::string& names, const std::string& config, const std::string& log_file)
      : log(log_file) {
    const std::string cmd = std::string("exec ") + LINEWORK_EXE + " agent " + names + " --config " +
                            config + " > " + log_file + " 2>&1";
    const char* argv[] = {"/bin/sh", "-c", cmd.c_str(), nullptr};
    if (posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ) != 0)
      pid = -1;
  }
  bool waitRunning() const {
    for (int i = 0; i < 600; ++i) {
      if (readText(log).find("running") != std::string::npos) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }
  void kill(int sig) {
    if (pid <= 0) return;
    ::kill(pid, sig);
    int status = 0;
    waitpid(pid, &status, 0);
    pid = -1;
  }
  ~AgentProcess() { kill(SIGTERM); }
};

std::string config(const std::filesystem::path& dir, int port, bool realtime) {
  const std::string path = (dir / "system.yaml").string();
  writeText(path,
            "format: linework-system\nversion: 1\n"
            "task_db: " +
                (dir / "db").string() +
                "\n"
                "bus: {transport: tcp, host: 127.0.0.1, first_port: " +
                std::to_string(port) +
                ", heartbeat_period_s: 0.1, heartbeat_misses: 3}\n"
                "simulation: {perturbation: sim/perturbations/default.yaml, seed: 1, realtime: " +
                (realtime ? "true" : "false") +
                "}\n"
                "out: " +
                (dir / "out").string() + "\n");
  return path;
}

int testPort(int slot) { return 30000 + int(getpid() % 5000) * 6 + slot * 3; }

std::string valueOf(const linework::tasks::CommandRecord& r, const std::string& key) {
  for (const auto& [k, v] : r.values)
    if (k == key) return v;
  return "(none)";
}

}  // namespace

TEST(RunCli, BadSheetRunsNothingAndPrintsEveryError) {
  const auto dir = testTempDir();
  const std::string sheet = (dir / "TaskOrder_Bad.txt").string();
  writeText(sheet,
            "Find/Hole/Hole_RoadSide_CrossArm/Auto\n"
            "MoveQ/RobotArm\n"
            "MoveP/RobotArm/Hole_RoadSide_CrossArm/500/10/100/Position/1/0/0/0/0/1/0/0/0/0/1/-8.5/"
            "0/0/0/1/FALSE\n");
  const auto r = runLinework("run " + sheet + " --out " + (dir / "out").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(r.output,
            sheet +
                ":2:1: unknown command 'MoveQ'; did you mean 'MoveP'? (known: Find, Gripper, "
                "MoveFC, MoveP, MoveVF, MoveVehicle, Wait)\n" +
                sheet +
                ":3:39: MoveP field 4 (velocity): 500 cm/s is out of range (0, 100] cm/s\n" +
                sheet + ": 2 errors; nothing was run\n");
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "report.json"));
}

TEST(RunCli, ASheetNotNamedAsATaskIsRefused) {
  const auto dir = testTempDir();
  const std::string sheet = (dir / "find.txt").string();
  writeText(sheet, "Find/Hole/Hole_RoadSide_CrossArm/Auto\n");
  const auto r = runLinework("run " + sheet + " --out " + (dir / "out").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(r.output, sheet +
                          ": a task sheet is named TaskOrder_<Task>.txt (the Task knowledge DB's "
                          "naming)\n" +
                          sheet + ": 1 error; nothing was run\n");
}

TEST(RunCli, RunWritesTheReportAndExitsZero) {
  const auto dir = testTempDir();
  const std::string sheet = (dir / "TaskOrder_FindMoveP.txt").string();
  writeText(sheet, kFindMoveP);
  const auto r = runLinework("run " + sheet + " --perturb none --out " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(readText(dir / "out" / "report.json"));
  EXPECT_TRUE(j["success"].get<bool>());
  EXPECT_EQ(j["commands"][1]["command"], "MoveP");
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "fig9_strip.png"));
}

// The same task with the agents in two processes on loopback TCP gives the same result as
// in one process: the same seed draws the same truth and the simulation is deterministic.
TEST(AgentProcesses, SameResultAsOneProcess) {
  const auto dir = testTempDir();
  writeText(dir / "db" / "TaskOrder_FindMoveP.txt", kFindMoveP);
  const std::string cfg = config(dir, testPort(0), false);
  AgentProcess planner("TaskPlanner,MotionPlanner,TaskTeachingEditor", cfg,
                       (dir / "planner.log").string());
  AgentProcess hardware("ArmController,VehicleController,VisionSystem,CGDisplay", cfg,
                        (dir / "hardware.log").string());
  ASSERT_TRUE(planner.waitRunning()) << readText(dir / "planner.log");
  ASSERT_TRUE(hardware.waitRunning()) << readText(dir / "hardware.log");
  const auto sent =
      runLinework("send 'Man-machineInterface/TaskInstruction/FindMoveP' --config " + cfg);
  ASSERT_EQ(sent.status, 0) << sent.output;

  ls::RunOptions o;
  o.sheet = (dir / "db" / "TaskOrder_FindMoveP.txt").string();
  o.config.out_dir = (dir / "one").string();
  o.config.seed = 1;
  o.config.pictures = false;
  const ls::RunOutcome one = ls::runTask(o);
  const auto& rec = one.trials.at(0).report.records;
  ASSERT_EQ(rec.size(), 2u);
  for (const auto& [i, key] : std::vector<std::pair<int, std::string>>{
           {0, "error_mm"}, {0, "left_px"}, {1, "true_tip_error_mm"}, {1, "true_tip_error_deg"}}) {
    EXPECT_NE(sent.output.find(key + "=" + valueOf(rec[i], key)), std::string::npos)
        << key << "=" << valueOf(rec[i], key) << " not in:\n"
        << sent.output;
  }
  // The MMI lists the Task knowledge DB and runs the choice read from stdin.
  const auto mmi = runLinework("mmi --config " + cfg + " < /dev/null");
  EXPECT_EQ(mmi.status, 2) << mmi.output;
  EXPECT_NE(mmi.output.find("  1  FindMoveP\n"), std::string::npos) << mmi.output;
  EXPECT_NE(mmi.output.find("mmi: no choice on stdin"), std::string::npos) << mmi.output;
  // Choosing task 1 sends its TaskInstruction; the arm is already 2 cm before the hole, so
  // Find sees it from there and MoveP has (almost) nothing left to do.
  writeText(dir / "choice.txt", "1\n");
  const auto chosen = runLinework("mmi --config " + cfg + " < " + (dir / "choice.txt").string());
  EXPECT_EQ(chosen.status, 0) << chosen.output;
  EXPECT_NE(chosen.output.find("sending Man-machineInterface/TaskInstruction/FindMoveP\n"),
            std::string::npos)
      << chosen.output;
  EXPECT_NE(chosen.output.find("FindMoveP: succeeded"), std::string::npos) << chosen.output;
}

// Killing the hardware process (ArmController and the simulated arm) in the middle of a
// MoveP stops the task at that line, and the report names the lost agent. The simulation
// runs at wall-clock pace so that the 6 s move is still running when the process dies.
TEST(AgentProcesses, LosingTheArmControllerStopsTheTaskNamingIt) {
  const auto dir = testTempDir();
  writeText(dir / "db" / "TaskOrder_SlowMoveP.txt",
            "MoveP/RobotArm/Hole_RoadSide_CrossArm/1/10/100/Position/1/0/0/0/0/1/0/0/0/0/1/-8.5/0/"
            "0/0/1/FALSE\nWait/10\n");
  const std::string cfg = config(dir, testPort(1), true);
  AgentProcess planner("TaskPlanner,MotionPlanner,TaskTeachingEditor", cfg,
                       (dir / "planner.log").string());
  AgentProcess hardware("ArmController,VehicleController,VisionSystem,CGDisplay", cfg,
                        (dir / "hardware.log").string());
  ASSERT_TRUE(planner.waitRunning()) << readText(dir / "planner.log");
  ASSERT_TRUE(hardware.waitRunning()) << readText(dir / "hardware.log");
  linework::testing::CliResult sent;
  std::thread sender([&] {
    sent = runLinework("send 'Man-machineInterface/TaskInstruction/SlowMoveP' --config " + cfg);
  });
  // Wait until the ArmController logs that the move runs (it lasts about 5 s of wall time
  // from then on, paced to the clock), then one more second, and kill it mid-move.
  for (int k = 0; k < 600; ++k) {
    if (readText(dir / "hardware.log").find("ControlMoveP: executing") != std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_NE(readText(dir / "hardware.log").find("ControlMoveP: executing"), std::string::npos)
      << readText(dir / "hardware.log");
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  hardware.kill(SIGKILL);
  sender.join();
  EXPECT_EQ(sent.status, 1) << sent.output;
  const std::string sheet = (dir / "db" / "TaskOrder_SlowMoveP.txt").string();
  EXPECT_NE(sent.output.find(sheet + ":1: MoveP failed: lost agent ArmController during "
                                     "ControlMoveP: "),
            std::string::npos)
      << sent.output;
  EXPECT_NE(sent.output.find("2 Wait"), std::string::npos) << sent.output;
  EXPECT_NE(sent.output.find("skipped"), std::string::npos) << sent.output;
}
