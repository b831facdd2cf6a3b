#include <linework/models/hardware.hpp>

namespace linework::models {

std::string_view toString(DeviceStatus status) {
  switch (status) {
    case DeviceStatus::kOk:
      return "ok";
    case DeviceStatus::kNoData:
      return "no data yet";
    case DeviceStatus::kEndOfStream:
      return "end of stream";
    case DeviceStatus::kInvalidInput:
      return "invalid input";
    case DeviceStatus::kFault:
      return "device fault";
    case DeviceStatus::kUnsupported:
      return "not supported by this hardware";
  }
  return "unknown status";
}

}  // namespace linework::models
