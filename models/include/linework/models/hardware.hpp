// The device interfaces of the hardware seam (models/hardware/; the bundle the agents
// get is hardware/hardware_set.hpp). This header includes the device kinds that vision
// and servo code talks to, so that "simulated" is never a special case in the code that
// uses a device (DESIGN.md section 3).
#pragma once

#include <linework/models/hardware/arm.hpp>
#include <linework/models/hardware/clock.hpp>
#include <linework/models/hardware/device.hpp>
#include <linework/models/hardware/force_torque.hpp>
#include <linework/models/hardware/gripper.hpp>
#include <linework/models/hardware/servo_features.hpp>
#include <linework/models/hardware/stereo_camera.hpp>
