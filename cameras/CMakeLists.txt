# cameras/: live stereo cameras behind the hardware seam (models/hardware/stereo_camera.hpp):
# GenICam cameras through Aravis, UVC webcams through OpenCV's VideoCapture, the camera
# config file, and the stamp pairing they share. Aravis, GLib and OpenCV stay private.
linework_add_module(cameras
  SOURCES
    src/camera_config.cpp
    src/stamp_pairer.cpp
    src/pixel_format.cpp
    src/aravis_stereo_camera.cpp
    src/opencv_stereo_camera.cpp
    src/live_stereo_camera.cpp
  PUBLIC_DEPS linework::models
  PRIVATE_DEPS linework::calibration PkgConfig::ARAVIS yaml-cpp opencv_core opencv_imgproc
               opencv_videoio)
# The YAML helpers of models/src are private to models; the camera config is read with the
# same located-error helpers (as sim/ and datasets/ do).
target_include_directories(linework_cameras PRIVATE ${PROJECT_SOURCE_DIR}/models/src)
