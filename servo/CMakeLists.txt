# servo/: motion planner (jerk-limited trajectories), inverse kinematics, arm and
# vehicle controllers, MoveP, MoveVF, MoveFC. Nothing here reads files.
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
    # online Cartesian streaming, MoveVF (ViSP visual servoing), MoveFC (admittance)
    src/pose_streamer.cpp
    src/move_vf.cpp
    src/move_vf_geometry.cpp
    src/move_vf_error.cpp
    src/move_fc.cpp
  PUBLIC_DEPS linework::models linework::vision
  PRIVATE_DEPS orocos-kdl ${VISP_LIBRARIES})
target_include_directories(linework_servo SYSTEM PRIVATE ${VISP_INCLUDE_DIRS})
# ViSP 3.5's headers are not valid C++20: the file that includes them is C++17.
set_source_files_properties(src/move_vf.cpp PROPERTIES COMPILE_OPTIONS "-std=gnu++17")
