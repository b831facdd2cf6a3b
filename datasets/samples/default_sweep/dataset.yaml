# Linework dataset: see datasets/FORMAT.md
format: linework-dataset
version: 1
name: default_sweep
description: "Synthetic: robot 'lw6_boom' in scene 'pole_crossarm', seed 3; gray"
created_by: linework dataset synth --sweep default --seed 3; linework dataset convert /tmp/hds_s3/rgb --gray
frame_count: 21
calibration: calibration/stereo.yaml
images: {width: 640, height: 480, channels: 1, right: true, depth: false, depth_scale_m: 1e-04}
robot:
  joints: [joint_1, joint_2, joint_3, joint_4, joint_5, joint_6, boom_slew, boom_lift]
  tool_pose: true
