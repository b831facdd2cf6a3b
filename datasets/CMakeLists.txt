# datasets/: the dataset format (reader, writer, recorder), estimates (run folders),
# importers (image sequences, EuRoC, ROS 1 bags), the bag export and the offline accuracy
# evaluation.
linework_add_module(datasets
  SOURCES
    src/csv.cpp
    src/dataset.cpp
    src/estimates.cpp
    src/recorder.cpp
    src/evaluation.cpp
    src/evaluation_stats.cpp
    src/relative_pose_error.cpp
    src/trajectory_alignment.cpp
    src/nees_band.cpp
    src/import.cpp
    src/import_util.cpp
    src/replay_hardware.cpp
    src/rosbag_bridge.cpp
    src/rosbag_import.cpp
    src/rosbag_export.cpp
  PUBLIC_DEPS linework::models
  PRIVATE_DEPS linework::calibration yaml-cpp opencv_core opencv_imgcodecs opencv_imgproc
               linework_rosbag)
target_include_directories(linework_datasets PRIVATE ${PROJECT_SOURCE_DIR}/models/src)
# Boost.Math (header-only): the chi-square quantiles of the NEES band (src/nees_band.cpp).
find_package(Boost 1.74 REQUIRED)
target_include_directories(linework_datasets SYSTEM PRIVATE ${Boost_INCLUDE_DIRS})
# The ROS 1 message headers are not valid C++20 (std::allocator<void>::rebind): the file that
# includes them is compiled as C++17 (see src/rosbag_bridge.hpp).
set_source_files_properties(src/rosbag_bridge.cpp PROPERTIES COMPILE_OPTIONS "-std=c++17")
