// The hardware's clock, which paces every control loop (ros2_control's read/write per
// period, as a wait): a loop commands its devices, then waits one period.
//
// In simulation, waiting a period is what advances the physics (and its time), so a
// loop written against this runs unchanged, and deterministically, on the simulator;
// a real clock sleeps until the next tick; a recording's clock only counts time.
#pragma once

#include <string>

#include <linework/models/hardware/device.hpp>

namespace linework::models {

class Clock {
 public:
  virtual ~Clock() = default;
  /// Seconds on the hardware's clock (every device stamp is on it).
  virtual double now_s() const = 0;
  /// Returns when the hardware has advanced by period_s (> 0). kFault with lastError()
  /// when the hardware failed (the simulation diverged).
  virtual DeviceStatus waitFor(double period_s) = 0;
  virtual std::string lastError() const = 0;
};

}  // namespace linework::models
