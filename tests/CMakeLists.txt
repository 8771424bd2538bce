find_package(GTest REQUIRED)
find_package(fcl REQUIRED)          # test-only reference for closest points
find_package(orocos_kdl REQUIRED)   # test-only reference for kinematics
include(GoogleTest)

add_library(dangerfield_testing INTERFACE)
target_include_directories(dangerfield_testing INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(dangerfield_testing INTERFACE
  DANGERFIELD_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  DANGERFIELD_CLI="$<TARGET_FILE:dangerfield>"
  DANGERFIELD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

function(dangerfield_test name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_link_libraries(${name} PRIVATE dangerfield::io dangerfield_testing GTest::gtest_main
    dangerfield_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

dangerfield_test(test_geometry)
target_link_libraries(test_geometry PRIVATE fcl)
dangerfield_test(test_mesh)
target_link_libraries(test_mesh PRIVATE fcl)
dangerfield_test(test_kinematics)
target_include_directories(test_kinematics PRIVATE ${orocos_kdl_INCLUDE_DIRS} ${urdfdom_INCLUDE_DIRS})
target_link_libraries(test_kinematics PRIVATE ${orocos_kdl_LIBRARIES} urdfdom::urdfdom_model)
dangerfield_test(test_robot_loader)
dangerfield_test(test_sections)
target_link_libraries(test_sections PRIVATE dangerfield::sim)
dangerfield_test(test_inverse_kinematics)
dangerfield_test(test_cli)
add_dependencies(test_cli dangerfield)
dangerfield_test(test_danger_field)
dangerfield_test(test_kinetic_kernel)
target_include_directories(test_kinetic_kernel PRIVATE ${PROJECT_SOURCE_DIR}/src)  # the kernel
dangerfield_test(test_realtime)
target_link_libraries(test_realtime PRIVATE dangerfield::drivers dangerfield::cell dangerfield::peers)
dangerfield_test(test_generator)
dangerfield_test(test_null_space)
dangerfield_test(test_supervisor)
dangerfield_test(test_joint_tasks)
dangerfield_test(test_sim)
target_link_libraries(test_sim PRIVATE dangerfield::sim dangerfield::cell)
add_dependencies(test_sim dangerfield)
dangerfield_test(test_campaign)
target_link_libraries(test_campaign PRIVATE dangerfield::sim)
dangerfield_test(test_controllers)
target_link_libraries(test_controllers PRIVATE dangerfield::sim)
add_dependencies(test_controllers dangerfield)
dangerfield_test(test_throughput)
target_link_libraries(test_throughput PRIVATE dangerfield::sim)
dangerfield_test(test_safety_truth)
target_link_libraries(test_safety_truth PRIVATE dangerfield::sim)
dangerfield_test(test_people)
target_link_libraries(test_people PRIVATE dangerfield::sim dangerfield::drivers)
dangerfield_test(test_person)
target_link_libraries(test_person PRIVATE dangerfield::sim)
dangerfield_test(test_egm)
target_link_libraries(test_egm PRIVATE dangerfield::drivers)
dangerfield_test(test_netft)
target_link_libraries(test_netft PRIVATE dangerfield::drivers)
dangerfield_test(test_drivers_udp)
target_link_libraries(test_drivers_udp PRIVATE dangerfield::drivers)
dangerfield_test(test_egm_session)
target_link_libraries(test_egm_session PRIVATE dangerfield::drivers)
dangerfield_test(test_egm_server)
target_link_libraries(test_egm_server PRIVATE dangerfield::drivers)
dangerfield_test(test_fake_robot)
target_link_libraries(test_fake_robot PRIVATE dangerfield::peers)
dangerfield_test(test_cell)
target_link_libraries(test_cell PRIVATE dangerfield::cell dangerfield::peers)
dangerfield_test(test_rtde)
target_link_libraries(test_rtde PRIVATE dangerfield::cell dangerfield::peers)

# The replay viewer in headless Chromium (playwright-core from viewer/node_modules).
# Not in sanitizer builds: it tests the page, and the simulation it needs is tested above.
if(NOT DANGERFIELD_SANITIZE)
  if(DANGERFIELD_HAVE_VIEWER)
    add_test(NAME Viewer.ReplayInChromium
      COMMAND ${DANGERFIELD_NODE} ${PROJECT_SOURCE_DIR}/viewer/test/replay_test.mjs
              --cli $<TARGET_FILE:dangerfield>
              --scenario ${CMAKE_CURRENT_SOURCE_DIR}/data/scenarios/machine_tending_short.yaml
              --out ${CMAKE_CURRENT_BINARY_DIR}/viewer_test
              --screenshot ${CMAKE_CURRENT_BINARY_DIR}/viewer_test/replay.png)
    # Every person of a scenario with two.
    add_test(NAME Viewer.TwoPeopleInChromium
      COMMAND ${DANGERFIELD_NODE} ${PROJECT_SOURCE_DIR}/viewer/test/replay_test.mjs
              --cli $<TARGET_FILE:dangerfield>
              --scenario ${PROJECT_SOURCE_DIR}/scenarios/two_people.yaml --people 2
              --out ${CMAKE_CURRENT_BINARY_DIR}/viewer_test_two_people)
    set_tests_properties(Viewer.TwoPeopleInChromium PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
  else()
    add_test(NAME Viewer.ReplayInChromium
      COMMAND sh -c "echo 'SKIP: the viewer was not built (node or viewer/node_modules missing; run scripts/install-deps.sh)'; exit 77")
  endif()
  set_tests_properties(Viewer.ReplayInChromium PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
# A campaign through a one-node Slurm cluster brought up for the test,
# against the same campaign run locally (skipped without root or Slurm).
add_test(NAME Campaign.ThroughAOneNodeSlurmClusterAsLocally
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_campaign_test.sh $<TARGET_FILE:dangerfield>
          ${PROJECT_SOURCE_DIR})
set_tests_properties(Campaign.ThroughAOneNodeSlurmClusterAsLocally PROPERTIES SKIP_RETURN_CODE 77
  TIMEOUT 900 RESOURCE_LOCK slurm PASS_REGULAR_EXPRESSION "equal the local run's, byte for byte")
# One `dangerfield sim` reads its robot's URDF once (file opens counted with strace).
add_test(NAME Sim.ReadsTheRobotsUrdfOnce
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/urdf_reads_test.sh $<TARGET_FILE:dangerfield>
          ${PROJECT_SOURCE_DIR})
set_tests_properties(Sim.ReadsTheRobotsUrdfOnce PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
  PASS_REGULAR_EXPRESSION "each sim read its robot's URDF once")
dangerfield_test(test_point_cloud)
dangerfield_test(test_ssm)
dangerfield_test(test_obstacle)
target_link_libraries(test_obstacle PRIVATE dangerfield::sim)

# The package: installed into a temporary prefix, moved, then used by a
# downstream project through find_package(dangerfield). Not in sanitizer
# builds (the installed static libraries would need the sanitizers' runtime).
if(NOT DANGERFIELD_SANITIZE)
  add_test(NAME Package.InstallsAndBuildsADownstreamProject
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/install/run.sh ${PROJECT_BINARY_DIR})
  set_tests_properties(Package.InstallsAndBuildsADownstreamProject PROPERTIES TIMEOUT 600
    PASS_REGULAR_EXPRESSION "installed, moved and used from")
endif()
dangerfield_test(test_cell_loop)
target_link_libraries(test_cell_loop PRIVATE dangerfield::cell)
dangerfield_test(test_cell_units)
target_link_libraries(test_cell_units PRIVATE dangerfield::cell)
target_include_directories(test_cell_units PRIVATE ${PROJECT_SOURCE_DIR}/src/cell)  # the recorder
