// The status every device call returns (the hardware seam's one error channel).
//
// Real-time rules for every interface in this folder: a call returns a DeviceStatus and
// never throws; outputs are caller-owned buffers that a loop reuses without allocating
// once their sizes are known; lastError() says why the last call failed. Units are SI;
// stamps are seconds on the hardware's clock (clock.hpp).
#pragma once

#include <string_view>

namespace linework::models {

enum class DeviceStatus {
  kOk,            ///< The call did what it says.
  kNoData,        ///< Nothing new yet (try again); outputs unchanged.
  kEndOfStream,   ///< A finite source (a recording) has no more frames.
  kInvalidInput,  ///< The command was refused (wrong size, not finite, out of limits).
  kFault,         ///< The device failed; see lastError().
  kUnsupported,   ///< This hardware cannot do that (a recorded arm cannot move).
};
std::string_view toString(DeviceStatus status);

}  // namespace linework::models
