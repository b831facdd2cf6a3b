// What visual servoing needs from vision at every camera frame: the held bolt's two axis
// points in both images. The interface is part of the hardware seam
// (models/hardware/servo_features.hpp), so that a source can be a device, a recording or
// the vision system's own measurement; these names keep vision's spelling.
#pragma once

#include <linework/models/hardware/servo_features.hpp>

namespace linework::vision {

using models::BoltImagePoints;
using models::ServoFeatureSource;

}  // namespace linework::vision
