find_package(benchmark REQUIRED)
find_package(fcl REQUIRED)   # the baseline our closest-point routines are measured against

# One binary, so that `make bench` writes one results file and every ratio is
# between benchmarks of the same run.
add_executable(dangerfield_bench
  bench_geometry.cpp
  bench_kinematics.cpp
  bench_field.cpp
  bench_cycle.cpp
  bench_parsers.cpp
  bench_episode.cpp)
target_link_libraries(dangerfield_bench PRIVATE dangerfield::io dangerfield::sim dangerfield::drivers dangerfield_testing fcl
  benchmark::benchmark_main dangerfield_warnings)

# Goal achievement for chosen gains (docs/generator.md).
add_executable(goal_sweep goal_sweep.cpp)
target_link_libraries(goal_sweep PRIVATE dangerfield::io dangerfield_testing dangerfield_warnings)

# Random taught joint tasks: completion, configuration and time against the
# synchronised trapezoidal profile (docs/generator.md).
add_executable(joint_tasks joint_tasks.cpp)
target_link_libraries(joint_tasks PRIVATE dangerfield::io dangerfield_testing dangerfield_warnings)
