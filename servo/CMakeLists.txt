# servo/: motion planner (jerk-limited trajectories), inverse kinematics, arm and
# vehicle controllers, MoveP; MoveVF and MoveFC later. Nothing here reads files.
linework_add_module(servo
  SOURCES
    # trajectory generator
    src/trajectory.cpp
    src/cartesian_trajectory.cpp
    # inverse kinematics
    src/ik_numerical.cpp
    src/ik_analytic.cpp
    # arm controller, vehicle controller, MoveP
    src/arm_controller.cpp
    src/vehicle_controller.cpp
    src/move_p.cpp
  PUBLIC_DEPS linework::models
  PRIVATE_DEPS orocos-kdl)
