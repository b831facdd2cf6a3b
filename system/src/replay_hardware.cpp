// Hardware by name; a recording as the hardware (replay_hardware.hpp).
#include <linework/datasets/replay_hardware.hpp>
#include <linework/system/replay_hardware.hpp>

namespace linework::system {
namespace {

class ReplayHardwareInstance final : public HardwareInstance {
 public:
  ReplayHardwareInstance(const std::string& dir, const models::RobotModel& robot,
                         const models::StereoRig& rig)
      : replay_(dir, robot, rig) {}
  models::HardwareSet& devices() override { return replay_.devices(); }

 private:
  datasets::ReplayHardware replay_;
};

}  // namespace

HardwareFactory replayHardwareFactory(const std::string& dir) {
  return [dir](const SystemConfig&, const models::RobotModel& robot, const models::Environment&,
               const models::StereoRig& rig) -> std::unique_ptr<HardwareInstance> {
    return std::make_unique<ReplayHardwareInstance>(dir, robot, rig);
  };
}

HardwareFactory hardwareFactory(const std::string& spec, const HardwareFactory& sim) {
  if (spec == "sim") {
    if (!sim)
      throw std::invalid_argument(
          "hardware sim: this Linework was built without the simulation (LINEWORK_WITH_SIM=OFF)");
    return sim;
  }
  if (spec.rfind("replay:", 0) == 0 && spec.size() > 7)
    return replayHardwareFactory(spec.substr(7));
  throw std::invalid_argument("hardware '" + spec + "': expected sim or replay:DIR");
}

}  // namespace linework::system
