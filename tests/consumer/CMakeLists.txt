# A project outside Linework's tree that uses an installed Linework through
# find_package. .ci/run builds and runs it against `cmake --install` output.
cmake_minimum_required(VERSION 3.25)
project(LineworkConsumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(Linework 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE linework::models linework::calibration linework::agents)
