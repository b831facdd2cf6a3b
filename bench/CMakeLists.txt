# Benchmarks print figures; they never fail on time. See README "Benchmarks".

# Rendered stereo pairs per second (SimStereoCamera, 640 x 480). Run from the source tree.
add_executable(sim_render_bench sim_render_bench.cpp)
target_link_libraries(sim_render_bench PRIVATE linework::sim benchmark::benchmark)

# Physics steps per second and real-time factor of the default world (lw6_boom in
# pole_crossarm), at rest and with the bolt in contact in the hole. Run from the source tree.
add_executable(sim_physics_bench sim_physics_bench.cpp)
target_link_libraries(sim_physics_bench PRIVATE linework::sim benchmark::benchmark)
target_include_directories(sim_physics_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# Triangulated points per second: linework::vision::triangulateBatch (each method) against
# cv::undistortPoints + cv::triangulatePoints on the same 10 000 pixel pairs.
add_executable(vision_triangulation_bench vision_triangulation_bench.cpp)
target_link_libraries(vision_triangulation_bench PRIVATE linework::vision opencv_core opencv_calib3d
                      benchmark::benchmark)

# Jerk-limited trajectory: microseconds per DoF, limits and final state over random cases.
add_executable(servo_trajectory_bench servo_trajectory_bench.cpp)
target_link_libraries(servo_trajectory_bench PRIVATE linework::servo benchmark::benchmark)
target_include_directories(servo_trajectory_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# IK success rate and time on 10 000 random reachable poses (numerical, analytic, KDL NR_JL alone).
add_executable(servo_ik_bench servo_ik_bench.cpp)
target_link_libraries(servo_ik_bench PRIVATE linework::servo orocos-kdl benchmark::benchmark)
target_include_directories(servo_ik_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# MoveP in simulation: final position and attitude error.
add_executable(servo_move_p_bench servo_move_p_bench.cpp)
target_link_libraries(servo_move_p_bench PRIVATE linework::servo linework::sim benchmark::benchmark)
target_include_directories(servo_move_p_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# Stereo calibration RMS and time against cv::stereoCalibrate on the same detections.
add_executable(calibration_stereo_bench calibration_stereo_bench.cpp)
target_link_libraries(calibration_stereo_bench PRIVATE linework::calibration linework::sim benchmark::benchmark)
target_include_directories(calibration_stereo_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# Find accuracy in simulation over seeded trials: hole-centre error and covariance consistency.
add_executable(vision_find_bench vision_find_bench.cpp)
target_link_libraries(vision_find_bench PRIVATE linework::vision linework::sim benchmark::benchmark)
target_include_directories(vision_find_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# Model-based tracking: milliseconds per frame, mono and stereo.
add_executable(vision_tracker_bench vision_tracker_bench.cpp)
target_link_libraries(vision_tracker_bench PRIVATE linework::vision linework::sim linework::datasets
                      linework::calibration benchmark::benchmark)
target_include_directories(vision_tracker_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(vision_tracker_bench PRIVATE LINEWORK_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Bus round trip (request -> ack -> result through the broker), inproc and loopback TCP,
# against a bare ZeroMQ REQ/REP round trip on loopback TCP.
add_executable(agents_bus_bench agents_bus_bench.cpp)
target_link_libraries(agents_bus_bench PRIVATE linework::agents cppzmq benchmark::benchmark)

add_executable(servo_move_vf_bench servo_move_vf_bench.cpp)
target_link_libraries(servo_move_vf_bench PRIVATE linework::servo linework::sim linework::calibration
                      linework::system linework::sim_system benchmark::benchmark)
target_include_directories(servo_move_vf_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)

add_executable(servo_move_fc_bench servo_move_fc_bench.cpp)
target_link_libraries(servo_move_fc_bench PRIVATE linework::servo linework::sim linework::system
                      linework::sim_system benchmark::benchmark)
target_include_directories(servo_move_fc_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# `linework replay --rate max` on the sample dataset: frames/s, real-time factor, CPU per frame.
add_executable(datasets_replay_bench datasets_replay_bench.cpp)
target_link_libraries(datasets_replay_bench PRIVATE linework::datasets)
target_compile_definitions(datasets_replay_bench PRIVATE
                           LINEWORK_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           LINEWORK_BENCH_EXE="$<TARGET_FILE:linework>")
add_dependencies(datasets_replay_bench linework)

# Vision (pose refinement, helper trk): the crossarm's pose refined on one rendered stereo pair
# at the robot's default state over seeded default perturbations, and findHole's axis with it.
add_executable(vision_pose_refinement_bench vision_pose_refinement_bench.cpp)
target_link_libraries(vision_pose_refinement_bench PRIVATE linework::vision linework::sim)
target_include_directories(vision_pose_refinement_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# Vision (cloud registration): the crossarm assembly registered to the SGBM cloud
# of one rendered stereo pair from seeded 10-20 mm / 1-2 deg priors; the tracker started there.
add_executable(vision_cloud_registration_bench vision_cloud_registration_bench.cpp)
target_link_libraries(vision_cloud_registration_bench PRIVATE linework::vision linework::sim)
target_include_directories(vision_cloud_registration_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# The held bolt measured in rendered images (vision/bolt_features.hpp): pixel error against
# the true projection, lost frames, cost per stereo pair beside a whole rendered pair.
add_executable(vision_bolt_features_bench vision_bolt_features_bench.cpp)
target_link_libraries(vision_bolt_features_bench PRIVATE linework::vision linework::servo linework::sim
                      linework::calibration)
target_include_directories(vision_bolt_features_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
