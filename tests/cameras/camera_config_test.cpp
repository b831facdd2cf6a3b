// Camera config files (cameras/camera_config.hpp): the shipped example reads, and every kind
// of bad value is refused with its exact text at the file and line of the offending node.
#include <gtest/gtest.h>

#include <string>

#include <linework/cameras/camera_config.hpp>
#include <linework/models/errors.hpp>

namespace lc = linework::cameras;
namespace lm = linework::models;

namespace {

const std::string kGood =
    "driver: aravis\n"            // line 1
    "left: Fake_1\n"              // 2
    "right: Fake_1\n"             // 3
    "exposure_us: 10000\n"        // 4
    "gain_db: 0\n"                // 5
    "pixel_format: Mono8\n"       // 6
    "frame_rate_hz: 30\n"         // 7
    "trigger: free\n"             // 8
    "max_pair_skew_s: 0.005\n"    // 9
    "calibration: calib.yaml\n";  // 10

/// kGood with line `line` (1-based) replaced by `text` ("" removes it).
std::string withLine(int line, const std::string& text) {
  std::string out;
  int k = 1;
  size_t begin = 0;
  while (begin < kGood.size()) {
    const size_t end = kGood.find('\n', begin);
    if (k == line) {
      if (!text.empty()) out += text + "\n";
    } else {
      out += kGood.substr(begin, end - begin + 1);
    }
    begin = end + 1;
    ++k;
  }
  return out;
}

/// The what() of the ParseError that parsing `text` as "dir/cams.yaml" throws.
std::string errorOf(const std::string& text) {
  try {
    lc::parseCameraConfig(text, "dir/cams.yaml");
  } catch (const lm::ParseError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(CameraConfig, ShippedExampleReads) {
  const lc::CameraConfig c = lc::readCameraConfig("cameras/config/fake_stereo.yaml");
  EXPECT_EQ(c.driver, lc::CameraDriver::kAravis);
  EXPECT_EQ(c.left_id, "Fake_1");
  EXPECT_EQ(c.right_id, "Fake_1");
  EXPECT_EQ(c.exposure_us, 10000.0);
  EXPECT_EQ(c.frame_rate_hz, 30.0);
  EXPECT_EQ(c.trigger, lc::TriggerMode::kFree);
  EXPECT_EQ(c.max_pair_skew_s, 0.005);
  EXPECT_EQ(c.right_stamp_offset_s, 0.0);
  EXPECT_EQ(c.calibration_file, "cameras/config/fake_stereo_calibration.yaml");
}

TEST(CameraConfig, ValuesAndRelativeCalibration) {
  const lc::CameraConfig c = lc::parseCameraConfig(
      withLine(8, "trigger: software") + "right_stamp_offset_s: -0.25\n", "dir/cams.yaml");
  EXPECT_EQ(c.trigger, lc::TriggerMode::kSoftware);
  EXPECT_EQ(c.right_stamp_offset_s, -0.25);
  EXPECT_EQ(c.calibration_file, "dir/calib.yaml");
  const lc::CameraConfig v = lc::parseCameraConfig(withLine(1, "driver: v4l2"), "dir/cams.yaml");
  EXPECT_EQ(v.driver, lc::CameraDriver::kV4l2);
}

TEST(CameraConfig, UnknownAndMissingKeys) {
  EXPECT_EQ(errorOf(kGood + "exposure: 3\n"),
            "dir/cams.yaml:11:1: unknown key 'exposure' in the camera config (expected one of: "
            "driver, left, right, exposure_us, gain_db, pixel_format, frame_rate_hz, trigger, "
            "max_pair_skew_s, right_stamp_offset_s, calibration)");
  EXPECT_EQ(errorOf(withLine(3, "")),
            "dir/cams.yaml:1:1: missing key 'right' in the camera config");
  EXPECT_EQ(errorOf(withLine(10, "")),
            "dir/cams.yaml:1:1: missing key 'calibration' in the camera config");
}

TEST(CameraConfig, ChoicesAreChecked) {
  EXPECT_EQ(errorOf(withLine(1, "driver: gige")),
            "dir/cams.yaml:1:9: driver must be aravis or v4l2, got 'gige'");
  EXPECT_EQ(errorOf(withLine(8, "trigger: line1")),
            "dir/cams.yaml:8:10: trigger must be free, software or hardware, got 'line1'");
  EXPECT_EQ(errorOf(withLine(6, "pixel_format: RGB8")), "no error");
  EXPECT_EQ(errorOf(withLine(6, "pixel_format: Mono14")),
            "dir/cams.yaml:6:15: pixel_format must be one of Mono8, Mono10, Mono12, Mono16, "
            "BayerRG8, BayerGR8, BayerGB8, BayerBG8, RGB8, BGR8, got 'Mono14'");
  const std::string v4l2_bayer = withLine(6, "pixel_format: BayerRG8");
  EXPECT_EQ(errorOf("driver: v4l2\n" + v4l2_bayer.substr(v4l2_bayer.find('\n') + 1)),
            "dir/cams.yaml:6:15: pixel_format: the v4l2 driver delivers Mono8 (OpenCV converts "
            "the webcam's colour), got 'BayerRG8'");
  EXPECT_EQ(errorOf(withLine(1, "driver: v4l2") + ""), "no error");
  const std::string v4l2_software = withLine(8, "trigger: software");
  EXPECT_EQ(errorOf("driver: v4l2\n" + v4l2_software.substr(v4l2_software.find('\n') + 1)),
            "dir/cams.yaml:8:10: trigger: the v4l2 driver only runs free");
}

TEST(CameraConfig, NumbersAreRangeChecked) {
  EXPECT_EQ(errorOf(withLine(4, "exposure_us: 0")),
            "dir/cams.yaml:4:14: exposure_us must be in (0, 10000000], got 0");
  EXPECT_EQ(errorOf(withLine(4, "exposure_us: 2e7")),
            "dir/cams.yaml:4:14: exposure_us must be in (0, 10000000], got 2e7");
  EXPECT_EQ(errorOf(withLine(5, "gain_db: -1")),
            "dir/cams.yaml:5:10: gain_db must be in [0, 48], got -1");
  EXPECT_EQ(errorOf(withLine(7, "frame_rate_hz: 0")),
            "dir/cams.yaml:7:16: frame_rate_hz must be in (0, 1000], got 0");
  EXPECT_EQ(errorOf(withLine(7, "frame_rate_hz: fast")),
            "dir/cams.yaml:7:16: frame_rate_hz must be a number, got 'fast'");
  // Half the period at 30 Hz is 1/60 s = 0.01666666667 (%.10g).
  EXPECT_EQ(errorOf(withLine(9, "max_pair_skew_s: 0.02")),
            "dir/cams.yaml:9:18: max_pair_skew_s must be in [0, 0.01666666667) (half the frame "
            "period at frame_rate_hz), got 0.02");
  EXPECT_EQ(errorOf(withLine(9, "max_pair_skew_s: -0.001")),
            "dir/cams.yaml:9:18: max_pair_skew_s must be in [0, 0.01666666667) (half the frame "
            "period at frame_rate_hz), got -0.001");
  EXPECT_EQ(errorOf(kGood + "right_stamp_offset_s: 2\n"),
            "dir/cams.yaml:11:23: right_stamp_offset_s must be in [-1, 1], got 2");
}

TEST(CameraConfig, UnreadableFile) {
  try {
    lc::readCameraConfig("no/such/cams.yaml");
    FAIL() << "no error";
  } catch (const lm::ParseError& e) {
    EXPECT_STREQ(e.what(), "no/such/cams.yaml: cannot open file");
  }
}
