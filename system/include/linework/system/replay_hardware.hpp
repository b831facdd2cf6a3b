// The hardware a run is given by name (SystemConfig::hardware): "sim", the simulation
// (sim_system::simHardwareFactory, linked by the caller: system builds without it), or
// "replay:DIR", a recording as the hardware (datasets/replay_hardware.hpp: its frames as
// the stereo camera, its joints as a read-only arm; motion commands are refused).
#pragma once

#include <string>

#include <linework/system/hardware_instance.hpp>

namespace linework::system {

/// A recorded dataset as the hardware of a run.
HardwareFactory replayHardwareFactory(const std::string& dir);

/// The factory `spec` names: "sim" -> `sim` ("this Linework was built without the
/// simulation (LINEWORK_WITH_SIM=OFF)" when empty), "replay:DIR" ->
/// replayHardwareFactory(DIR). Throws std::invalid_argument for anything else.
HardwareFactory hardwareFactory(const std::string& spec, const HardwareFactory& sim);

}  // namespace linework::system
