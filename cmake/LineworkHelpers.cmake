# Helpers that every Linework module and test uses.

# linework_add_module(<name> SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# Declares the library target linework_<name> with alias linework::<name>.
# Public headers live in <module>/include/linework/<name>/, sources in <module>/src/.
function(linework_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(target linework_${name})
  add_library(${target} ${ARG_SOURCES})
  add_library(linework::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME linework_${name}
                                             VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
  target_include_directories(${target}
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  install(TARGETS ${target} EXPORT LineworkTargets
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

# linework_add_test(<name> SOURCES ... [DEPS ...] [LABELS ...] [RUNS_CLI])
# (Not declared without the simulation when it runs the CLI or links sim/sim_system.)
# One GoogleTest executable; its tests are discovered when ctest runs (so the build
# does not execute them) and run with the source tree as working directory, so
# tests can open bundled data as models/robots/... . RUNS_CLI: the test runs the
# `linework` executable (path in LINEWORK_EXE; see tests/support/cli.hpp).
function(linework_add_test name)
  cmake_parse_arguments(ARG "RUNS_CLI" "" "SOURCES;DEPS;LABELS" ${ARGN})
  # Without the simulation (LINEWORK_WITH_SIM=OFF) only the controller's unit tests exist.
  if(NOT LINEWORK_WITH_SIM AND (ARG_RUNS_CLI OR "linework::sim" IN_LIST ARG_DEPS OR
                                "linework::sim_system" IN_LIST ARG_DEPS))
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  target_compile_definitions(${name} PRIVATE LINEWORK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(ARG_RUNS_CLI)
    target_compile_definitions(${name} PRIVATE LINEWORK_EXE="$<TARGET_FILE:linework>")
    add_dependencies(${name} linework)
  endif()
  include(GoogleTest)
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                       DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "${ARG_LABELS}")
endfunction()
