// `linework capture` (apps/src/capture_command.cpp) as a user runs it, against Aravis's
// simulated cameras: the in-process Fake pair records a finished dataset with every frame
// paired; Ctrl-C stops cleanly; a GigE Vision fake camera (arv-fake-gv-camera-0.8, a child
// process) killed mid-stream is reported naming the camera, exit 1, and what was captured is
// a valid finished dataset. Bad input exits 2 with the config's located error.
//
// Two GigE Vision fake cameras cannot share an address (each binds GVCP port 3956) and
// 127.0.0.2 is not an address of this host's loopback interface ("No network interface with
// address or name '127.0.0.2' found"), so the left one listens on 127.0.0.1 and the right
// one on the host's first other IPv4 address (eth0 here); with none, that test is skipped.
//
// 60 frames (2 s at 30 Hz) rather than the issue's 10 s, to keep the suite short on 2
// shared cores; the 10 s run is in the README draft.
#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <support/cli.hpp>
#include <support/files.hpp>
#include <thread>

#include <linework/datasets/dataset.hpp>

extern char** environ;

namespace ld = linework::datasets;
namespace fs = std::filesystem;
using linework::testing::runLinework;

namespace {

std::string calibrationPath() {
  return fs::absolute("cameras/config/fake_stereo_calibration.yaml").string();
}

fs::path writeConfig(const fs::path& dir, const std::string& left, const std::string& right) {
  const fs::path path = dir / "cams.yaml";
  linework::testing::writeText(
      path, "driver: aravis\nleft: " + left + "\nright: " + right +
                "\nexposure_us: 10000\ngain_db: 0\npixel_format: Mono8\nframe_rate_hz: 30\n"
                "trigger: free\nmax_pair_skew_s: 0.015\ncalibration: " +
                calibrationPath() + "\n");
  return path;
}

/// Lines of DIR/frames.csv minus its header (0 when it does not exist yet).
int framesWritten(const fs::path& dataset) {
  std::ifstream in(dataset / "frames.csv");
  int lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  return lines > 0 ? lines - 1 : 0;
}

/// The first IPv4 address of this host that is not a loopback address; "" when none.
std::string otherLocalAddress() {
  std::string out;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return out;
  for (ifaddrs* a = list; a && out.empty(); a = a->ifa_next) {
    if (!a->ifa_addr || a->ifa_addr->sa_family != AF_INET) continue;
    char text[INET_ADDRSTRLEN] = {};
    inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(a->ifa_addr)->sin_addr, text,
              sizeof text);
    if (std::string(text).rfind("127.", 0) != 0) out = text;
  }
  freeifaddrs(list);
  return out;
}

/// arv-fake-gv-camera-0.8 -i ADDRESS -s SERIAL as a child process; killed by the destructor.
struct FakeGvCamera {
  pid_t pid = -1;
  FakeGvCamera(const std::string& address, const std::string& serial) {
    const std::string log = (fs::temp_directory_path() / ("fake_gv_" + serial + ".log")).string();
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    std::string args[] = {"arv-fake-gv-camera-0.8", "-i", address, "-s", serial};
    char* argv[] = {args[0].data(), args[1].data(), args[2].data(),
                    args[3].data(), args[4].data(), nullptr};
    if (posix_spawnp(&pid, argv[0], &actions, nullptr, argv, environ) != 0) pid = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  /// True while the process runs (it exits at once when it cannot bind its address).
  bool running() const { return pid > 0 && waitpid(pid, nullptr, WNOHANG) == 0; }
  void kill() {
    if (pid <= 0) return;
    ::kill(pid, SIGKILL);
    waitpid(pid, nullptr, 0);
    pid = -1;
  }
  ~FakeGvCamera() { kill(); }
};

}  // namespace

TEST(CaptureCli, FakePairRecordsAFinishedDataset) {
  const fs::path dir = linework::testing::testTempDir();
  const fs::path config = writeConfig(dir, "Fake_1", "Fake_1");
  const auto r = runLinework("capture --cameras " + config.string() + " --out " +
                             (dir / "ds").string() + " --frames 60");
  ASSERT_EQ(r.status, 0) << r.output;
  // Same clock and period grid on both cameras: nothing unpaired, nothing dropped (15 ms
  // limit: the simulated cameras stamp when their threads fill a frame, see
  // tests/cameras/aravis_stereo_camera_test.cpp).
  EXPECT_NE(r.output.find("linework capture: 60 pairs in "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("unpaired 0/0, dropped 0/0\n"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("captured "), std::string::npos) << r.output;  // progress line
  const ld::Dataset ds = ld::Dataset::open((dir / "ds").string());
  EXPECT_EQ(ds.size(), 60);
  EXPECT_TRUE(ds.info().has_right);
  EXPECT_FALSE(ds.info().has_tool_pose);
  EXPECT_TRUE(ds.info().joint_names.empty());
  EXPECT_EQ(ds.info().width_px, 320);
  EXPECT_FALSE(ds.info().calibration_file.empty());
  const auto show = runLinework("dataset show " + (dir / "ds").string() + " --decode");
  EXPECT_EQ(show.status, 0) << show.output;
}

TEST(CaptureCli, InterruptStopsCleanly) {
  const fs::path dir = linework::testing::testTempDir();
  const fs::path config = writeConfig(dir, "Fake_1", "Fake_1");
  // SIGINT 2 s after an unlimited capture said it began (its handlers are installed by
  // then, however loaded the machine).
  const auto r = linework::testing::runLineworkAndSignal(
      "capture --cameras " + config.string() + " --out " + (dir / "ds").string(), SIGINT,
      "linework capture: aravis", 2.0, (dir / "capture.log").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("; stopped by a signal\n"), std::string::npos) << r.output;
  const ld::Dataset ds = ld::Dataset::open((dir / "ds").string());
  EXPECT_GT(ds.size(), 0);
  EXPECT_EQ(runLinework("dataset show " + (dir / "ds").string()).status, 0);
}

TEST(CaptureCli, KilledCameraIsReportedAndTheCaptureKept) {
  const std::string right_address = otherLocalAddress();
  if (right_address.empty()) GTEST_SKIP() << "no IPv4 address besides loopback";
  const fs::path dir = linework::testing::testTempDir();
  const std::string tag = std::to_string(getpid() % 100000);
  FakeGvCamera left("127.0.0.1", "LWL" + tag), right(right_address, "LWR" + tag);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  ASSERT_TRUE(left.running()) << "arv-fake-gv-camera-0.8 on 127.0.0.1 did not start";
  ASSERT_TRUE(right.running()) << "arv-fake-gv-camera-0.8 on " << right_address << " did not start";
  // Left by serial, right by address: both ways of naming a camera.
  const fs::path config = writeConfig(dir, "LWL" + tag, right_address);
  const fs::path out = dir / "ds";
  std::thread killer([&] {
    // Kill the right camera once 15 frames are on disk (at most 60 s).
    for (int k = 0; k < 600 && framesWritten(out) < 15; ++k)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    right.kill();
  });
  const auto r = runLinework("capture --cameras " + config.string() + " --out " + out.string() +
                             " --duration 120");
  killer.join();
  EXPECT_EQ(r.status, 1) << r.output;
  const std::regex fault("linework capture: right camera '" +
                         std::regex_replace(right_address, std::regex("\\."), "\\.") +
                         "': (lost \\(the device stopped answering\\)|no frame for 2\\.0 s) "
                         "\\(the ([0-9]+) pairs captured are in " +
                         out.string() + "\\)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.output, m, fault)) << r.output;
  const ld::Dataset ds = ld::Dataset::open(out.string());
  EXPECT_GE(ds.size(), 15);
  EXPECT_EQ(ds.size(), std::stoll(m[2].str()));
  const auto show = runLinework("dataset show " + out.string() + " --decode");
  EXPECT_EQ(show.status, 0) << show.output;
}

// --target on the Fake pair: Aravis's Fake camera shows a fixed gradient test pattern, not
// a chessboard, so no pair is kept; the capture says so, exit 1, and the (empty) dataset is
// finished. The selection rule itself is tested in tests/apps/view_selection_test.cpp.
TEST(CaptureCli, TargetNeverSeenKeepsNoViews) {
  const fs::path dir = linework::testing::testTempDir();
  const fs::path config = writeConfig(dir, "Fake_1", "Fake_1");
  const auto r = runLinework("capture --cameras " + config.string() + " --out " +
                             (dir / "ds").string() + " --target chessboard:9x6:0.03 --duration 2");
  EXPECT_EQ(r.status, 1) << r.output;
  const std::regex seen(
      "target chessboard 9x6 inner corners, 30 mm squares: kept 0 of ([0-9]+) pairs \\(seen "
      "left 0, right 0, both 0\\)\n"
      "left  camera: 0 corners; per 3x3 region \\(rows top to bottom\\): 0 0 0 \\| 0 0 0 \\| 0 0 "
      "0\n"
      "right camera: 0 corners; per 3x3 region \\(rows top to bottom\\): 0 0 0 \\| 0 0 0 \\| 0 0 "
      "0\n");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.output, m, seen)) << r.output;
  const std::string pairs = m[1].str();
  EXPECT_GT(std::stoll(pairs), 0) << r.output;  // frames were read and looked at
  EXPECT_NE(r.output.find("linework capture: 0 pairs in "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("linework capture: the target (chessboard 9x6 inner corners, 30 mm "
                          "squares) was not seen in both images of any of the " +
                          pairs + " pairs (left 0, right 0): no views kept\n"),
            std::string::npos)
      << r.output;
  const ld::Dataset ds = ld::Dataset::open((dir / "ds").string());
  EXPECT_EQ(ds.size(), 0);
}

TEST(CaptureCli, BadTargetExitsTwo) {
  const fs::path dir = linework::testing::testTempDir();
  const fs::path config = writeConfig(dir, "Fake_1", "Fake_1");
  const auto r = runLinework("capture --cameras " + config.string() + " --out " +
                             (dir / "ds").string() + " --target chessboard:9x6 --frames 1");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(r.output,
            "linework: target 'chessboard:9x6': expected chessboard:COLSxROWS:SQUARE_M (inner "
            "corners, square edge in metres), e.g. chessboard:9x6:0.030\n");
  EXPECT_FALSE(fs::exists(dir / "ds"));
}

TEST(CaptureCli, BadInputExitsTwo) {
  const fs::path dir = linework::testing::testTempDir();
  linework::testing::writeText(dir / "bad.yaml", "driver: aravis\nleft: Fake_1\nright: x\n");
  const auto r = runLinework("capture --cameras " + (dir / "bad.yaml").string() + " --out " +
                             (dir / "ds").string() + " --frames 1");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(r.output,
            (dir / "bad.yaml").string() + ":1:1: missing key 'exposure_us' in the camera config\n");
  const auto unknown =
      runLinework("capture --cameras " + writeConfig(dir, "NoSuchCam", "Fake_1").string() +
                  " --out " + (dir / "ds2").string() + " --frames 1");
  EXPECT_EQ(unknown.status, 2) << unknown.output;
  EXPECT_EQ(
      unknown.output.rfind("linework: left camera 'NoSuchCam': no such camera (Aravis sees: ", 0),
      0u)
      << unknown.output;
  EXPECT_FALSE(fs::exists(dir / "ds2" / "dataset.yaml"));
}
