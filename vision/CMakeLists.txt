# vision/: triangulation with covariance now; feature detection and tracking later.
linework_add_module(vision SOURCES src/triangulation.cpp PUBLIC_DEPS linework::models PRIVATE_DEPS opencv_core opencv_calib3d)
