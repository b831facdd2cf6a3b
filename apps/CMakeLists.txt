# apps/: the `linework` command line. It only wires modules.
add_executable(linework
  src/main.cpp
  src/cli_inputs.cpp
  src/apriltag_command.cpp
  src/data_paths.cpp
  src/models_commands.cpp
  src/inspect_command.cpp
  src/render_command.cpp
  src/dataset_commands.cpp
  src/triangulate_command.cpp
  src/command_set.cpp
  src/calibrate_command.cpp
  src/calibrate_handeye_command.cpp
  src/find_command.cpp
  src/track_command.cpp
  src/tasks_command.cpp
  src/tasks_teach_command.cpp
  src/run_command.cpp
  src/agent_command.cpp
  src/replay_command.cpp
  src/eval_command.cpp
  src/tune_vf_command.cpp
  src/capture_command.cpp
  src/view_selection.cpp
  src/stop_signal.cpp)
# opencv_imgcodecs: `linework render` writes its PNG with cv::imwrite.
target_link_libraries(linework PRIVATE linework::models linework::calibration linework::sim
                      linework::datasets linework::vision linework::servo linework::tasks
                      linework::agents linework::system linework::sim_system linework::cameras
                      CLI11::CLI11 opencv_core opencv_imgcodecs)
target_compile_definitions(linework PRIVATE LINEWORK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(linework PRIVATE -Wall -Wextra)
install(TARGETS linework RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
