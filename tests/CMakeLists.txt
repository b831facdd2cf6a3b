# One GoogleTest executable per abstraction; see cmake/LineworkHelpers.cmake.
linework_add_test(models_pose_test SOURCES models/pose_test.cpp DEPS linework::models LABELS models)
linework_add_test(models_camera_test SOURCES models/camera_test.cpp DEPS linework::models LABELS models)
linework_add_test(models_robot_test SOURCES models/robot_test.cpp DEPS linework::models LABELS models)
linework_add_test(models_environment_test SOURCES models/environment_test.cpp DEPS linework::models LABELS models)
linework_add_test(models_mesh_test SOURCES models/mesh_test.cpp DEPS linework::models LABELS models)
linework_add_test(models_number_text_test SOURCES models/number_text_test.cpp DEPS linework::models LABELS models)
linework_add_test(models_markup_text_test SOURCES models/markup_text_test.cpp DEPS linework::models LABELS models)
linework_add_test(calibration_file_test SOURCES calibration/calibration_file_test.cpp
                  DEPS linework::calibration LABELS calibration)
linework_add_test(agents_message_test SOURCES agents/message_test.cpp DEPS linework::agents LABELS agents)
linework_add_test(agents_bus_test SOURCES agents/bus_test.cpp DEPS linework::agents LABELS agents)
linework_add_test(agents_bus_dispatcher_test SOURCES agents/bus_dispatcher_test.cpp DEPS linework::agents
                  LABELS agents)
linework_add_test(apps_cli_test SOURCES apps/cli_test.cpp DEPS linework::calibration LABELS apps RUNS_CLI)
linework_add_test(apps_track_cli_test SOURCES apps/track_cli_test.cpp DEPS linework::vision linework::models
                  LABELS apps RUNS_CLI)
linework_add_test(apps_calibrate_cli_test SOURCES apps/calibrate_cli_test.cpp
                  DEPS linework::calibration linework::sim nlohmann_json::nlohmann_json LABELS apps RUNS_CLI)
linework_add_test(apps_dataset_synth_target_cli_test SOURCES apps/dataset_synth_target_cli_test.cpp
                  DEPS linework::calibration linework::datasets LABELS apps RUNS_CLI)
linework_add_test(apps_calibrate_target_cli_test SOURCES apps/calibrate_target_cli_test.cpp
                  DEPS linework::calibration LABELS apps RUNS_CLI)
linework_add_test(sim_world_test SOURCES sim/world_test.cpp DEPS linework::sim LABELS sim)
linework_add_test(sim_render_test SOURCES sim/render_test.cpp DEPS linework::sim LABELS sim)
linework_add_test(sim_perturbation_test SOURCES sim/perturbation_test.cpp DEPS linework::sim LABELS sim)
linework_add_test(sim_targets_test SOURCES sim/targets_test.cpp DEPS linework::sim linework::calibration
                  LABELS sim)
linework_add_test(sim_target_background_test SOURCES sim/target_background_test.cpp
                  DEPS linework::sim linework::calibration LABELS sim)
linework_add_test(datasets_dataset_test SOURCES datasets/dataset_test.cpp DEPS linework::datasets
                  LABELS datasets)
linework_add_test(sim_synth_test SOURCES sim/synth_test.cpp DEPS linework::sim linework::datasets
                  LABELS sim)
linework_add_test(vision_triangulation_test SOURCES vision/triangulation_test.cpp
                  DEPS linework::vision linework::calibration LABELS vision)
linework_add_test(servo_trajectory_test SOURCES servo/trajectory_test.cpp
                  DEPS linework::servo LABELS servo)
linework_add_test(servo_cartesian_trajectory_test SOURCES servo/cartesian_trajectory_test.cpp
                  DEPS linework::servo LABELS servo)
linework_add_test(servo_ik_test SOURCES servo/ik_test.cpp
                  DEPS linework::servo LABELS servo)
linework_add_test(servo_arm_controller_test SOURCES servo/arm_controller_test.cpp
                  DEPS linework::servo linework::sim LABELS servo)
linework_add_test(servo_move_p_test SOURCES servo/move_p_test.cpp
                  DEPS linework::servo linework::sim LABELS servo)
linework_add_test(calibration_targets_test SOURCES calibration/targets_test.cpp
                  DEPS linework::calibration linework::sim opencv_core opencv_aruco LABELS calibration)
linework_add_test(calibration_stereo_test SOURCES calibration/stereo_calibration_test.cpp
                  DEPS linework::calibration linework::sim LABELS calibration)
# ViSP's real circle-grid photographs (Debian visp-images-data) against cv::calibrateCamera.
linework_add_test(calibration_visp_circle_grid_test SOURCES calibration/visp_circle_grid_test.cpp
                  DEPS linework::calibration opencv_core opencv_calib3d LABELS calibration)
linework_add_test(calibration_hand_eye_test SOURCES calibration/hand_eye_test.cpp
                  DEPS linework::calibration linework::sim LABELS calibration)
linework_add_test(calibration_export_test SOURCES calibration/camera_export_test.cpp
                  DEPS linework::calibration LABELS calibration)
linework_add_test(calibration_rectification_test SOURCES calibration/rectification_test.cpp
                  DEPS linework::calibration linework::sim LABELS calibration)
linework_add_test(vision_hole_detection_test SOURCES vision/hole_detection_test.cpp
                  DEPS linework::vision linework::sim LABELS vision)
linework_add_test(vision_bolt_features_test SOURCES vision/bolt_features_test.cpp DEPS linework::vision
                  LABELS vision)
linework_add_test(vision_find_test SOURCES vision/find_test.cpp
                  DEPS linework::vision linework::sim LABELS vision)
linework_add_test(apps_find_cli_test SOURCES apps/find_cli_test.cpp LABELS apps RUNS_CLI)
linework_add_test(apps_apriltag_cli_test SOURCES apps/apriltag_cli_test.cpp
                  DEPS linework::sim linework::vision LABELS apps RUNS_CLI)
linework_add_test(vision_tracker_test SOURCES vision/tracker_test.cpp
                  DEPS linework::vision linework::sim linework::datasets LABELS vision)
linework_add_test(vision_apriltag_test SOURCES vision/apriltag_test.cpp
                  DEPS linework::vision linework::sim LABELS vision)
linework_add_test(vision_clicked_pose_test SOURCES vision/clicked_pose_test.cpp DEPS linework::vision
                  LABELS vision)
linework_add_test(tasks_sheet_test SOURCES tasks/sheet_test.cpp
                  DEPS linework::tasks LABELS tasks)
linework_add_test(tasks_registry_test SOURCES tasks/registry_test.cpp
                  DEPS linework::tasks LABELS tasks)
# A command plugin loaded at run time by the registry and CLI tests.
add_library(linework_test_plugin MODULE tasks/test_plugin.cpp)
target_link_libraries(linework_test_plugin PRIVATE linework::tasks)
add_dependencies(tasks_registry_test linework_test_plugin)
target_compile_definitions(tasks_registry_test PRIVATE
                           LINEWORK_TEST_PLUGIN="$<TARGET_FILE:linework_test_plugin>")
linework_add_test(tasks_planner_test SOURCES tasks/planner_test.cpp
                  DEPS linework::tasks LABELS tasks)
linework_add_test(tasks_key_values_test SOURCES tasks/key_values_test.cpp
                  DEPS linework::tasks LABELS tasks)
linework_add_test(apps_tasks_cli_test SOURCES apps/tasks_cli_test.cpp LABELS apps RUNS_CLI)
if(TARGET apps_tasks_cli_test)
  target_compile_definitions(apps_tasks_cli_test PRIVATE
                             LINEWORK_TEST_PLUGIN="$<TARGET_FILE:linework_test_plugin>")
  add_dependencies(apps_tasks_cli_test linework_test_plugin)
endif()
linework_add_test(servo_pose_streamer_test SOURCES servo/pose_streamer_test.cpp
                  DEPS linework::servo linework::sim LABELS servo)
linework_add_test(apps_tasks_teach_cli_test SOURCES apps/tasks_teach_cli_test.cpp LABELS apps RUNS_CLI)

linework_add_test(servo_move_vf_error_test SOURCES servo/move_vf_error_test.cpp
                  DEPS linework::servo LABELS servo)
linework_add_test(servo_move_vf_test SOURCES servo/move_vf_test.cpp
                  DEPS linework::servo linework::sim linework::calibration LABELS servo)
linework_add_test(apps_tune_vf_cli_test SOURCES apps/tune_vf_cli_test.cpp LABELS apps RUNS_CLI)
# The ranking, intervals and warnings of `linework tune-vf` (apps/src/gain_ranking.cpp) and
# its MoveVF phase split (apps/src/movevf_phases.cpp), without simulations.
linework_add_test(apps_gain_ranking_test
                  SOURCES apps/gain_ranking_test.cpp ${PROJECT_SOURCE_DIR}/apps/src/gain_ranking.cpp
                          ${PROJECT_SOURCE_DIR}/apps/src/movevf_phases.cpp
                  LABELS apps)
target_include_directories(apps_gain_ranking_test PRIVATE ${PROJECT_SOURCE_DIR}/apps/src)

linework_add_test(servo_move_fc_test SOURCES servo/move_fc_test.cpp
                  DEPS linework::servo linework::sim LABELS servo)

# Datasets: recorder and run folders, evaluation, importers, and the
# replay/eval/import CLI on the committed sample dataset (datasets/samples/default_sweep).
linework_add_test(datasets_recorder_test SOURCES datasets/recorder_test.cpp
                  DEPS linework::datasets LABELS datasets)
linework_add_test(datasets_evaluation_test SOURCES datasets/evaluation_test.cpp
                  DEPS linework::datasets LABELS datasets)
linework_add_test(datasets_trajectory_metrics_test SOURCES datasets/trajectory_metrics_test.cpp
                  DEPS linework::datasets LABELS datasets)
linework_add_test(datasets_import_test SOURCES datasets/import_test.cpp
                  DEPS linework::datasets linework::calibration opencv_core opencv_imgcodecs
                  LABELS datasets)
linework_add_test(datasets_rosbag_test SOURCES datasets/rosbag_test.cpp datasets/rosbag_test_bags.cpp
                  DEPS linework::datasets linework::calibration opencv_core opencv_imgcodecs
                       linework_rosbag
                  LABELS datasets)
# The test's bag writer includes the ROS 1 message headers, which are not valid C++20.
set_source_files_properties(datasets/rosbag_test_bags.cpp PROPERTIES COMPILE_OPTIONS "-std=c++17")
linework_add_test(apps_rosbag_cli_test SOURCES apps/rosbag_cli_test.cpp
                  DEPS linework::datasets nlohmann_json::nlohmann_json LABELS apps datasets RUNS_CLI)
linework_add_test(datasets_replay_hardware_test SOURCES datasets/replay_hardware_test.cpp
                  DEPS linework::datasets LABELS datasets)
linework_add_test(apps_datasets_cli_test SOURCES apps/datasets_cli_test.cpp
                  DEPS linework::datasets nlohmann_json::nlohmann_json LABELS apps datasets RUNS_CLI)

linework_add_test(system_test SOURCES system/system_test.cpp
                  DEPS linework::system linework::sim_system linework::agents linework::tasks
                       linework::datasets linework::calibration nlohmann_json::nlohmann_json
                  LABELS system)
# The agents on fake hardware (tests/support/fake_hardware.hpp): no simulator.
linework_add_test(system_agents_test SOURCES system/agents_test.cpp
                  DEPS linework::system linework::agents linework::tasks linework::datasets
                  LABELS system)
linework_add_test(apps_run_cli_test SOURCES apps/run_cli_test.cpp
                  DEPS linework::system linework::sim_system linework::agents linework::datasets nlohmann_json::nlohmann_json
                  LABELS system apps RUNS_CLI)
# report.html (report/): the page writer, and the pages of `linework eval` and `linework run`
# opened in headless Chromium (scripts/install-deps.sh installs it; without it they fail).
linework_add_test(models_atomic_file_test SOURCES models/atomic_file_test.cpp
                  DEPS linework::models LABELS models)
linework_add_test(report_html_page_test SOURCES report/html_page_test.cpp
                  DEPS linework::report yaml-cpp LABELS report)
linework_add_test(apps_html_report_browser_test SOURCES apps/html_report_browser_test.cpp
                  DEPS linework::report opencv_core opencv_imgcodecs LABELS apps report RUNS_CLI)

# Vision (pose refinement, helper trk): the crossarm's pose refined on one rendered stereo pair
# from the Environment DB prior, seeded default perturbations; refusals; findHole with it.
linework_add_test(vision_pose_refinement_test SOURCES vision/pose_refinement_test.cpp
                  DEPS linework::vision linework::sim LABELS vision)

# Vision (cloud registration): the model registered to the SGBM stereo cloud
# (degeneracy kept at the prior, refusals), on synthetic clouds and the rendered scene.
linework_add_test(vision_cloud_registration_test SOURCES vision/cloud_registration_test.cpp
                  DEPS linework::vision linework::sim LABELS vision)

# Cameras: the camera config, stamp pairing, Aravis's simulated cameras (in-process Fake
# interface), the V4L2 error path, and `linework capture` (Fake pair; a GigE Vision fake
# camera killed mid-stream).
linework_add_test(cameras_camera_config_test SOURCES cameras/camera_config_test.cpp
                  DEPS linework::cameras linework::models LABELS cameras)
linework_add_test(cameras_stamp_pairer_test SOURCES cameras/stamp_pairer_test.cpp
                  DEPS linework::cameras LABELS cameras)
linework_add_test(cameras_pixel_format_test SOURCES cameras/pixel_format_test.cpp
                  DEPS linework::cameras LABELS cameras)
linework_add_test(cameras_aravis_stereo_camera_test SOURCES cameras/aravis_stereo_camera_test.cpp
                  DEPS linework::cameras LABELS cameras)
linework_add_test(cameras_opencv_stereo_camera_test SOURCES cameras/opencv_stereo_camera_test.cpp
                  DEPS linework::cameras LABELS cameras)
linework_add_test(apps_capture_cli_test SOURCES apps/capture_cli_test.cpp
                  DEPS linework::datasets LABELS apps cameras RUNS_CLI)
# The view selection rule of `linework capture --target` (apps/src/view_selection.cpp).
linework_add_test(apps_view_selection_test
                  SOURCES apps/view_selection_test.cpp ${PROJECT_SOURCE_DIR}/apps/src/view_selection.cpp
                  DEPS linework::calibration linework::models LABELS apps)
target_include_directories(apps_view_selection_test PRIVATE ${PROJECT_SOURCE_DIR}/apps/src)
# `linework track --cameras` on the Fake pair (frames read, every one lost).
linework_add_test(apps_track_cameras_cli_test SOURCES apps/track_cameras_cli_test.cpp
                  LABELS apps cameras RUNS_CLI)
# A rendered boom slew: no frame far off the truth is marked ok (synth, replay, eval).
linework_add_test(apps_replay_slew_cli_test SOURCES apps/replay_slew_cli_test.cpp
                  LABELS apps RUNS_CLI)
# `linework replay --cameras` on the Fake pair (a finished run folder of lost frames).
linework_add_test(apps_replay_cameras_cli_test SOURCES apps/replay_cameras_cli_test.cpp
                  DEPS linework::datasets LABELS apps cameras RUNS_CLI)
