# Perturbation spec "uncalibrated": how the simulated lw6_boom robot, its stereo pair and the
# pole_crossarm scene differ from their nominal models when the stereo pair has only its
# nominal (data-sheet) calibration. default.yaml is the same with a calibrated pair.
# Format and conventions: sim/include/linework/sim/perturbation.hpp. In short:
# - each amount is a number (fixed) or a distribution: {sigma: s}, {mean: m, sigma: s},
#   {uniform: [a, b]}; a 3-vector is a list of three such, or one distribution for all three;
# - a pose error {xyz_mm, rotvec_deg} is the pose of the TRUE frame in the NOMINAL frame, in
#   that frame's own axes (rotvec = rotation axis * angle);
# - every scalar is drawn from its own stream keyed by its name, so a seed gives the same
#   value for an item whatever else this file holds.
# The magnitudes are plausible orders of magnitude, stated as such, not measurements.
format: linework-perturbation
version: 1
description: Typical errors with an uncalibrated stereo pair of the lw6_boom robot, its stereo pair and the pole_crossarm scene.

robot:
  joints:
    # Industrial 6R arms without kinematic calibration are accurate to about 1 mm at the
    # flange: joint origins off by a few tenths of a millimetre and a few hundredths of a
    # degree, zero offsets of the encoders of a few hundredths of a degree.
    all_arm_joints:
      origin: {xyz_mm: {sigma: 0.3}, rotvec_deg: {sigma: 0.03}}
      length_scale: {sigma: 0.0002}       # 200 ppm of each link length
      encoder_offset_deg: {sigma: 0.02}
    # The bolt never sits exactly where the gripper drawing says: grasp error.
    bolt_grasp:
      origin: {xyz_mm: [{sigma: 0.5}, {sigma: 0.5}, {sigma: 1.0}], rotvec_deg: {sigma: 0.5}}

camera:
  # The stereo bar on its 1.4 m mast: mounting error (the whole rig moves).
  mount: {xyz_mm: {sigma: 2.0}, rotvec_deg: {sigma: 0.3}}
  # Right camera relative to the left one: the calibration is good but not perfect.
  T_left_right: {xyz_mm: {sigma: 0.2}, rotvec_deg: {sigma: 0.02}}
  # True minus calibrated intrinsics (px) and distortion.
  left: {fx_px: {sigma: 2.0}, fy_px: {sigma: 2.0}, cx_px: {sigma: 1.5}, cy_px: {sigma: 1.5}, k1: {sigma: 0.005}}
  right: {fx_px: {sigma: 2.0}, fy_px: {sigma: 2.0}, cx_px: {sigma: 1.5}, cy_px: {sigma: 1.5}, k1: {sigma: 0.005}}

environment:
  # Where the crossarm really is versus the Environment DB (the pole leans, the crossarm
  # is bolted a little higher or turned): centimetres and a degree. Find corrects this.
  CrossArm: {xyz_mm: {sigma: 20.0}, rotvec_deg: {sigma: 1.0}}
  # The hole relative to the crossarm: drilling tolerance in the entry plane (x, y),
  # none along the axis (z); its axis a little off square.
  Hole_RoadSide_CrossArm: {xyz_mm: [{sigma: 0.5}, {sigma: 0.5}, 0], rotvec_deg: [{sigma: 0.3}, {sigma: 0.3}, 0]}

sensors:
  image_noise_sigma_dn: 1.0     # Gaussian, 8-bit gray levels
  latency_frames: 1             # images arrive one frame late
  ft_bias_force_N: {sigma: 0.5}
  ft_bias_torque_Nm: {sigma: 0.02}
  ft_noise_sigma_force_N: 0.2
  ft_noise_sigma_torque_Nm: 0.005
