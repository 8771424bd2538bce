# A project of its own that uses an installed dangerfield, as a user's would
# (tests/CMakeLists.txt builds and runs it against a temporary install).
cmake_minimum_required(VERSION 3.25)
project(dangerfield_downstream LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(dangerfield 0.1 REQUIRED COMPONENTS core io)

# The core needs Eigen and nothing else.
get_target_property(core_links dangerfield::core INTERFACE_LINK_LIBRARIES)
list(FILTER core_links EXCLUDE REGEX "^\\$<LINK_ONLY:>$")  # the build's own warning flags
if(NOT core_links STREQUAL "Eigen3::Eigen")
  message(FATAL_ERROR "dangerfield::core links ${core_links}; expected Eigen3::Eigen only")
endif()

add_executable(core_only core_only.cpp)
target_link_libraries(core_only PRIVATE dangerfield::core)

add_executable(with_io with_io.cpp)
target_link_libraries(with_io PRIVATE dangerfield::io)
target_compile_definitions(with_io PRIVATE DATA_DIR="${dangerfield_DATA_DIR}")
