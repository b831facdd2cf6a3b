# Perturbation spec "default": how the simulated lw6_boom robot, its stereo pair and the
# pole_crossarm scene differ from their nominal models in a typical setup with a calibrated
# stereo pair (uncalibrated.yaml: the same with data-sheet camera errors).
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
description: Typical uncalibrated errors of the lw6_boom robot, its stereo pair and the pole_crossarm scene.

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
  # The stereo bar on its 1.4 m mast: mounting error (the whole rig moves). Hand-eye
  # calibration is not assumed: this is what MoveVF's endpoint closed loop removes.
  mount: {xyz_mm: {sigma: 2.0}, rotvec_deg: {sigma: 0.3}}
  # The pair is calibrated (`linework calibrate stereo`). Modelled as small independent
  # errors: fx, fy 0.8 px (0.15 %, the calibration benchmark's focal errors), cx, cy 0.2 px,
  # T_left_right 0.1 mm / 0.01 deg. This is an assumption, not a measurement of the lw6
  # pair: what Find's depth needs is the disparity error (cx_left - cx_right with the
  # rotation about y), which a stereo calibration determines much better than each cx
  # alone (the two are correlated; README "Benchmarks" notes cx's own sd of 1.4 px for a
  # 20-view 640x480 calibration). These values give a disparity error of about 0.3 px,
  # 4 mm of depth at 1.5 m. sim/perturbations/uncalibrated.yaml has data-sheet errors
  # instead (2 px, 1.5 px, 0.02 deg), under which Find's depth at 1.5 m is off by
  # centimetres (vision/find.hpp).
  T_left_right: {xyz_mm: {sigma: 0.1}, rotvec_deg: {sigma: 0.01}}
  left: {fx_px: {sigma: 0.8}, fy_px: {sigma: 0.8}, cx_px: {sigma: 0.2}, cy_px: {sigma: 0.2}, k1: {sigma: 0.001}}
  right: {fx_px: {sigma: 0.8}, fy_px: {sigma: 0.8}, cx_px: {sigma: 0.2}, cy_px: {sigma: 0.2}, k1: {sigma: 0.001}}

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
