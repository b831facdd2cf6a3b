// A recorded dataset (datasets/FORMAT.md; e.g. `linework run --record DIR`) as the
// hardware the agents drive (models/hardware/hardware_set.hpp): its stereo frames in
// order with their stamps, its recorded joint positions as a read-only arm and platform,
// and a clock that follows the stamps. Nothing moves: motion commands are refused.
//
//   datasets::ReplayHardware replay(dir, robot, rig);
//   agents.run(replay.devices());
//
// Devices (every call returns a DeviceStatus and never throws; DIR is the folder as given):
//
// - stereo: grab() returns the next recorded frame, decoded on the call (index = the
//   dataset's frame index, stamp_s = its stamp, images 8-bit with the channels recorded,
//   pixel-exact; depth_left when the dataset has depth; frame_id = the left camera's name
//   from DIR/estimates/run.yaml (a recording), "" when the dataset does not say). After the
//   last frame, and on every later call: kEndOfStream, lastError() "replay DIR: no more
//   frames (N recorded)". An image that cannot be decoded: kFault, lastError() "replay DIR:
//   <the reader's error naming the file and frame>"; that frame is skipped (the next grab
//   returns the one after it) and the arm, platform and clock stay where they were.
//   rig() is the dataset's calibration (DIR/calibration/...) when it has one, else the
//   `rig` given to the constructor.
// - arm, platform: jointNames()/dof() are the Robot DB's (RobotModel::armJointNames(),
//   platformJointNames()). read() gives the recorded positions of the frame last grabbed
//   (frame 0 before any grab), velocity and effort zero, stamp_s = that frame's stamp;
//   always kOk. commandPosition() is kUnsupported, lastError() "the hardware is a
//   recording (replay of DIR): its arm cannot move" (platform: "its platform cannot move").
// - clock: now_s() follows the stamps: frame 0's stamp before any grab; waitFor(period)
//   adds the period and returns kOk at once (no sleeping); a grab moves it to the grabbed
//   frame's stamp, or leaves it when more time was waited than the recording's gap (it
//   never goes back). A period that is not finite and > 0: kInvalidInput.
// - no force/torque sensor, gripper, bolt features, picker or renderer (nullptr).
//
// Every call locks one mutex shared by the devices (agents call from several threads);
// images are decoded outside it.
#pragma once

#include <memory>
#include <string>

#include <linework/datasets/dataset.hpp>
#include <linework/models/camera.hpp>
#include <linework/models/hardware/hardware_set.hpp>
#include <linework/models/robot.hpp>

namespace linework::datasets {

class ReplayHardware {
 public:
  /// Opens DIR (Dataset::open, images checked to exist, decoded only on grab). Throws
  /// std::invalid_argument with a one-line reason starting "replay DIR: ":
  ///  - "no such folder";
  ///  - the Dataset or calibration reader's error (not a dataset, an unfinished recording,
  ///    a malformed file), e.g. "replay DIR: DIR/dataset.yaml: no dataset.yaml: ...";
  ///  - "the recording has no right images; the stereo camera needs both";
  ///  - "the recording has no joint 'NAME' of the Robot DB" (the first joint of `robot`'s
  ///    platform, then arm, missing from the dataset's joint_names);
  ///  - "the recording has no frames".
  /// `robot` and `rig` are not kept (copies of what is needed are).
  ReplayHardware(const std::string& dir, const models::RobotModel& robot,
                 const models::StereoRig& rig);
  ~ReplayHardware();
  ReplayHardware(const ReplayHardware&) = delete;
  ReplayHardware& operator=(const ReplayHardware&) = delete;

  /// The devices, valid as long as this object: name "replay of DIR", can_move false,
  /// why_not_moving "the hardware is a recording (replay of DIR): its arm and platform
  /// cannot move".
  models::HardwareSet& devices();
  /// The dataset replayed (immutable; e.g. for its ground truth).
  const Dataset& dataset() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace linework::datasets
