#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include <linework/calibration/calibration_file.hpp>
#include <linework/datasets/replay_hardware.hpp>

#include "csv.hpp"

namespace linework::datasets {

namespace fs = std::filesystem;
using models::DeviceStatus;

namespace {

/// The state every device reads: which frame was grabbed last, and the clock.
struct Replay {
  std::string dir;
  Dataset dataset;
  std::string frame_id;
  mutable std::mutex mutex;
  std::int64_t next = 0;     ///< The frame the next grab claims.
  std::int64_t current = 0;  ///< The frame last grabbed (0 before any).
  double now_s = 0.0;
};

std::string recordedCameraName(const std::string& dir) {
  const fs::path run_yaml = fs::path(dir) / "estimates" / "run.yaml";
  if (!fs::exists(run_yaml)) return "";
  try {
    const YAML::Node camera = YAML::LoadFile(run_yaml.string())["camera"];
    if (camera && camera.IsScalar()) return camera.as<std::string>();
  } catch (const std::exception&) {
    // The estimates are not needed to replay the frames: the camera is then unnamed.
  }
  return "";
}

class ReplayCamera final : public models::StereoCamera {
 public:
  ReplayCamera(Replay& replay, models::StereoRig rig) : replay_(replay), rig_(std::move(rig)) {}

  const models::StereoRig& rig() const override { return rig_; }

  DeviceStatus grab(models::StereoFrame& frame) override {
    std::int64_t index = 0;
    {
      std::lock_guard lock(replay_.mutex);
      if (replay_.next >= replay_.dataset.size()) {
        error_ = "replay " + replay_.dir + ": no more frames (" +
                 std::to_string(replay_.dataset.size()) + " recorded)";
        return DeviceStatus::kEndOfStream;
      }
      index = replay_.next++;
    }
    models::StereoFrame loaded;
    try {
      loaded = replay_.dataset.loadFrame(index);
    } catch (const std::exception& e) {
      std::lock_guard lock(replay_.mutex);
      error_ = "replay " + replay_.dir + ": " + e.what();
      return DeviceStatus::kFault;
    }
    loaded.frame_id = replay_.frame_id;
    {
      std::lock_guard lock(replay_.mutex);
      replay_.current = std::max(replay_.current, index);
      replay_.now_s = std::max(replay_.now_s, replay_.dataset.frame(replay_.current).stamp_s);
    }
    frame = std::move(loaded);
    return DeviceStatus::kOk;
  }

  std::string lastError() const override {
    std::lock_guard lock(replay_.mutex);
    return error_;
  }

 private:
  Replay& replay_;
  models::StereoRig rig_;
  std::string error_;  ///< Guarded by replay_.mutex.
};

class ReplayArm final : public models::Arm {
 public:
  /// `columns[i]` is the dataset column of joint_names[i].
  ReplayArm(Replay& replay, std::string what, std::vector<std::string> joint_names,
            std::vector<Eigen::Index> columns)
      : replay_(replay),
        joint_names_(std::move(joint_names)),
        columns_(std::move(columns)),
        refusal_("the hardware is a recording (replay of " + replay.dir + "): its " + what +
                 " cannot move") {}

  int dof() const override { return static_cast<int>(joint_names_.size()); }
  const std::vector<std::string>& jointNames() const override { return joint_names_; }

  DeviceStatus read(models::ArmState& state) override {
    const Eigen::Index n = static_cast<Eigen::Index>(columns_.size());
    state.position.resize(n);
    state.velocity.setZero(n);
    state.effort.setZero(n);
    std::lock_guard lock(replay_.mutex);
    const FrameRecord& f = replay_.dataset.frame(replay_.current);
    for (Eigen::Index i = 0; i < n; ++i) {
      state.position[i] = f.joint_positions[columns_[static_cast<std::size_t>(i)]];
    }
    state.stamp_s = f.stamp_s;
    return DeviceStatus::kOk;
  }

  DeviceStatus commandPosition(const Eigen::VectorXd&) override {
    std::lock_guard lock(replay_.mutex);
    refused_ = true;
    return DeviceStatus::kUnsupported;
  }

  std::string lastError() const override {
    std::lock_guard lock(replay_.mutex);
    return refused_ ? refusal_ : std::string();
  }

 private:
  Replay& replay_;
  const std::vector<std::string> joint_names_;
  const std::vector<Eigen::Index> columns_;
  const std::string refusal_;
  bool refused_ = false;  ///< Guarded by replay_.mutex.
};

class ReplayClock final : public models::Clock {
 public:
  explicit ReplayClock(Replay& replay) : replay_(replay) {}

  double now_s() const override {
    std::lock_guard lock(replay_.mutex);
    return replay_.now_s;
  }

  DeviceStatus waitFor(double period_s) override {
    std::lock_guard lock(replay_.mutex);
    if (!std::isfinite(period_s) || !(period_s > 0)) {
      error_ = "replay " + replay_.dir + ": waitFor period must be finite and > 0, got " +
               csv::format(period_s) + " s";
      return DeviceStatus::kInvalidInput;
    }
    replay_.now_s += period_s;
    return DeviceStatus::kOk;
  }

  std::string lastError() const override {
    std::lock_guard lock(replay_.mutex);
    return error_;
  }

 private:
  Replay& replay_;
  std::string error_;  ///< Guarded by replay_.mutex.
};

[[noreturn]] void refuse(const std::string& dir, const std::string& why) {
  throw std::invalid_argument("replay " + dir + ": " + why);
}

Dataset openDataset(const std::string& dir) {
  if (!fs::is_directory(dir)) refuse(dir, "no such folder");
  try {
    return Dataset::open(dir);
  } catch (const std::exception& e) {
    refuse(dir, e.what());
  }
}

models::StereoRig believedRig(const Dataset& dataset, const models::StereoRig& rig) {
  const std::string path = dataset.calibrationPath();
  if (path.empty()) return rig;
  try {
    return calibration::readStereoCalibration(path).rig;
  } catch (const std::exception& e) {
    refuse(dataset.dir(), e.what());
  }
}

std::vector<Eigen::Index> columnsOf(const Dataset& dataset,
                                    const std::vector<std::string>& joints) {
  const std::vector<std::string>& recorded = dataset.info().joint_names;
  std::vector<Eigen::Index> columns;
  for (const std::string& name : joints) {
    const auto it = std::find(recorded.begin(), recorded.end(), name);
    if (it == recorded.end()) {
      refuse(dataset.dir(), "the recording has no joint '" + name + "' of the Robot DB");
    }
    columns.push_back(static_cast<Eigen::Index>(it - recorded.begin()));
  }
  return columns;
}

}  // namespace

struct ReplayHardware::Impl {
  Replay replay;
  std::optional<ReplayCamera> camera;
  std::optional<ReplayArm> arm;
  std::optional<ReplayArm> platform;
  std::optional<ReplayClock> clock;
  models::HardwareSet devices;
};

ReplayHardware::ReplayHardware(const std::string& dir, const models::RobotModel& robot,
                               const models::StereoRig& rig)
    : impl_(std::make_unique<Impl>()) {
  Replay& r = impl_->replay;
  r.dir = dir;
  r.dataset = openDataset(dir);
  if (!r.dataset.info().has_right) {
    refuse(dir, "the recording has no right images; the stereo camera needs both");
  }
  const std::vector<std::string> platform_joints = robot.platformJointNames();
  const std::vector<std::string> arm_joints = robot.armJointNames();
  std::vector<Eigen::Index> platform_columns = columnsOf(r.dataset, platform_joints);
  std::vector<Eigen::Index> arm_columns = columnsOf(r.dataset, arm_joints);
  if (r.dataset.size() == 0) refuse(dir, "the recording has no frames");
  r.frame_id = recordedCameraName(dir);
  r.now_s = r.dataset.frame(0).stamp_s;

  impl_->camera.emplace(r, believedRig(r.dataset, rig));
  impl_->arm.emplace(r, "arm", arm_joints, std::move(arm_columns));
  impl_->platform.emplace(r, "platform", platform_joints, std::move(platform_columns));
  impl_->clock.emplace(r);

  models::HardwareSet& set = impl_->devices;
  set.name = "replay of " + dir;
  set.clock = &*impl_->clock;
  set.arm = &*impl_->arm;
  set.platform = &*impl_->platform;
  set.stereo = &*impl_->camera;
  set.can_move = false;
  set.why_not_moving =
      "the hardware is a recording (replay of " + dir + "): its arm and platform cannot move";
}

ReplayHardware::~ReplayHardware() = default;

models::HardwareSet& ReplayHardware::devices() { return impl_->devices; }

const Dataset& ReplayHardware::dataset() const { return impl_->replay.dataset; }

}  // namespace linework::datasets
