# tasks/: the robot language (task sheets), command registry with plugins, task planner.
linework_add_module(tasks
  SOURCES
    src/sheet.cpp
    src/registry.cpp
    src/planner.cpp
    src/key_values.cpp
  PUBLIC_DEPS linework::models
  PRIVATE_DEPS linework::servo ${CMAKE_DL_LIBS})
