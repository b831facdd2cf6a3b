// AravisStereoCamera (cameras/aravis_stereo_camera.hpp) against Aravis's in-process
// simulated cameras (the "Fake" interface: every open of Fake_1 is a new camera whose
// clock is the host's real-time clock, frames aligned to the same period grid, so the two
// cameras' stamps match). The camera killed mid-stream (arv-fake-gv-camera-0.8) is in
// tests/apps/capture_cli_test.cpp, which records it through the recorder.
//
// 30 frames (1 s at 30 Hz) per test rather than the 10 s: the behaviour asserted
// (pairing, stamps, counters) is the same every frame, and the tests share 2 cores;
// the 10 s figure is from a manual `linework capture` run (README draft).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <support/files.hpp>

#include <linework/cameras/aravis_stereo_camera.hpp>
#include <linework/cameras/camera_config.hpp>

namespace lc = linework::cameras;
namespace lm = linework::models;
namespace fs = std::filesystem;

namespace {

std::string calibrationPath() {
  return fs::absolute("cameras/config/fake_stereo_calibration.yaml").string();
}

/// The simulated cameras stamp a frame when their thread fills it (g_get_real_time), so on a
/// loaded machine the two stamps of one exposure differ by the threads' wake-up latency:
/// pairing tests allow 15 ms (< 16.7 ms, half the period at 30 Hz).
lc::CameraConfig config(const std::string& extra = "", const std::string& left = "Fake_1",
                        const std::string& skew_s = "0.015",
                        const std::string& pixel_format = "Mono8") {
  return lc::parseCameraConfig("driver: aravis\nleft: " + left +
                                   "\nright: Fake_1\nexposure_us: 5000\ngain_db: 1\n"
                                   "pixel_format: " +
                                   pixel_format +
                                   "\nframe_rate_hz: 30\ntrigger: free\n"
                                   "max_pair_skew_s: " +
                                   skew_s + "\ncalibration: " + calibrationPath() + "\n" + extra,
                               "test.yaml");
}

}  // namespace

TEST(AravisStereoCamera, FakePairStreamsPairedFrames) {
  lc::AravisStereoCamera camera(config());
  EXPECT_EQ(camera.rig().left.width(), 320);
  EXPECT_EQ(camera.description(),
            "aravis: left 'Fake_1', right 'Fake_1', 320x240 Mono8, 30.0 Hz free");
  lm::StereoFrame frame;
  double last_stamp_s = -1;
  int ok = 0;
  // Up to 60 grabs (each waits at most 0.2 s) for 30 pairs: kNoData only on a stall.
  for (int attempt = 0; attempt < 60 && ok < 30; ++attempt) {
    const lm::DeviceStatus status = camera.grab(frame);
    if (status == lm::DeviceStatus::kNoData) continue;
    ASSERT_EQ(status, lm::DeviceStatus::kOk) << camera.lastError();
    EXPECT_EQ(frame.index, ok);
    EXPECT_GT(frame.stamp_s, last_stamp_s);
    EXPECT_EQ(frame.stamp_s, frame.left.stamp_s);
    // Same clock and period grid: stamps within the 15 ms limit.
    EXPECT_LE(std::abs(frame.left.stamp_s - frame.right.stamp_s), 0.015);
    EXPECT_EQ(frame.left.width, 320);
    EXPECT_EQ(frame.left.height, 240);
    EXPECT_EQ(frame.left.channels, 1);
    EXPECT_EQ(frame.left.data.size(), 320u * 240u);
    EXPECT_EQ(frame.frame_id, "stereo_left");
    last_stamp_s = frame.stamp_s;
    ++ok;
  }
  EXPECT_EQ(ok, 30);
  const lc::CaptureCounts counts = camera.counts();
  EXPECT_GE(counts.paired, 30);
  EXPECT_EQ(counts.unpaired[0], 0);
  EXPECT_EQ(counts.unpaired[1], 0);
}

// The Fake cameras also send Mono16, BayerRG8 and RGB8 (not Mono12 nor BGR8: "'Mono12' not
// an entry"). Each arrives as Mono8 of the calibration's size; the simulated image is a
// diagonal ramp across the whole gray range (black to white in every frame), so a
// conversion that kept the wrong bits or bytes would not span it: at least 128 levels
// between the darkest and brightest pixel. The conversions' arithmetic is in
// pixel_format_test.cpp.
TEST(AravisStereoCamera, OtherPixelFormatsArriveAsMono8) {
  for (const std::string format : {"Mono16", "BayerRG8", "RGB8"}) {
    lc::AravisStereoCamera camera(config("", "Fake_1", "0.015", format));
    EXPECT_EQ(camera.description(),
              "aravis: left 'Fake_1', right 'Fake_1', 320x240 " + format + ", 30.0 Hz free");
    lm::StereoFrame frame;
    int ok = 0;
    for (int attempt = 0; attempt < 30 && ok < 3; ++attempt) {
      const lm::DeviceStatus status = camera.grab(frame);
      if (status == lm::DeviceStatus::kNoData) continue;
      ASSERT_EQ(status, lm::DeviceStatus::kOk) << format << ": " << camera.lastError();
      for (const lm::Image* image : {&frame.left, &frame.right}) {
        EXPECT_EQ(image->channels, 1) << format;
        ASSERT_EQ(image->data.size(), 320u * 240u) << format;
        const auto [lo, hi] = std::minmax_element(image->data.begin(), image->data.end());
        EXPECT_GE(*hi - *lo, 128) << format;
      }
      ++ok;
    }
    EXPECT_EQ(ok, 3) << format;
  }
}

TEST(AravisStereoCamera, SkewAboveTheLimitIsUnpaired) {
  // The right camera's stamps moved 12.5 ms (right_stamp_offset_s) against a 2 ms limit
  // (a pair would need 10 ms of wake-up latency, and the next exposure is 20.8 ms away): no
  // frame has a partner, so every grab times out and the frames count as unpaired.
  lc::AravisStereoCamera camera(config("right_stamp_offset_s: 0.0125\n", "Fake_1", "0.002"));
  lm::StereoFrame frame;
  for (int k = 0; k < 5; ++k) EXPECT_EQ(camera.grab(frame), lm::DeviceStatus::kNoData);
  const lc::CaptureCounts counts = camera.counts();
  EXPECT_EQ(counts.paired, 0);
  // 5 grabs of >= 0.2 s at 30 Hz: about 30 frames a side; at least 10 however loaded.
  EXPECT_GE(counts.unpaired[0], 10);
  EXPECT_GE(counts.unpaired[1], 10);
}

TEST(AravisStereoCamera, UnknownCameraIdNamesItAndListsTheCameras) {
  try {
    lc::AravisStereoCamera camera(config("", "NoSuchCamera"));
    FAIL() << "opened";
  } catch (const std::invalid_argument& e) {
    // The list is whatever Aravis sees at that moment: under ctest -j a GigE Vision fake
    // camera of another test may be on the network too, so only the in-process one is
    // certain.
    const std::string what = e.what();
    EXPECT_EQ(
        what.rfind("left camera 'NoSuchCamera': no such camera (Aravis sees: Fake_1 (serial 1)", 0),
        0u)
        << what;
    EXPECT_EQ(what.back(), ')') << what;
  }
}

TEST(AravisStereoCamera, DescribesDevices) {
  EXPECT_EQ(lc::describeAravisDevices({}), "none");
  EXPECT_EQ(lc::describeAravisDevices({{"Fake_1", "1", "0.0.0.0", "Fake"},
                                       {"Aravis-Fake-GV01", "GV01", "127.0.0.1", "GigEVision"}}),
            "Fake_1 (serial 1), Aravis-Fake-GV01 (serial GV01, address 127.0.0.1)");
}
