# Perturbation spec "movevf": the scenario of issue 7's MoveVF acceptance. The arm's
# kinematics are off by about 2 mm per joint origin and 0.5 deg per joint zero, the stereo
# pair's mount (camera-to-base) by about 5 mm and 1 deg, the stereo calibration a little
# (as in default.yaml), and the bolt sits in the gripper a little off. Images arrive one
# frame late.
# Format and conventions: sim/include/linework/sim/perturbation.hpp.
# The sigmas are per component: a vector of three N(0, s^2) components has an RMS length of
# s sqrt(3), so s = 2 / sqrt(3) = 1.155 mm gives origins off by 2 mm (RMS), and
# s = 5 / sqrt(3) = 2.887 mm, 1 / sqrt(3) = 0.577 deg a mount off by 5 mm and 1 deg (RMS).
format: linework-perturbation
version: 1
description: Issue 7 MoveVF scenario - 2 mm / 0.5 deg arm kinematics, 5 mm / 1 deg camera mount, calibration and grasp errors, one frame of latency.

robot:
  joints:
    all_arm_joints:
      origin: {xyz_mm: {sigma: 1.155}}
      encoder_offset_deg: {sigma: 0.5}
    bolt_grasp:
      origin: {xyz_mm: [{sigma: 0.5}, {sigma: 0.5}, {sigma: 1.0}], rotvec_deg: {sigma: 0.5}}

camera:
  mount: {xyz_mm: {sigma: 2.887}, rotvec_deg: {sigma: 0.577}}
  T_left_right: {xyz_mm: {sigma: 0.2}, rotvec_deg: {sigma: 0.02}}
  left: {fx_px: {sigma: 2.0}, fy_px: {sigma: 2.0}, cx_px: {sigma: 1.5}, cy_px: {sigma: 1.5}, k1: {sigma: 0.005}}
  right: {fx_px: {sigma: 2.0}, fy_px: {sigma: 2.0}, cx_px: {sigma: 1.5}, cy_px: {sigma: 1.5}, k1: {sigma: 0.005}}

sensors:
  image_noise_sigma_dn: 1.0   # for rendered images; the servo's projected points take a px sigma
  latency_frames: 1
