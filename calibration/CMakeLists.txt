# calibration/: calibration files, targets and their detection, mono and stereo
# calibration (OpenCV initialisation, Ceres refinement), rectification, hand-eye,
# export to ViSP and ROS. OpenCV, Ceres and ViSP stay private.
linework_add_module(calibration
  SOURCES
    src/calibration_file.cpp
    # targets, mono and stereo calibration, report
    src/targets.cpp
    src/target_probe.cpp
    src/stereo_calibration.cpp
    src/grid_symmetry.cpp
    src/circle_centre_bias.cpp
    src/calibration_report.cpp
    # rectification, hand-eye, export/import
    src/rectification.cpp
    src/hand_eye.cpp
    src/camera_export.cpp
    src/visp_bridge.cpp
  PUBLIC_DEPS linework::models
  PRIVATE_DEPS opencv_core opencv_calib3d opencv_imgproc opencv_imgcodecs opencv_features2d
               opencv_aruco Ceres::ceres
               nlohmann_json::nlohmann_json
               apriltag::apriltag ${VISP_LIBRARIES} yaml-cpp)
target_include_directories(linework_calibration SYSTEM PRIVATE ${VISP_INCLUDE_DIRS})
# ViSP 3.5's headers are not valid C++20 (template-id constructors); the one file that
# includes them is compiled as C++17 (see src/visp_bridge.hpp).
set_source_files_properties(src/visp_bridge.cpp PROPERTIES COMPILE_OPTIONS "-std=gnu++17")
