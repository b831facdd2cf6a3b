cmake_minimum_required(VERSION 3.25)
project(Linework VERSION 0.1.0 DESCRIPTION "Open robot controller for power-distribution-line maintenance"
        LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BUILD_SHARED_LIBS "Build Linework's modules as shared libraries" ON)
option(LINEWORK_BUILD_TESTS "Build the GoogleTest suites" ON)
option(LINEWORK_BUILD_BENCH "Build the benchmarks in bench/" ON)

find_program(LINEWORK_CCACHE ccache)
if(LINEWORK_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${LINEWORK_CCACHE}")
endif()

include(GNUInstallDirs)
# Installed executables and libraries find their siblings without LD_LIBRARY_PATH.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(LineworkHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(orocos_kdl REQUIRED)
find_package(assimp REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core calib3d imgproc imgcodecs)
find_package(CLI11 REQUIRED)
find_package(mujoco 2.2 REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(apriltag REQUIRED)

if(LINEWORK_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

# Modules, in dependency order (DESIGN.md section 3).
add_subdirectory(models)
add_subdirectory(calibration)
add_subdirectory(vision)
add_subdirectory(datasets)
add_subdirectory(sim)
add_subdirectory(agents)
add_subdirectory(apps)

if(LINEWORK_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(LINEWORK_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# Data the executables use at run time: the default Robot and Environment DBs.
install(DIRECTORY models/robots models/scenes DESTINATION ${CMAKE_INSTALL_DATADIR}/linework/models)

include(CMakePackageConfigHelpers)
install(EXPORT LineworkTargets NAMESPACE linework:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Linework)
configure_package_config_file(cmake/LineworkConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/LineworkConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Linework)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/LineworkConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/LineworkConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/LineworkConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Linework)
