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

/// A rectangle of raw image pixels: columns x .. x + width - 1, rows y .. y + height - 1.
/// Empty (width or height 0) means the whole image where a region is asked for.
struct PixelRegion {
  int x = 0;
  int y = 0;
  int width = 0;
  int height = 0;

  bool empty() const { return width <= 0 || height <= 0; }
  /// The whole image of a camera `width_px` x `height_px`.
  static PixelRegion whole(int width_px, int height_px) { return {0, 0, width_px, height_px}; }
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
  /// The pixels that were read out of each image (0 left, 1 right): the regions of
  /// interest set when the frame was exposed; empty means the whole image. The images
  /// always have the camera's full size; pixels outside the regions are 0.
  PixelRegion region[2];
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
  /// Reads out only these regions of the following exposures (a GigE Vision camera's
  /// OffsetX/OffsetY/Width/Height, a renderer's sub-image): a visual servo reads a few
  /// windows at the camera rate. Two empty regions: whole images again. kInvalidInput
  /// (nothing changed) for a region not inside its image; kUnsupported: this camera
  /// always delivers whole images, which is correct, only slower (frames say which
  /// pixels they hold in StereoFrame::region).
  virtual DeviceStatus setRegionsOfInterest(const PixelRegion& left, const PixelRegion& right) {
    (void)left;
    (void)right;
    return DeviceStatus::kUnsupported;
  }
};

}  // namespace linework::models
