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
