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
  src/calibration_report_page.cpp
  src/calibration_target_command.cpp
  src/output_folders.cpp
  src/sim_target.cpp
  src/calibrate_handeye_command.cpp
  src/find_command.cpp
  src/track_command.cpp
  src/tasks_command.cpp
  src/tasks_teach_command.cpp
  src/run_command.cpp
  src/agent_command.cpp
  src/replay_command.cpp
  src/eval_command.cpp
  src/eval_report_page.cpp
  src/tune_vf_command.cpp
  src/tune_vf_report_page.cpp
  src/gain_ranking.cpp
  src/movevf_phases.cpp
  src/capture_command.cpp
  src/view_selection.cpp
  src/stop_signal.cpp
  src/frame_source.cpp
  src/overlay_caption.cpp)
# opencv_imgcodecs: `linework render` writes its PNG with cv::imwrite.
# cairo: `linework calibrate target` writes its PDF through cairo.
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo cairo-pdf)
target_link_libraries(linework PRIVATE linework::models linework::calibration linework::sim
                      linework::datasets linework::vision linework::servo linework::tasks
                      linework::agents linework::system linework::sim_system linework::cameras linework::report
                      CLI11::CLI11 opencv_core opencv_imgcodecs opencv_imgproc PkgConfig::CAIRO)
# nlohmann_json: `linework tune-vf` writes its summary.json with it.
target_link_libraries(linework PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(linework PRIVATE LINEWORK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(linework PRIVATE -Wall -Wextra)
install(TARGETS linework RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
