add_executable(linework src/main.cpp)
target_link_libraries(linework PRIVATE linework::models CLI11::CLI11)
install(TARGETS linework RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
