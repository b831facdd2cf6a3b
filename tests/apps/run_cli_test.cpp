// `linework run`, `agent`, `send`, `mmi` as a user runs them: exit status and texts, the
// agents as separate processes on loopback, and the loss of the hardware process.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <vector>

#include <linework/agents/message.hpp>
#include <linework/sim_system/sim_hardware.hpp>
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

std::string config(const std::filesystem::path& dir, int port, bool realtime, int misses = 3) {
  const std::string path = (dir / "system.yaml").string();
  writeText(path,
            "format: linework-system\nversion: 1\n"
            "task_db: " +
                (dir / "db").string() +
                "\n"
                "bus: {transport: tcp, host: 127.0.0.1, first_port: " +
                std::to_string(port) +
                ", heartbeat_period_s: 0.25, heartbeat_misses: " + std::to_string(misses) +
                "}\n"
                "simulation: {perturbation: sim/perturbations/default.yaml, seed: 1, realtime: " +
                (realtime ? "true" : "false") +
                "}\n"
                "out: " +
                (dir / "out").string() + "\n");
  return path;
}

// Three ports per slot, below Linux's ephemeral range (32768-60999 by default), where a
// client connection of a test running alongside may already hold the port.
int testPort(int slot) { return 20000 + int(getpid() % 1400) * 9 + slot * 3; }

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

// The run writes its report and pictures; with --record also a dataset that `linework
// eval` reads, whose Find point error is report.json's Find error_mm (the same |found - true|
// in the world, rounded there to 1 um).
TEST(RunCli, RunWritesTheReportAndTheRecordingAndExitsZero) {
  const auto dir = testTempDir();
  const std::string sheet = (dir / "TaskOrder_FindMoveP.txt").string();
  writeText(sheet, kFindMoveP);
  const std::string rec = (dir / "rec").string();
  const auto r = runLinework("run " + sheet + " --perturb none --out " + (dir / "out").string() +
                             " --record " + rec);
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(readText(dir / "out" / "report.json"));
  EXPECT_TRUE(j["success"].get<bool>());
  EXPECT_EQ(j["commands"][1]["command"], "MoveP");
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "fig9_strip.png"));

  EXPECT_NE(r.output.find("recording: " + rec +
                          " (1 frame, 0 MoveVF samples in movevf/points.csv)\n"
                          "evaluate: linework eval " +
                          rec + " --estimates " + rec + "/estimates --out " + rec + "/eval\n"),
            std::string::npos)
      << r.output;
  const auto ev = runLinework("eval " + rec + " --estimates " + rec + "/estimates --out " +
                              (dir / "eval").string() + " --no-plots");
  ASSERT_EQ(ev.status, 0) << ev.output;
  const auto eval = nlohmann::json::parse(readText(dir / "eval" / "report.json"));
  const double find_mm = j["commands"][0]["results"]["error_mm"].get<double>();
  EXPECT_EQ(eval["points"]["ok"], 1);
  EXPECT_NEAR(eval["points"]["error_mm"]["mean"].get<double>(), find_mm, 5e-4);
  EXPECT_EQ(j["record"]["frames"], 1);
}

// Issue 23: with --log-level off a run prints its result lines and nothing else, on
// stdout or stderr (the libraries' own chatter, ViSP's "> 62 points" of every model load
// among it, goes to the log at debug: vision/src/visp_output.hpp). The lines are the run's
// header, the outcome, one per command, the task's summary and the reports' paths.
TEST(RunCli, LogLevelOffPrintsOnlyTheResultLines) {
  const auto dir = testTempDir();
  const std::string sheet = (dir / "TaskOrder_FindMoveP.txt").string();
  writeText(sheet, kFindMoveP);
  const auto r = runLinework("--log-level off run " + sheet +
                             " --perturb none --no-pictures --out " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::vector<std::string> lines;
  std::istringstream in(r.output);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 7u) << r.output;
  EXPECT_EQ(lines[0].rfind("Running " + sheet + " (2 commands) in simulation", 0), 0u) << lines[0];
  EXPECT_EQ(lines[1].rfind("succeeded (", 0), 0u) << lines[1];
  EXPECT_EQ(lines[2].rfind("  1 Find         succeeded", 0), 0u) << lines[2];
  EXPECT_EQ(lines[3].rfind("  2 MoveP        succeeded", 0), 0u) << lines[3];
  EXPECT_EQ(lines[4].rfind("FindMoveP: succeeded (2 commands, ", 0), 0u) << lines[4];
  EXPECT_EQ(lines[5], "report: " + (dir / "out" / "report.json").string());
  EXPECT_EQ(lines[6], "page: " + (dir / "out" / "report.html").string());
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
  o.hardware = linework::sim_system::simHardwareFactory();
  const ls::RunOutcome one = ls::runTask(o);
  const auto& rec = one.trials.at(0).report.records;
  ASSERT_EQ(rec.size(), 2u);
  for (const auto& [i, key] : std::vector<std::pair<int, std::string>>{
           // What the controller measured (the truth observer's true_* figures are added
           // by the run harness only, not to a TaskInstruction sent over the bus).
           {0, "sigma_mm"},
           {0, "left_px"},
           {1, "path_length_mm"},
           {1, "model_final_error_mm"}}) {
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
  // Find sees it from there and MoveP has (almost) nothing left to do. The next line, '?',
  // asks the TaskPlanner for its state while the task runs (Idle, Running: it depends on
  // when the TaskInstruction arrives, so only the reply's start is checked).
  writeText(dir / "choice.txt", "1\n?\n");
  const auto chosen = runLinework("mmi --config " + cfg + " < " + (dir / "choice.txt").string());
  EXPECT_EQ(chosen.status, 0) << chosen.output;
  EXPECT_NE(chosen.output.find("sending Man-machineInterface/TaskInstruction/FindMoveP\n"),
            std::string::npos)
      << chosen.output;
  EXPECT_NE(chosen.output.find("FindMoveP: succeeded"), std::string::npos) << chosen.output;
  EXPECT_NE(chosen.output.find("\nTaskPlanner/Status/status/"), std::string::npos) << chosen.output;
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

// ---------------------------------------------------------------------------------------
// `linework run --record` and task control with `linework send`.

// (The other refusals, a file, a folder that cannot be made, an unfinished recording:
// system_test, SystemRecord.)
TEST(RunCli, BadRecordFoldersAreRefusedBeforeAnythingRuns) {
  const auto dir = testTempDir();
  const std::string sheet = (dir / "TaskOrder_FindMoveP.txt").string();
  writeText(sheet, kFindMoveP);
  const std::string run = "run " + sheet + " --out " + (dir / "out").string();
  // Already a dataset.
  const std::string ds = (dir / "ds").string();
  writeText(dir / "ds" / "dataset.yaml", "format: linework-dataset\n");
  auto r = runLinework(run + " --record " + ds);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(r.output, "linework: --record " + ds + ": already holds a dataset (" + ds +
                          "/dataset.yaml); record into a new folder\n");
  // With trials.
  r = runLinework(run + " --trials 2 --record " + (dir / "rec").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(r.output,
            "linework: --record cannot be combined with --trials (a recording is one run: record "
            "a trial with --seed)\n");
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
  EXPECT_FALSE(std::filesystem::exists(dir / "rec"));
}

// Scripts control a running task with `linework send`: Pause while idle makes the next
// task start paused, Status says where it stands, Step runs exactly one command, Resume
// runs the rest. The control messages are sent while the TaskInstruction's own `send`
// still waits, holding the name Man-machineInterface on the bus.
TEST(AgentProcesses, PauseStepResumeWithSend) {
  const auto dir = testTempDir();
  writeText(dir / "db" / "TaskOrder_Waits.txt", "Wait/100\nWait/100\nWait/100\n");
  const std::string sheet = (dir / "db" / "TaskOrder_Waits.txt").string();
  // Loss after 3 s without heartbeats: the `linework send` processes started while the
  // task runs load the machine (each loads every library), and loss is not tested here.
  const std::string cfg = config(dir, testPort(2), false, 30);
  AgentProcess planner("TaskPlanner", cfg, (dir / "planner.log").string());
  ASSERT_TRUE(planner.waitRunning()) << readText(dir / "planner.log");
  const auto send = [&](const std::string& command) {
    return runLinework("send 'Man-machineInterface/" + command + "' --config " + cfg);
  };
  const auto reply = [&](const std::string& command, const std::vector<std::string>& fields) {
    return linework::agents::formatMessage({"TaskPlanner", command, fields}) + "\n";
  };
  const auto paused = [&](const std::string& command, const std::string& what, int index) {
    return reply(command, {what, "Paused", "task=Waits", "index=" + std::to_string(index),
                           "commands=3", "name=Wait", "line=" + std::to_string(index),
                           "where=" + sheet + ":" + std::to_string(index) + ":1"});
  };
  auto r = send("Pause");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output, reply("Pause", {"armed: the next task starts paused", "Idle"}));
  linework::testing::CliResult task;
  std::thread sender([&] { task = send("TaskInstruction/Waits"); });
  std::string status;
  for (int i = 0; i < 200 && status != paused("Status", "status", 1); ++i)
    status = send("Status").output;
  EXPECT_EQ(status, paused("Status", "status", 1));
  r = send("Step");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.rfind("TaskPlanner/Step/stepping/", 0), 0u) << r.output;
  for (int i = 0; i < 200 && status != paused("Status", "status", 2); ++i)
    status = send("Status").output;
  EXPECT_EQ(status, paused("Status", "status", 2));  // exactly one ran
  r = send("Resume");
  EXPECT_EQ(r.status, 0) << r.output;
  sender.join();
  EXPECT_EQ(task.status, 0) << task.output;
  EXPECT_NE(task.output.find("Waits: succeeded (3 commands"), std::string::npos) << task.output;
}
