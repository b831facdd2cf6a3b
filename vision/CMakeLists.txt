# vision/: triangulation with covariance, hole detection and Find, AprilTag poses,
# model-based frame overlay tracking (ViSP). OpenCV, ViSP and PCL stay private.
linework_add_module(vision
  SOURCES
    src/triangulation.cpp
    src/tracked.cpp
    # Find: hole detection, triangulated hole centre and axis
    src/hole_detection.cpp
    src/find.cpp
    src/bolt_axis_fit.cpp
    src/bolt_features.cpp
    src/bolt_shank_fit.cpp
    # model-based tracking, AprilTag poses, overlays
    src/tracker.cpp
    src/tracker_visp.cpp
    src/tracker_model.cpp
    src/visp_output.cpp
    src/pose_refinement.cpp
    # model registered to the stereo point cloud (tracker initialisation)
    src/cloud_registration.cpp
    src/apriltag.cpp
    src/clicked_pose.cpp
    src/overlay.cpp
  PUBLIC_DEPS linework::models linework::calibration
  PRIVATE_DEPS opencv_core opencv_calib3d opencv_imgproc opencv_imgcodecs ${VISP_LIBRARIES}
               apriltag::apriltag linework_pcl)
target_include_directories(linework_vision SYSTEM PRIVATE ${VISP_INCLUDE_DIRS})
# ViSP 3.5's headers are not valid C++20 (template-id constructors): the tracker's ViSP
# part is compiled as C++17 (see src/tracker_visp.cpp).
set_source_files_properties(src/tracker_visp.cpp PROPERTIES COMPILE_OPTIONS "-std=gnu++17")
