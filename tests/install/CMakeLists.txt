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

# Every component the package promises, each used by a program of its own.
find_package(dangerfield 0.1 REQUIRED COMPONENTS sim drivers peers cell)

add_executable(with_sim with_sim.cpp)
target_link_libraries(with_sim PRIVATE dangerfield::sim)
target_compile_definitions(with_sim PRIVATE DATA_DIR="${dangerfield_DATA_DIR}")

add_executable(with_cell with_cell.cpp)
target_link_libraries(with_cell PRIVATE dangerfield::cell)
target_compile_definitions(with_cell PRIVATE DATA_DIR="${dangerfield_DATA_DIR}")

# The cell needs neither the simulator nor NLopt (its link closure).
set(closure dangerfield::cell)
set(seen "")
while(closure)
  list(POP_FRONT closure t)
  if(t IN_LIST seen OR NOT TARGET ${t})
    continue()
  endif()
  list(APPEND seen ${t})
  get_target_property(links ${t} INTERFACE_LINK_LIBRARIES)
  if(links)
    list(APPEND closure ${links})
  endif()
endwhile()
foreach(t ${seen})
  if(t MATCHES "dangerfield::sim|NLopt")
    message(FATAL_ERROR "dangerfield::cell links ${t}: expected no simulator and no NLopt")
  endif()
endforeach()

# peers: the fakes of the tests and demos.
get_target_property(peers_links dangerfield::peers INTERFACE_LINK_LIBRARIES)
if(NOT peers_links MATCHES "dangerfield::drivers")
  message(FATAL_ERROR "dangerfield::peers links ${peers_links}; expected dangerfield::drivers")
endif()
