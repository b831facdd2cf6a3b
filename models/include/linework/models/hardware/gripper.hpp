// The gripper that holds the bolt.
#pragma once

#include <string>

#include <linework/models/hardware/device.hpp>

namespace linework::models {

enum class GripperCommand { kOpen, kClose };

struct GripperState {
  bool closed = true;   ///< The fingers are closed (last command Close, and done).
  bool holding = true;  ///< Something is between the fingers (the bolt).
  double stamp_s = 0.0;
};

class Gripper {
 public:
  virtual ~Gripper() = default;
  /// Starts the command and returns when it is done (a gripper's stroke is short).
  virtual DeviceStatus command(GripperCommand command) = 0;
  virtual DeviceStatus read(GripperState& state) = 0;
  /// One sentence on what this gripper does with a command (for the operator's report).
  virtual std::string describe() const = 0;
  virtual std::string lastError() const = 0;
};

}  // namespace linework::models
