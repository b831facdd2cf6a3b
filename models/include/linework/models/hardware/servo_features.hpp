// What visual servoing (servo/move_vf.hpp) needs at every camera frame: the held bolt's
// tip and a second point on the bolt axis, seen in both images of the stereo pair.
//
// Pixels are raw (distorted) image coordinates of the camera that took the image; the
// consumer undistorts them with the believed calibration. A frame on which a point is not
// seen in both images reports kNoData (MoveVF counts lost frames and stops the arm when
// they persist); kFault ends the servo with lastError().
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include <linework/models/hardware/device.hpp>

namespace linework::models {

/// The bolt's two axis points in one stereo frame. Index 0 is the left camera, 1 the right.
struct BoltImagePoints {
  Eigen::Vector2d tip_px[2];   ///< Centre of the tip face.
  Eigen::Vector2d tail_px[2];  ///< The point on the bolt axis tailOffset() behind the tip.
  std::int64_t frame = 0;      ///< Camera frame index.
  double stamp_s = 0.0;        ///< When the images were taken.
};

class ServoFeatureSource {
 public:
  virtual ~ServoFeatureSource() = default;
  /// Distance from the tip to the tail point along the bolt axis, metres (> 0).
  virtual double tailOffset_m() const = 0;
  /// Starts a measurement stream (one per MoveVF): what was measured before is dropped.
  virtual DeviceStatus start() { return DeviceStatus::kOk; }
  /// Measures the points in the newest frame. Never throws.
  virtual DeviceStatus measure(BoltImagePoints& points) = 0;
  /// Where the measurements come from, one word for reports ("images", "projected").
  virtual std::string sourceName() const = 0;
  virtual std::string lastError() const = 0;
  /// The error per image coordinate (px, RMS) that averaging frames does not remove: the
  /// measurement method's bias on a static scene (0: none known). MoveVF's settle phase
  /// stops averaging once its standard error is small against it and adds it to the
  /// covariance it reports.
  virtual double systematicError_px() const { return 0.0; }
};

}  // namespace linework::models
