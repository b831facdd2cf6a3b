// The operator's clicks: Find/<kind>/<feature>/Manual asks the operator for the pixel of
// the feature in each image of a stereo frame (the paper's manual mode).
#pragma once

#include <Eigen/Core>
#include <string>

#include <linework/models/hardware/device.hpp>
#include <linework/models/hardware/stereo_camera.hpp>

namespace linework::models {

class ImagePointPicker {
 public:
  virtual ~ImagePointPicker() = default;
  /// The raw pixels where the operator sees `feature`'s centre in frame.left and
  /// frame.right. kNoData: the operator cannot see it (not in view of both cameras).
  virtual DeviceStatus pick(const StereoFrame& frame, const std::string& feature,
                            Eigen::Vector2d& left_px, Eigen::Vector2d& right_px) = 0;
  virtual std::string lastError() const = 0;
};

}  // namespace linework::models
