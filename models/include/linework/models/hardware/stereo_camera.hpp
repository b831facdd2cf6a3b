// Cameras: one camera, or a synchronised stereo pair, giving 8-bit images with stamps.
//
// Implementations: the simulation's rendered pair (sim/), a recorded dataset
// (datasets/replay_hardware.hpp); live cameras implement the same classes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <linework/models/camera.hpp>
#include <linework/models/hardware/device.hpp>

namespace linework::models {

/// An 8-bit image, rows top to bottom, pixels left to right, channels interleaved
/// (gray: 1, RGB: 3). Pixel (u, v) of channel c is data[(v * width + u) * channels + c].
struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<std::uint8_t> data;
  double stamp_s = 0.0;

  bool empty() const { return data.empty(); }
};

/// A depth image in metres along the camera's z axis (not along the ray), same
/// layout as Image with one channel; 0 where there is no measurement.
struct DepthImage {
  int width = 0;
  int height = 0;
  std::vector<float> depth_m;
  double stamp_s = 0.0;
};

/// One synchronised exposure of a stereo pair. Depth is optional (empty when the
/// source has none); when present it is registered to the left image.
struct StereoFrame {
  std::int64_t index = 0;  ///< Frame counter of the source, from 0.
  Image left;
  Image right;
  DepthImage depth_left;
  double stamp_s = 0.0;  ///< Exposure time on the hardware's clock.
  /// The Robot DB frame of the left camera ("stereo_left"); "" when the source does not say.
  std::string frame_id;
};

class Camera {
 public:
  virtual ~Camera() = default;
  /// The calibrated model of this camera (what the user believes, not the truth).
  virtual const PinholeCamera& model() const = 0;
  virtual DeviceStatus grab(Image& image) = 0;
  virtual std::string lastError() const = 0;
};

class StereoCamera {
 public:
  virtual ~StereoCamera() = default;
  /// The calibrated rig (what the user believes, not the truth).
  virtual const StereoRig& rig() const = 0;
  /// The newest frame. kEndOfStream: a recording has no more frames.
  virtual DeviceStatus grab(StereoFrame& frame) = 0;
  virtual std::string lastError() const = 0;
};

}  // namespace linework::models
