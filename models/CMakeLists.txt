# models/: pose and camera types, Robot DB, Environment DB, CAD import.
# yaml-cpp, KDL and assimp stay private: the public headers need only Eigen.
linework_add_module(models
  SOURCES
    src/errors.cpp
    src/pose.cpp
    src/yaml_io.cpp
    src/camera.cpp
    src/robot.cpp
    src/kinematics.cpp
    src/environment.cpp
    src/mesh_io.cpp
    src/cao_reader.cpp
    src/db.cpp
    src/hardware.cpp
    src/number_text.cpp
    src/log.cpp
    src/atomic_file.cpp
    src/markup_text.cpp
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS yaml-cpp orocos-kdl assimp::assimp spdlog::spdlog)
