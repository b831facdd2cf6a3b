// Two UVC / V4L2 cameras (webcams) through OpenCV's cv::VideoCapture (CAP_V4L2), paired by
// host-clock stamps (StampPairer).
//
// Webcams have no device timestamps and no trigger: each image is stamped with the host's
// monotonic clock (steady_clock, seconds) right after cv::VideoCapture::grab() returns it,
// the two cameras are grabbed one after the other, and pairs are made within
// max_pair_skew_s as for Aravis. Settings: the capture size is set to the calibration's
// image size, CAP_PROP_FPS to frame_rate_hz, manual exposure (CAP_PROP_AUTO_EXPOSURE 1,
// CAP_PROP_EXPOSURE = exposure_us / 100, V4L2's unit of 100 us) and CAP_PROP_GAIN = gain_db
// (V4L2 has no gain unit: the value goes to the driver as is). Colour images are converted
// to Mono8 (cv::cvtColor).
#pragma once

#include <memory>

#include <linework/cameras/live_stereo_camera.hpp>

namespace linework::cameras {

class OpenCvStereoCamera : public LiveStereoCamera {
 public:
  /// `left`/`right` ids: a whole number is a /dev/videoN index, anything else a device path.
  /// Throws std::invalid_argument:
  ///   - "left camera 'ID': cannot open the V4L2 device";
  ///   - "left camera 'ID': delivers WxH images; the calibration FILE is for WxH".
  /// models::ParseError from readStereoCalibration for the calibration file.
  explicit OpenCvStereoCamera(const CameraConfig& config);
  ~OpenCvStereoCamera() override;
  OpenCvStereoCamera(const OpenCvStereoCamera&) = delete;
  OpenCvStereoCamera& operator=(const OpenCvStereoCamera&) = delete;

  const models::StereoRig& rig() const override;
  /// See live_stereo_camera.hpp. Fault texts: "left camera 'ID': no frame (the device
  /// stopped delivering)" when grab() fails; "left camera 'ID': frame of WxH, expected WxH".
  models::DeviceStatus grab(models::StereoFrame& frame) override;
  std::string lastError() const override;
  CaptureCounts counts() const override;
  std::string description() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace linework::cameras
