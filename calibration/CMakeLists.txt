# calibration/: calibration files now; mono/stereo/hand-eye calibration later.
linework_add_module(calibration
  SOURCES
    src/calibration_file.cpp
  PUBLIC_DEPS linework::models
  PRIVATE_DEPS opencv_core opencv_calib3d)
