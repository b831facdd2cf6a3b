#include <linework/cameras/aravis_stereo_camera.hpp>
#include <linework/cameras/live_stereo_camera.hpp>
#include <linework/cameras/opencv_stereo_camera.hpp>

namespace linework::cameras {

std::unique_ptr<LiveStereoCamera> openStereoCamera(const CameraConfig& config) {
  if (config.driver == CameraDriver::kV4l2) return std::make_unique<OpenCvStereoCamera>(config);
  return std::make_unique<AravisStereoCamera>(config);
}

}  // namespace linework::cameras
