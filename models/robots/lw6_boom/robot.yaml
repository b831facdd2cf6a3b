# Robot DB: lw6_boom — a 6-DOF industrial arm on the work platform of an insulated
# aerial boom, with a wrist F/T sensor, a parallel gripper holding an M16x60 bolt,
# and a stereo pair on the platform looking at the work.
#
# Format and kinematic convention: models/include/linework/models/robot.hpp.
# In short: every joint has `origin` = T_parent_joint (the joint frame in the parent
# link at q = 0) and a unit `axis` in that frame; the child link frame is the joint
# frame moved by q (URDF-like, not DH). Lengths in metres, angles in degrees;
# poses are {xyz, rpy_deg} with R = Rz(yaw) Ry(pitch) Rx(roll). Frames are
# right-handed; the world, vehicle, platform and arm base have z up and x pointing
# at the work (the pole). The world frame is the one of the default scene
# (models/scenes/pole_crossarm): the arm base at the shipped state below, ground at
# z = -8.9 m. Where each number comes from is said next to it; see also README.md.
version: 1
name: lw6_boom
description: 6R arm (ABB IRB 2400-class) on an insulated boom platform, M16 bolt in the gripper

# --- Platform: truck, boom slew and boom lift -----------------------------------
# A simplified aerial device: the turret slews about the vertical, and the boom is
# modelled as a vertical lift that carries the work platform 1.5 m in front of the
# slew axis (a real boom moves the platform on an arc; its kinematics are the
# vehicle controller's business, the arm only needs T_world_base). Dimensions are
# those of a typical 12 m-class insulated aerial device (bed ~1.2 m above ground,
# platform height up to ~11 m); they are nominal, not a vendor's.
platform:
  # Vehicle frame on the ground under the slew axis, parked 1.5 m behind the world
  # origin: with the boom at slew 0 and lift 7.7 m the arm base is at the origin.
  T_world_vehicle: {xyz: [-1.5, 0, -8.9], rpy_deg: [0, 0, 0]}
  root_link: vehicle
  joints:
    - name: boom_slew
      type: revolute
      parent: vehicle
      child: turret
      origin: {xyz: [0, 0, 1.2], rpy_deg: [0, 0, 0]}  # turret bearing on the truck bed
      axis: [0, 0, 1]
      limits: {lower_deg: -180, upper_deg: 180, velocity_deg_s: 10}
    - name: boom_lift
      type: prismatic
      parent: turret
      child: boom_platform
      origin: {xyz: [1.5, 0, 0], rpy_deg: [0, 0, 0]}  # platform 1.5 m ahead of the slew axis
      axis: [0, 0, 1]
      limits: {lower_m: 0, upper_m: 10, velocity_m_s: 0.2}
    - name: arm_mount
      type: fixed
      parent: boom_platform
      child: base_link
      origin: {xyz: [0, 0, 0], rpy_deg: [0, 0, 0]}  # arm base bolted to the deck top
    - name: stereo_mount
      type: fixed
      parent: boom_platform
      child: stereo_bar
      # Top of a 1.4 m mast behind and to the left of the arm; yaw and pitch aim
      # the bar's x axis at (1.0, 0, 0.6) in the arm base frame: the scene's
      # Hole_RoadSide_CrossArm, 1.56 m away, seen over the gripper.
      origin: {xyz: [-0.2, 0.6, 1.4], rpy_deg: [0, 30.8, -26.6]}

# --- Arm -----------------------------------------------------------------------
# Kinematics of the ABB IRB 2400 (1.55 m reach) as in ROS-Industrial's
# abb_irb2400_support/urdf/irb2400_macro.xacro: shoulder 0.1 m ahead of and 0.615 m
# above the base, upper arm 0.705 m, elbow offset 0.135 m, forearm 0.258 + 0.497 m to
# the wrist centre, wrist centre to flange 0.085 m (the same numbers as the modified
# DH table d1 0.615, a1 0.1, a2 0.705, a3 0.135, d4 0.755, d6 0.085). Axes 4, 5 and 6
# meet at the wrist centre (a spherical wrist, for the analytic IK). Joint 3 is
# modelled as a serial joint relative to the upper arm. Position and velocity limits
# are ABB's product-specification values as that URDF gives them. Efforts are not
# published and are left out. At q = 0 the arm stands up with the forearm pointing
# forward: wrist centre at (0.855, 0, 1.455), flange at (0.94, 0, 1.455).
arm:
  base_link: base_link
  joints:
    - name: joint_1
      type: revolute
      parent: base_link
      child: link_1
      origin: {xyz: [0, 0, 0], rpy_deg: [0, 0, 0]}
      axis: [0, 0, 1]
      limits: {lower_deg: -180, upper_deg: 180, velocity_deg_s: 150}
    - name: joint_2
      type: revolute
      parent: link_1
      child: link_2
      origin: {xyz: [0.1, 0, 0.615], rpy_deg: [0, 0, 0]}
      axis: [0, 1, 0]
      limits: {lower_deg: -100, upper_deg: 110, velocity_deg_s: 150}
    - name: joint_3
      type: revolute
      parent: link_2
      child: link_3
      origin: {xyz: [0, 0, 0.705], rpy_deg: [0, 0, 0]}
      axis: [0, 1, 0]
      limits: {lower_deg: -60, upper_deg: 65, velocity_deg_s: 150}
    - name: joint_4
      type: revolute
      parent: link_3
      child: link_4
      origin: {xyz: [0.258, 0, 0.135], rpy_deg: [0, 0, 0]}
      axis: [1, 0, 0]
      limits: {lower_deg: -200, upper_deg: 200, velocity_deg_s: 360}
    - name: joint_5
      type: revolute
      parent: link_4
      child: link_5
      origin: {xyz: [0.497, 0, 0], rpy_deg: [0, 0, 0]}  # the wrist centre
      axis: [0, 1, 0]
      limits: {lower_deg: -120, upper_deg: 120, velocity_deg_s: 360}
    - name: joint_6
      type: revolute
      parent: link_5
      child: link_6
      origin: {xyz: [0.085, 0, 0], rpy_deg: [0, 0, 0]}  # link_6 frame on the flange face
      axis: [1, 0, 0]
      limits: {lower_deg: -400, upper_deg: 400, velocity_deg_s: 450}

# --- Tool: F/T sensor, gripper, held bolt ------------------------------------------
# Stack on the flange (ISO 9409 face), along the flange z axis:
#   0 .. 33.3 mm      F/T sensor (ATI Gamma-class: 75.4 mm diameter, 33.3 mm tall)
#   33.3 .. 123.3 mm  gripper body (a generic pneumatic parallel gripper, 80 x 100 x 90 mm)
#   123.3 .. 178.3 mm fingers; they clamp the bolt head (10 mm tall) at 168.3 .. 178.3 mm
# The bolt hangs from the fingers with its axis on the flange z axis; its tip is
# 60 mm below the head, 238.3 mm from the flange.
tool:
  tcp_frame: tool
  joints:
    - name: ft_mount
      type: fixed
      parent: link_6
      child: ft_sensor
      origin: {xyz: [0, 0, 0], rpy_deg: [0, 90, 0]}  # = the flange frame: z out of the flange
    - name: gripper_mount
      type: fixed
      parent: ft_sensor
      child: gripper
      origin: {xyz: [0, 0, 0.0333], rpy_deg: [0, 0, 0]}  # tool side of the sensor
    - name: bolt_grasp
      type: fixed
      parent: gripper
      child: bolt
      origin: {xyz: [0, 0, 0.145], rpy_deg: [0, 0, 0]}  # bolt frame: under the head
  held_object:
    kind: bolt
    designation: M16x60 hex bolt (ISO 4017), 45 deg chamfered tip
    link: bolt
    tip_frame: bolt_tip
    shank_diameter_m: 0.016  # M16 major diameter
    length_m: 0.060          # under the head to the tip
    chamfer_m: 0.0015        # 45 deg: tip face 13 mm across, just inside the 13.55 mm minor
                             # diameter of M16x2 (an ISO 4753 chamfered end)

# --- Links and their shapes ------------------------------------------------------
# Shapes are simple primitives sized to the IRB 2400's outline (no vendor meshes:
# their licence does not allow redistribution); the bolt is a mesh generated by
# meshes/make_bolt_mesh.py. Masses are given where they are known.
links:
  - name: vehicle
    colour_rgba: [0.9, 0.9, 0.9, 1]
    shapes:
      - {type: box, size_m: [7.5, 2.5, 1.2], origin: {xyz: [-2.5, 0, 0.6]}}  # truck body
  - name: turret
    colour_rgba: [0.95, 0.8, 0.1, 1]
    shapes:
      - {type: cylinder, radius_m: 0.45, length_m: 0.5, origin: {xyz: [0, 0, 0.25]}}
  - name: boom_platform
    colour_rgba: [0.95, 0.8, 0.1, 1]
    shapes:
      - {type: box, size_m: [1.2, 1.4, 0.1], origin: {xyz: [-0.3, 0.2, -0.05]}}  # deck
      - {type: cylinder, radius_m: 0.03, length_m: 1.4, origin: {xyz: [-0.2, 0.6, 0.7]}}  # camera mast
      # Last 2 m of the fibreglass boom, drawn from the deck's back edge down and back
      # at 45 deg toward the turret.
      - {type: cylinder, radius_m: 0.1, length_m: 2.0, origin: {xyz: [-1.6, 0, -0.8], rpy_deg: [0, 45, 0]}}
  - name: base_link
    colour_rgba: [1, 0.43, 0, 1]  # ABB orange
    shapes:
      - {type: box, size_m: [0.6, 0.5, 0.25], origin: {xyz: [0, 0, 0.125]}}
  - name: link_1
    colour_rgba: [1, 0.43, 0, 1]
    shapes:
      - {type: cylinder, radius_m: 0.2, length_m: 0.35, origin: {xyz: [0, 0, 0.425]}}
  - name: link_2
    colour_rgba: [1, 0.43, 0, 1]
    shapes:
      - {type: box, size_m: [0.16, 0.14, 0.86], origin: {xyz: [0, 0, 0.3525]}}  # upper arm
  - name: link_3
    colour_rgba: [1, 0.43, 0, 1]
    shapes:
      - {type: box, size_m: [0.42, 0.2, 0.26], origin: {xyz: [0.06, 0, 0.1]}}  # elbow housing
  - name: link_4
    colour_rgba: [1, 0.43, 0, 1]
    shapes:
      - {type: cylinder, radius_m: 0.06, length_m: 0.42, origin: {xyz: [0.23, 0, 0], rpy_deg: [0, 90, 0]}}
  - name: link_5
    colour_rgba: [1, 0.43, 0, 1]
    shapes:
      - {type: cylinder, radius_m: 0.055, length_m: 0.12, origin: {xyz: [0, 0, 0], rpy_deg: [90, 0, 0]}}
  - name: link_6
    colour_rgba: [0.3, 0.3, 0.3, 1]
    shapes:
      - {type: cylinder, radius_m: 0.04, length_m: 0.01, origin: {xyz: [-0.005, 0, 0], rpy_deg: [0, 90, 0]}}
  - name: ft_sensor
    colour_rgba: [0.75, 0.75, 0.78, 1]
    mass_kg: 0.255  # ATI Gamma, aluminium, as published
    shapes:
      - {type: cylinder, radius_m: 0.0377, length_m: 0.0333, origin: {xyz: [0, 0, 0.01665]}}
  - name: gripper
    colour_rgba: [0.2, 0.3, 0.6, 1]
    mass_kg: 1.2  # typical for the 80 mm-jaw pneumatic class
    shapes:
      - {type: box, size_m: [0.08, 0.1, 0.09], origin: {xyz: [0, 0, 0.045]}}  # body
      - {type: box, size_m: [0.012, 0.03, 0.055], origin: {xyz: [-0.018, 0, 0.1175]}}  # finger
      - {type: box, size_m: [0.012, 0.03, 0.055], origin: {xyz: [0.018, 0, 0.1175]}}  # finger
  - name: bolt
    colour_rgba: [0.55, 0.55, 0.58, 1]
    mass_kg: 0.133  # steel, 7850 kg/m^3, from the mesh volume
    shapes:
      - {type: mesh, file: meshes/bolt_m16x60.obj}
  - name: stereo_bar
    colour_rgba: [0.15, 0.15, 0.15, 1]
    shapes:
      - {type: box, size_m: [0.05, 0.4, 0.05]}

# --- Named frames ---------------------------------------------------------------------
frames:
  # ISO 9787 mechanical interface frame: z out of the flange, x pointing down at q = 0.
  - {name: flange, link: link_6, origin: {xyz: [0, 0, 0], rpy_deg: [0, 90, 0]}}
  # Tool centre point: centre of the clamped bolt head, z along the bolt toward its tip.
  - {name: tool, link: gripper, origin: {xyz: [0, 0, 0.14]}}
  # Bolt tip: centre of the chamfered end face, z out of the tip (the insertion direction).
  - {name: bolt_tip, link: bolt, origin: {xyz: [0, 0, 0.06]}}

# --- Sensors ------------------------------------------------------------------------
sensors:
  stereo:
    # Two 640x480 cameras, ~60 deg horizontal field of view, 0.3 m baseline along the
    # bar (left camera at +y of the bar, right at -y); the right camera's pose comes
    # from the calibration (T_right_left), not from this file.
    link: stereo_bar
    frame: stereo_left
    origin: {xyz: [0, 0.15, 0], rpy_deg: [-90, 0, -90]}  # camera frame: x right, y down, z along the bar's x
    calibration: stereo.yaml
  ft:
    # Measurement frame on the tool-side face, axes as the flange frame. Ranges of
    # the ATI Gamma SI-130-10 calibration (check against your sensor's certificate).
    link: ft_sensor
    frame: ft_frame
    origin: {xyz: [0, 0, 0.0333]}
    force_range_N: [130, 130, 400]
    torque_range_Nm: [10, 10, 10]

# As shipped: the platform lifted to put the arm base 8.9 m above the ground (the world
# origin), the arm ready below and in front of the scene's hole: bolt along +x, its tip
# at (0.928, 0, 0.557), 71.5 mm short of and 42.6 mm below the hole entry (1.0, 0, 0.6).
# The bolt is kept out of the stereo pair's line of sight to the hole: with the tip level
# with the entry (joint_2 15, joint_5 -75) it hid part of the hole in one image in 5 of
# 100 seeded runs, and Find cannot measure a hole it does not see. The elbow is folded
# (joint_3 60 of 65 deg): the hole is close for an arm of this size; inserting moves
# joint_3 away from its limit. The arm and vehicle controllers rewrite the block below.
state:
  # Present joint positions (rewritten by saveRobotState): revolute in degrees,
  # prismatic in metres.
  revolute_deg:
    boom_slew: 0
    joint_1: 0
    joint_2: 20
    joint_3: 60
    joint_4: 0
    joint_5: -80
    joint_6: 0
  prismatic_m:
    boom_lift: 7.7
