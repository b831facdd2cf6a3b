# Linework Environment DB: the default scene, a concrete distribution pole with a steel
# crossarm, three pin insulators and a dead-end suspension insulator, seen from the
# robot on its boom platform. Format: models/include/linework/models/environment.hpp.
#
# Frames and units
# - Lengths in metres, angles in degrees; every pose is {xyz, rpy_deg} of the object in
#   its parent (R = Rz(yaw) Ry(pitch) Rx(roll)), features are posed in their object.
# - World frame: origin at the robot arm's base frame on the boom platform (see
#   T_world_robot_base), x forward (towards the pole), y to the left, z up. The boom
#   holds the arm base 8.9 m above the ground (ground plane at world z = -8.9 m).
# - The crossarm runs along world y, its front face (the face the robot sees) 1.0 m in
#   front of the arm base at x = 1.0 m, its axis at z = 0.6 m (the boom is set so that
#   the crossarm is a little above the arm base, as in the paper's MoveP target of about
#   64 cm up). Road side is -y, field side +y.
# - Hole_RoadSide_CrossArm (the paper's hole) is straight in front of the arm base:
#   entry centre at world (1.0, 0.0, 0.6), axis +x (the bolt goes in along +x).
#
# Dimensions: TYPICAL values for Japanese 6.6 kV overhead distribution, stated as
# typical, not authoritative; check the maker's drawings before relying on them.
# - Pole: concrete pole, 12 m class, top diameter 190 mm, taper 1/75 (butt diameter
#   190 + 12000/75 = 350 mm), set 2.0 m deep (1/6 of its length).
# - Crossarm: light steel crossarm of 75 x 75 x 3.2 mm square steel pipe, 1800 mm long,
#   through-holes of 18 mm for M16 bolts; modelled as a solid box (the hole depth is
#   the full 75 mm section that a through-bolt crosses).
# - Pin insulators: 6.6 kV high-voltage pin insulators on steel pins; modelled by a
#   cylinder envelope (porcelain about 130 mm across, top about 180 mm above the arm).
# - Suspension insulator: dead-end string of two 180 mm disc insulators, modelled by a
#   cylinder envelope 180 mm across and 300 mm long along the line (+x).
#
# Meshes are primitives, built in code by the mesh builders of
# models/include/linework/models/mesh.hpp (makeBoxWithHoles, makeFrustum), so the sim
# and the CG display always agree with the numbers below. The ViSP tracker models
# (*.cao beside this file) are GENERATED from these primitives by
# Environment::generateTrackerModel (box faces plus a circle at each hole rim;
# cylinders and end circles); tests/models/environment_test.cpp checks that they are
# up to date and rewrites them when run with LINEWORK_UPDATE_GOLDEN=1.
format: linework-environment-db
version: 1
name: pole_crossarm
description: Concrete distribution pole with a steel crossarm, three pin insulators and a dead-end suspension insulator; robot arm base at the world origin on a boom platform 8.9 m above ground.
T_world_robot_base: {xyz: [0, 0, 0], rpy_deg: [0, 0, 0]}
objects:
  - name: Pole
    parent: world
    # Frame at the butt end (bottom) on the pole axis, z up. Top at world z = 1.1 m,
    # 0.5 m above the crossarm axis; butt at 1.1 - 12 = -10.9 m; ground at -8.9 m.
    # Axis at x = 1.175 m: the crossarm's back face (x = 1.075 m) touches the pole,
    # whose diameter at that height is 190 + 500/75 = 196.7 mm.
    pose: {xyz: [1.175, 0.84, -10.9], rpy_deg: [0, 0, 0]}
    mesh: {primitive: cylinder, radius_m: 0.175, top_radius_m: 0.095, length_m: 12, segments: 48}
    tracker_model: pole.cao
    colour_rgb: [0.72, 0.71, 0.68]
    note: Concrete pole, 12 m class, top diameter 190 mm, taper 1/75, set 2.0 m deep (typical Japanese distribution pole, not authoritative).
    features:
      - name: Pole_Top
        type: point
        pose: {xyz: [0, 0, 12]}
      - name: Pole_GroundLine
        type: point
        pose: {xyz: [0, 0, 2]}
        note: Where the pole leaves the ground (2.0 m set depth).
  - name: CrossArm
    parent: Pole
    # Frame at the centre of the section at mid-length, axes as the world's: x towards
    # the pole (the robot sees the -x face), y along the arm (road side -y), z up.
    # World centre (1.0375, 0.84, 0.6) = Pole (1.175, 0.84, -10.9) + (-0.1375, 0, 11.5).
    pose: {xyz: [-0.1375, 0, 11.5], rpy_deg: [0, 0, 0]}
    mesh: {primitive: box, size_m: [0.075, 1.8, 0.075], drill_holes: true, segments: 32}
    tracker_model: crossarm.cao
    colour_rgb: [0.62, 0.64, 0.66]
    note: Light steel crossarm, 75 x 75 x 3.2 mm square steel pipe, 1800 mm long, 18 mm holes for M16 bolts (typical, not authoritative); modelled solid.
    features:
      # Horizontal through-holes 60 mm from each end, axis +x (from the robot's side).
      # rpy_deg [0, 90, 0] turns the hole's z onto the crossarm's +x.
      - name: Hole_RoadSide_CrossArm
        type: hole
        pose: {xyz: [-0.0375, -0.84, 0], rpy_deg: [0, 90, 0]}
        diameter_m: 0.018
        depth_m: 0.075
        note: The paper's bolt-insertion hole; world entry (1.0, 0.0, 0.6), axis +x.
      - name: Hole_FieldSide_CrossArm
        type: hole
        pose: {xyz: [-0.0375, 0.84, 0], rpy_deg: [0, 90, 0]}
        diameter_m: 0.018
        depth_m: 0.075
        note: Holds the bolt of the dead-end suspension insulator.
      # Vertical through-holes for the insulator pins, axis -z (pins go in from above).
      - name: Hole_Pin_RoadSide
        type: hole
        pose: {xyz: [0, -0.75, 0.0375], rpy_deg: [180, 0, 0]}
        diameter_m: 0.018
        depth_m: 0.075
      - name: Hole_Pin_Middle
        type: hole
        pose: {xyz: [0, 0.3, 0.0375], rpy_deg: [180, 0, 0]}
        diameter_m: 0.018
        depth_m: 0.075
      - name: Hole_Pin_FieldSide
        type: hole
        pose: {xyz: [0, 0.75, 0.0375], rpy_deg: [180, 0, 0]}
        diameter_m: 0.018
        depth_m: 0.075
      # Edges and corners the tracker and the Find command can use.
      - name: Edge_CrossArm_FrontTop
        type: edge
        from_m: [-0.0375, -0.9, 0.0375]
        to_m: [-0.0375, 0.9, 0.0375]
      - name: Edge_CrossArm_FrontBottom
        type: edge
        from_m: [-0.0375, -0.9, -0.0375]
        to_m: [-0.0375, 0.9, -0.0375]
      - name: Corner_CrossArm_RoadSide_FrontTop
        type: point
        pose: {xyz: [-0.0375, -0.9, 0.0375]}
      - name: Corner_CrossArm_RoadSide_FrontBottom
        type: point
        pose: {xyz: [-0.0375, -0.9, -0.0375]}
  # Pin insulators: frame on the crossarm's top face at the pin hole, z up.
  - name: Insulator_Pin_RoadSide
    parent: CrossArm
    pose: {xyz: [0, -0.75, 0.0375], rpy_deg: [0, 0, 0]}
    mesh: {primitive: cylinder, radius_m: 0.065, length_m: 0.18, segments: 32}
    tracker_model: pin_insulator.cao
    colour_rgb: [0.93, 0.93, 0.9]
    note: 6.6 kV pin insulator on a steel pin, cylinder envelope 130 mm x 180 mm (typical, not authoritative).
    features:
      - name: Groove_Pin_RoadSide
        type: point
        pose: {xyz: [0, 0, 0.165]}
        note: Top groove where the conductor is tied.
  - name: Insulator_Pin_Middle
    parent: CrossArm
    pose: {xyz: [0, 0.3, 0.0375], rpy_deg: [0, 0, 0]}
    mesh: {primitive: cylinder, radius_m: 0.065, length_m: 0.18, segments: 32}
    tracker_model: pin_insulator.cao
    colour_rgb: [0.93, 0.93, 0.9]
  - name: Insulator_Pin_FieldSide
    parent: CrossArm
    pose: {xyz: [0, 0.75, 0.0375], rpy_deg: [0, 0, 0]}
    mesh: {primitive: cylinder, radius_m: 0.065, length_m: 0.18, segments: 32}
    tracker_model: pin_insulator.cao
    colour_rgb: [0.93, 0.93, 0.9]
  # Dead-end insulator: frame at the exit of Hole_FieldSide_CrossArm on the back face,
  # z along +x (along the line, away from the robot).
  - name: Insulator_Suspension_FieldSide
    parent: CrossArm
    pose: {xyz: [0.0375, 0.84, 0], rpy_deg: [0, 90, 0]}
    mesh: {primitive: cylinder, radius_m: 0.09, length_m: 0.3, segments: 32}
    tracker_model: suspension_insulator.cao
    colour_rgb: [0.93, 0.93, 0.9]
    note: Dead-end string of two 180 mm disc insulators, cylinder envelope 180 mm x 300 mm (typical, not authoritative).
