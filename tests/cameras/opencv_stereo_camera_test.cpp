// OpenCvStereoCamera (cameras/opencv_stereo_camera.hpp): there is no webcam on the test
// machines, so only the error path is tested: a device that does not exist.
#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>
#include <string>

#include <linework/cameras/camera_config.hpp>
#include <linework/cameras/live_stereo_camera.hpp>
#include <linework/cameras/opencv_stereo_camera.hpp>

namespace lc = linework::cameras;

TEST(OpenCvStereoCamera, MissingDeviceIsAClearError) {
  const lc::CameraConfig config = lc::parseCameraConfig(
      "driver: v4l2\nleft: /dev/linework-no-such-video\nright: /dev/video99\nexposure_us: 10000\n"
      "gain_db: 0\npixel_format: Mono8\nframe_rate_hz: 30\ntrigger: free\n"
      "max_pair_skew_s: 0.01\ncalibration: " +
          std::filesystem::absolute("cameras/config/fake_stereo_calibration.yaml").string() + "\n",
      "webcams.yaml");
  try {
    lc::openStereoCamera(config);
    FAIL() << "opened";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "left camera '/dev/linework-no-such-video': cannot open the V4L2 device");
  }
}
