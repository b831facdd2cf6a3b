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
# OFF: the controller libraries and their unit tests only, without MuJoCo and EGL (no sim/,
# sim_system/, apps/, bench/; the tests that need the simulator or the CLI are left out).
option(LINEWORK_WITH_SIM "Build the simulation (MuJoCo, EGL), the CLI and the benchmarks" ON)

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
find_package(OpenCV 4 REQUIRED COMPONENTS core calib3d imgproc imgcodecs features2d highgui video aruco
             videoio)
find_package(CLI11 REQUIRED)
if(LINEWORK_WITH_SIM)
  find_package(mujoco 2.2 REQUIRED)
  find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
endif()
find_package(apriltag REQUIRED)
find_package(Ceres 2 REQUIRED)
# Debian's CeresTargets point Ceres::ceres at the static libceres.a. Linked into our shared
# libraries, its Eigen template instances merge with ours, and under ASan the merged
# allocate/free pair did not match (ceres::Covariance). Link the shared libceres.so.
find_library(LINEWORK_CERES_SHARED NAMES libceres.so ceres REQUIRED)
set_target_properties(Ceres::ceres PROPERTIES IMPORTED_LOCATION "${LINEWORK_CERES_SHARED}"
                                              IMPORTED_LOCATION_RELEASE "${LINEWORK_CERES_SHARED}")
find_package(nlohmann_json 3 REQUIRED)
# VISPConfig.cmake overwrites CMAKE_CXX_STANDARD (17) and appends -fopenmp, -fPIC and
# coverage flags to the global CMAKE_CXX_FLAGS*; keep ours.
foreach(var CMAKE_CXX_STANDARD CMAKE_CXX_STANDARD_REQUIRED CMAKE_CXX_EXTENSIONS CMAKE_CXX_FLAGS
            CMAKE_CXX_FLAGS_DEBUG CMAKE_CXX_FLAGS_RELEASE)
  set(linework_saved_${var} "${${var}}")
endforeach()
find_package(VISP 3.5 REQUIRED COMPONENTS core vision mbt me klt vs visual_features detection)
foreach(var CMAKE_CXX_STANDARD CMAKE_CXX_STANDARD_REQUIRED CMAKE_CXX_EXTENSIONS CMAKE_CXX_FLAGS
            CMAKE_CXX_FLAGS_DEBUG CMAKE_CXX_FLAGS_RELEASE)
  set(${var} "${linework_saved_${var}}")
endforeach()
# PCL without find_package(PCL): Debian 12's PCLConfig pulls in VTK, whose exported
# targets need MPI::MPI_C, which fails to configure. vision/ needs only these libraries.
find_path(LINEWORK_PCL_INCLUDE_DIR pcl/point_cloud.h PATH_SUFFIXES pcl-1.13 pcl-1.12 REQUIRED)
add_library(linework_pcl INTERFACE IMPORTED)
target_include_directories(linework_pcl SYSTEM INTERFACE ${LINEWORK_PCL_INCLUDE_DIR})
foreach(component common kdtree search registration features filters sample_consensus)
  find_library(LINEWORK_PCL_${component} pcl_${component} REQUIRED)
  target_link_libraries(linework_pcl INTERFACE ${LINEWORK_PCL_${component}})
endforeach()
find_package(cppzmq REQUIRED)
# cameras/: GenICam cameras (GigE Vision, USB3 Vision) through Aravis; no CMake package.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)
find_package(spdlog REQUIRED)
# ROS 1 bags (datasets/: rosbag import and export) through Debian's rosbag_storage, without
# catkin or roscore. Not find_package(rosbag_storage): its config pulls in pluginlib's ament
# CMake, which needs Python's ament_package. Linked: rosbag_storage, roscpp_serialization,
# rostime, cpp_common, console_bridge (the smallest set that links; librosbag itself needs
# roscpp). rosbag/bag.h includes the (ROS 2) pluginlib and class_loader headers, so their
# folders are on the include path; nothing of them is linked. The ROS 1 message headers
# are not valid C++20: the sources that include them are compiled as C++17.
find_path(LINEWORK_ROSBAG_INCLUDE_DIR rosbag/bag.h REQUIRED)
find_path(LINEWORK_ROS_MSGS_INCLUDE_DIR sensor_msgs/CameraInfo.h REQUIRED)
add_library(linework_rosbag INTERFACE IMPORTED)
target_include_directories(linework_rosbag SYSTEM INTERFACE ${LINEWORK_ROSBAG_INCLUDE_DIR}
                                                             ${LINEWORK_ROS_MSGS_INCLUDE_DIR})
foreach(header pluginlib/class_loader.hpp class_loader/class_loader.hpp rcpputils/shared_library.hpp
               rcutils/shared_library.h ament_index_cpp/get_package_prefix.hpp)
  string(REGEX REPLACE "/.*" "" dir "${header}")
  find_path(LINEWORK_ROS_${dir}_INCLUDE_DIR ${header} PATH_SUFFIXES ${dir} REQUIRED)
  target_include_directories(linework_rosbag SYSTEM INTERFACE ${LINEWORK_ROS_${dir}_INCLUDE_DIR})
endforeach()
foreach(library rosbag_storage roscpp_serialization rostime cpp_common console_bridge)
  find_library(LINEWORK_ROS_${library}_LIBRARY ${library} REQUIRED)
  target_link_libraries(linework_rosbag INTERFACE ${LINEWORK_ROS_${library}_LIBRARY})
endforeach()

if(LINEWORK_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

# Modules, in dependency order (DESIGN.md section 3).
add_subdirectory(models)
add_subdirectory(report)
add_subdirectory(calibration)
add_subdirectory(vision)
add_subdirectory(datasets)
add_subdirectory(cameras)
if(LINEWORK_WITH_SIM)
  add_subdirectory(sim)
endif()
add_subdirectory(servo)
add_subdirectory(tasks)
add_subdirectory(agents)
add_subdirectory(system)
if(LINEWORK_WITH_SIM)
  add_subdirectory(sim_system)
  add_subdirectory(apps)
endif()

if(LINEWORK_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(LINEWORK_BUILD_BENCH AND LINEWORK_WITH_SIM)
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
