cmake_minimum_required(VERSION 3.25)
project(dangerfield VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(DANGERFIELD_WERROR "Treat compiler warnings as errors" OFF)
option(DANGERFIELD_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DANGERFIELD_BUILD_TESTS "Build the tests" ON)
option(DANGERFIELD_BUILD_BENCH "Build the benchmarks" ON)
option(DANGERFIELD_FUZZ "Build the libFuzzer targets (clang; implies the sanitizers)" OFF)
option(DANGERFIELD_PYTHON "Build the Python module (pybind11; needs the simulator)" ON)
# The core needs Eigen only; each further part is a component of the package
# (find_package(dangerfield COMPONENTS io sim drivers cell)) with its own
# dependencies. The CLI, the tests, the benchmarks and the examples need all.
option(DANGERFIELD_WITH_IO "Build the file formats (yaml-cpp, urdfdom, nlohmann-json, assimp)" ON)
option(DANGERFIELD_WITH_SIM "Build the simulator (needs io)" ON)
option(DANGERFIELD_WITH_DRIVERS "Build the device drivers and the cell (protobuf; needs io, sim)" ON)
if(NOT DANGERFIELD_WITH_IO OR NOT DANGERFIELD_WITH_SIM OR NOT DANGERFIELD_WITH_DRIVERS)
  set(DANGERFIELD_WITH_APPS OFF)
  set(DANGERFIELD_BUILD_TESTS OFF)
  set(DANGERFIELD_BUILD_BENCH OFF)
  if(NOT DANGERFIELD_WITH_IO)
    set(DANGERFIELD_WITH_SIM OFF)
    set(DANGERFIELD_WITH_DRIVERS OFF)
  endif()
else()
  set(DANGERFIELD_WITH_APPS ON)
endif()
if(NOT DANGERFIELD_WITH_SIM OR DANGERFIELD_FUZZ)
  set(DANGERFIELD_PYTHON OFF)
endif()
# The Python module links the static libraries into a shared object. They
# are never interposed (static), so calls between their functions may still
# be inlined: -fno-semantic-interposition. The short machine-tending
# scenario (callgrind, release): 6.289e9 instructions without PIC, 6.321e9
# with PIC alone, 6.289e9 with PIC and this flag.
if(DANGERFIELD_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options(-fno-semantic-interposition)
endif()
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Our warnings, for our own targets only: the libraries link them as
# $<BUILD_INTERFACE:...> so that they are never exported to a consumer.
add_library(dangerfield_warnings INTERFACE)
target_compile_options(dangerfield_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${DANGERFIELD_WERROR}>:-Werror>)
if(DANGERFIELD_FUZZ)
  set(DANGERFIELD_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(DANGERFIELD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  # GCC's flow analysis under the sanitizers' instrumentation reports false
  # -Wmaybe-uninitialized in libstdc++ (std::regex's std::function at -O1);
  # the other builds keep the warning.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# Installs a component's targets and headers (include/dangerfield/<dir>;
# "." for the core's own) into its export set dangerfield-<component>.
function(dangerfield_install_component component)
  install(TARGETS ${ARGN} EXPORT dangerfield-${component}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(EXPORT dangerfield-${component} NAMESPACE dangerfield::
    FILE dangerfield-${component}-targets.cmake
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dangerfield)
endfunction()

# The core: geometry, kinematics, field, generator, supervisor. No I/O.
add_library(dangerfield_core
  src/geometry.cpp
  src/mesh.cpp
  src/obstacle.cpp
  src/robot_model.cpp
  src/inverse_kinematics.cpp
  src/danger_field.cpp
  src/point_cloud.cpp
  src/danger_field_cloud.cpp
  src/danger_field_kinetic.cpp
  src/ssm.cpp
  src/path.cpp
  src/generator.cpp
  src/supervisor.cpp
  src/controllers/registry.cpp
  src/controllers/danger_field_controller.cpp
  src/controllers/path_controller.cpp
  src/controllers/ssm_controller.cpp
  src/controllers/zone_stop_controller.cpp
  src/person.cpp
  src/people.cpp
  src/wrench.cpp)
add_library(dangerfield::core ALIAS dangerfield_core)
# The cloud and kinetic kernels vectorise: the cloud's reductions with `omp
# simd` (no OpenMP runtime), the square roots once errno need not be set.
# The kinetic kernel must round as the scalar code it replaces (the field's
# bits): no fused multiply-add in its AVX2 and AVX-512 clones.
set_source_files_properties(src/danger_field_cloud.cpp src/point_cloud.cpp PROPERTIES COMPILE_OPTIONS
  "-fopenmp-simd;-fno-math-errno")
set_source_files_properties(src/danger_field_kinetic.cpp PROPERTIES COMPILE_OPTIONS
  "-fopenmp-simd;-fno-math-errno;-ffp-contract=off")
target_include_directories(dangerfield_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(dangerfield_core PUBLIC Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:dangerfield_warnings>)
set_target_properties(dangerfield_core PROPERTIES EXPORT_NAME core)
dangerfield_install_component(core dangerfield_core)

if(DANGERFIELD_WITH_IO)
find_package(yaml-cpp REQUIRED)
find_package(urdfdom REQUIRED)
find_package(console_bridge REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(assimp REQUIRED)   # mesh files (STL, OBJ, ...) for static obstacles

# File formats: robot URDF + YAML side files, scenarios, eval's JSON, meshes.
add_library(dangerfield_io
  src/io/yaml_map.cpp
  src/io/robot_loader.cpp
  src/io/field_json.cpp
  src/io/skeleton_json.cpp
  src/io/control_yaml.cpp
  src/io/sections.cpp
  src/io/mesh_loader.cpp
  src/io/obstacle_reader.cpp
  src/io/resources.cpp
  src/io/field_grid.cpp)
add_library(dangerfield::io ALIAS dangerfield_io)
target_include_directories(dangerfield_io PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src
  ${urdfdom_INCLUDE_DIRS})
target_link_libraries(dangerfield_io PUBLIC dangerfield_core yaml-cpp nlohmann_json::nlohmann_json
  PRIVATE urdfdom::urdfdom_model ${console_bridge_LIBRARIES} assimp::assimp $<BUILD_INTERFACE:dangerfield_warnings>)
# Where the data is (src/io/resources.cpp): the install's, else the source
# tree's for programs of this build tree.
target_compile_definitions(dangerfield_io PRIVATE
  DANGERFIELD_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/dangerfield"
  DANGERFIELD_SOURCE_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  DANGERFIELD_BUILD_DIR="${CMAKE_BINARY_DIR}")
set_target_properties(dangerfield_io PROPERTIES EXPORT_NAME io)
dangerfield_install_component(io dangerfield_io)
install(DIRECTORY robots scenarios scripts DESTINATION ${CMAKE_INSTALL_DATADIR}/dangerfield
  PATTERN "__pycache__" EXCLUDE)
endif()

if(DANGERFIELD_WITH_SIM)
# The simulator: synthetic person, tracker, arm and hand models, scenarios.
add_library(dangerfield_sim
  src/sim/synthetic_person.cpp
  src/sim/scenario.cpp
  src/sim/simulator.cpp
  src/sim/replay.cpp
  src/sim/campaign.cpp
  src/sim/campaign_runner.cpp
  src/sim/campaign_report.cpp
  src/sim/campaign_search.cpp
  src/sim/campaign_tune.cpp)
add_library(dangerfield::sim ALIAS dangerfield_sim)
find_package(NLopt REQUIRED)  # the worst-case search (libnlopt-cxx-dev)
target_include_directories(dangerfield_sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(dangerfield_sim PUBLIC dangerfield_io PRIVATE NLopt::nlopt $<BUILD_INTERFACE:dangerfield_warnings>)
set_target_properties(dangerfield_sim PROPERTIES EXPORT_NAME sim)
dangerfield_install_component(sim dangerfield_sim)
endif()

if(DANGERFIELD_WITH_DRIVERS)
# Device drivers: ABB EGM (protobuf), ATI Net F/T, the skeleton stream, UDP.
# The generated protobuf code is its own library, built without our warnings.
find_package(Protobuf REQUIRED)
protobuf_generate_cpp(EGM_PROTO_SRCS EGM_PROTO_HDRS proto/egm.proto)
add_library(dangerfield_egm_proto ${EGM_PROTO_SRCS})
target_include_directories(dangerfield_egm_proto PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}> $<BUILD_INTERFACE:${Protobuf_INCLUDE_DIRS}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/dangerfield/proto>)
target_link_libraries(dangerfield_egm_proto PUBLIC protobuf::libprotobuf)
add_library(dangerfield_drivers
  src/drivers/egm.cpp
  src/drivers/egm_server.cpp
  src/drivers/egm_session.cpp
  src/drivers/netft.cpp
  src/drivers/rtde.cpp
  src/drivers/skeleton_receiver.cpp
  src/drivers/tcp.cpp
  src/drivers/udp.cpp)
add_library(dangerfield::drivers ALIAS dangerfield_drivers)
target_link_libraries(dangerfield_drivers PUBLIC dangerfield_io dangerfield_egm_proto
  PRIVATE $<BUILD_INTERFACE:dangerfield_warnings>)

# Simulated peers (fake robot, later fake sensor and person) for tests and demos.
add_library(dangerfield_peers src/peers/fake_robot.cpp src/peers/fake_sensors.cpp
  src/peers/fake_ur.cpp)
add_library(dangerfield::peers ALIAS dangerfield_peers)
target_link_libraries(dangerfield_peers PUBLIC dangerfield_drivers dangerfield_sim
  PRIVATE $<BUILD_INTERFACE:dangerfield_warnings>)

# The cell: the real-time loop of `dangerfield run` over the drivers.
add_library(dangerfield_cell
  src/cell/cell_config.cpp
  src/cell/cell_runner.cpp
  src/cell/stats.cpp
  src/cell/robot_link.cpp
  src/cell/joint_filter.cpp
  src/cell/force_channel.cpp)
add_library(dangerfield::cell ALIAS dangerfield_cell)
target_include_directories(dangerfield_cell PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
find_package(Threads REQUIRED)
target_link_libraries(dangerfield_cell PUBLIC dangerfield_drivers Threads::Threads
  PRIVATE $<BUILD_INTERFACE:dangerfield_warnings>)
foreach(t egm_proto drivers peers cell)
  set_target_properties(dangerfield_${t} PROPERTIES EXPORT_NAME ${t})
endforeach()
# Each its own export set: an EGM-only cell (cell -> drivers -> io) brings
# neither the simulator nor NLopt; the peers (fakes for tests) bring the sim.
dangerfield_install_component(drivers dangerfield_egm_proto dangerfield_drivers)
dangerfield_install_component(peers dangerfield_peers)
dangerfield_install_component(cell dangerfield_cell)
install(FILES ${EGM_PROTO_HDRS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dangerfield/proto)
endif()

# The replay viewer (viewer/): three.js and our code bundled by esbuild (npm
# packages of viewer/package-lock.json, installed by scripts/install-deps.sh)
# into one HTML template that `dangerfield sim` fills with a run's data.
find_program(DANGERFIELD_NODE node)
set(DANGERFIELD_VIEWER_TEMPLATE ${CMAKE_BINARY_DIR}/viewer/replay_template.html)
if(DANGERFIELD_NODE AND EXISTS ${CMAKE_SOURCE_DIR}/viewer/node_modules/three/package.json
   AND EXISTS ${CMAKE_SOURCE_DIR}/viewer/node_modules/esbuild/package.json)
  file(GLOB DANGERFIELD_VIEWER_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/viewer/src/*)
  add_custom_command(OUTPUT ${DANGERFIELD_VIEWER_TEMPLATE}
    COMMAND ${DANGERFIELD_NODE} ${CMAKE_SOURCE_DIR}/viewer/build.mjs ${DANGERFIELD_VIEWER_TEMPLATE}
    DEPENDS ${DANGERFIELD_VIEWER_SOURCES} ${CMAKE_SOURCE_DIR}/viewer/build.mjs
            ${CMAKE_SOURCE_DIR}/viewer/package-lock.json
    COMMENT "Bundling the replay viewer (three.js, esbuild)")
  add_custom_target(dangerfield_viewer ALL DEPENDS ${DANGERFIELD_VIEWER_TEMPLATE})
  set(DANGERFIELD_HAVE_VIEWER ON)
else()
  message(WARNING "The replay viewer is not built: node or viewer/node_modules is missing "
                  "(run scripts/install-deps.sh). `dangerfield sim` will skip replay.html.")
  set(DANGERFIELD_HAVE_VIEWER OFF)
endif()

if(DANGERFIELD_WITH_APPS)
  add_subdirectory(apps)
endif()

# The headers of the components built, and the package's config files.
install(DIRECTORY include/dangerfield/detail DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dangerfield)
install(DIRECTORY include/dangerfield/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dangerfield
  FILES_MATCHING PATTERN "*.hpp" PATTERN "detail" EXCLUDE PATTERN "io" EXCLUDE
  PATTERN "sim" EXCLUDE PATTERN "drivers" EXCLUDE PATTERN "peers" EXCLUDE PATTERN "cell" EXCLUDE)
set(DANGERFIELD_COMPONENTS core)
foreach(c io sim drivers)
  string(TOUPPER ${c} C)
  if(DANGERFIELD_WITH_${C})
    list(APPEND DANGERFIELD_COMPONENTS ${c})
  endif()
endforeach()
if(DANGERFIELD_WITH_DRIVERS)
  list(APPEND DANGERFIELD_COMPONENTS peers cell)
endif()
if(DANGERFIELD_WITH_IO)
  install(DIRECTORY include/dangerfield/io DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dangerfield)
endif()
if(DANGERFIELD_WITH_SIM)
  install(DIRECTORY include/dangerfield/sim DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dangerfield)
endif()
if(DANGERFIELD_WITH_DRIVERS)
  install(DIRECTORY include/dangerfield/drivers include/dangerfield/peers include/dangerfield/cell
    DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dangerfield)
endif()
configure_package_config_file(cmake/dangerfield-config.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/dangerfield-config.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dangerfield
  PATH_VARS CMAKE_INSTALL_DATADIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/dangerfield-config-version.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/dangerfield-config.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/dangerfield-config-version.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dangerfield)

if(DANGERFIELD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DANGERFIELD_PYTHON)
  add_subdirectory(python)
endif()
if(DANGERFIELD_WITH_APPS)
  add_subdirectory(examples)
endif()
if(DANGERFIELD_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(DANGERFIELD_FUZZ)
  add_subdirectory(fuzz)
endif()
