// A live stereo pair (two cameras paired by stamp) behind the hardware seam, and the
// factory that opens the one a camera config names.
//
//   const cameras::CameraConfig config =
//   cameras::readCameraConfig("cameras/config/fake_stereo.yaml");
//   std::unique_ptr<cameras::LiveStereoCamera> camera = cameras::openStereoCamera(config);
//   models::StereoFrame frame;
//   if (camera->grab(frame) == models::DeviceStatus::kOk) ...
//
// grab() of a live pair (every implementation):
//   - kOk: the oldest pair not returned yet (pairs come in stamp order, each once, so a
//     consumer that keeps up records every pair; one that does not loses the oldest, counted
//     as dropped by the camera's buffers). frame.index counts the pairs returned from 0,
//     frame.stamp_s = the left image's stamp (s), frame.frame_id = "stereo_left", images Mono8
//     (channels 1) of the calibration's size, region[] whole images.
//   - kNoData: no pair within the grab timeout (about 3 frame periods, at least 0.2 s; with a
//     hardware trigger that simply means no trigger came); outputs unchanged.
//   - kFault: a camera failed (lost, stalled, or a frame could not be converted);
//     lastError() names the camera: "left camera 'ID': ...". After a fault every later
//     grab() returns kFault with the same error (reopen the camera to go on).
//   grab() never throws.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <linework/cameras/camera_config.hpp>
#include <linework/models/hardware/stereo_camera.hpp>

namespace linework::cameras {

/// What happened to the frames since the camera was opened.
struct CaptureCounts {
  std::int64_t paired = 0;            ///< Pairs made (returned by grab() or waiting).
  std::int64_t dropped[2] = {0, 0};   ///< Frames lost by the driver: incomplete or failed
                                      ///< buffers and buffer underruns (left, right).
  std::int64_t unpaired[2] = {0, 0};  ///< Good frames without a partner within the skew
                                      ///< (not those from before the other camera's first
                                      ///< frame: StampPairer's before_start).
};

class LiveStereoCamera : public models::StereoCamera {
 public:
  virtual CaptureCounts counts() const = 0;
  /// One line for logs, e.g. "aravis: left 'Fake_1', right 'Fake_1', 320x240 Mono8, 30 Hz free".
  virtual std::string description() const = 0;
};

/// Opens the pair of `config` (AravisStereoCamera or OpenCvStereoCamera), streaming when it
/// returns. Throws std::invalid_argument with the reason naming the camera (see the
/// implementations' constructors) and models::ParseError for a bad calibration file.
std::unique_ptr<LiveStereoCamera> openStereoCamera(const CameraConfig& config);

}  // namespace linework::cameras
