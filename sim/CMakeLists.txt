# sim/: MuJoCo world from the DBs, headless EGL rendering, simulated devices,
# perturbations (truth that differs from the model), calibration targets.
# MuJoCo, EGL and OpenCV stay private.
linework_add_module(sim
  SOURCES
    src/mjcf_builder.cpp
    src/world.cpp
    src/sim_devices.cpp
    src/renderer.cpp
    src/sim_camera.cpp
    src/perturbation.cpp
    src/targets.cpp
    src/synth.cpp
    src/servo_features.cpp
  PUBLIC_DEPS linework::models linework::vision
  PRIVATE_DEPS linework::datasets mujoco::mujoco OpenGL::EGL OpenGL::OpenGL yaml-cpp apriltag::apriltag
               opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d)
# The YAML helpers of models/src are private to models; sim reads its perturbation
# spec with the same located-error helpers.
target_include_directories(linework_sim PRIVATE ${PROJECT_SOURCE_DIR}/models/src
                                               ${PROJECT_SOURCE_DIR}/datasets/src)
