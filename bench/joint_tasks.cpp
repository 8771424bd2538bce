// Random tasks of three taught joint waypoints on every shipped robot
// (joint 1 in [-170, 170] deg, the others over their range less 5 deg, none
// under the floor), nobody in the cell, velocity_scale 0.5: how many
// complete, in the taught configuration, and how long each move takes
// against the synchronised trapezoidal profile. The same waypoints run as
// Cartesian goals (the tool poses) give the comparison with the attraction
// every waypoint had before joint goals; and the joint tasks again with the
// paper's person standing beside a move's path for a while.
//   joint_tasks [tasks=1000] [seed=16]
#include "joint_tasks.hpp"

#include <cstdio>
#include <cstdlib>
#include <string>

#include "dangerfield/io/robot_loader.hpp"

int main(int argc, char** argv) {
  using namespace dangerfield;
  int tasks = 1000;
  std::uint64_t seed = 16;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    char* end = nullptr;
    if (arg.rfind("tasks=", 0) == 0) {
      tasks = static_cast<int>(std::strtol(arg.c_str() + 6, &end, 10));
    } else if (arg.rfind("seed=", 0) == 0) {
      seed = std::strtoull(arg.c_str() + 5, &end, 10);
    }
    if (end == nullptr || *end != '\0' || tasks < 1) {
      std::fprintf(stderr, "joint_tasks: '%s': expected tasks=N (N >= 1) or seed=N\n", argv[i]);
      return 2;
    }
  }
  for (const std::string& name : testing::shipped_robots()) {
    const RobotModel model = io::load_robot(name);
    std::printf("== %s, %d tasks of 3 waypoints, seed %llu\n", name.c_str(), tasks,
                static_cast<unsigned long long>(seed));
    std::printf("-- joint goals\n");
    testing::run_joint_tasks(model, tasks, seed, testing::nobody).print(name.c_str());
    std::printf("-- the same waypoints as Cartesian goals\n");
    testing::run_joint_tasks(model, tasks, seed, testing::nobody, true).print(name.c_str());
    std::printf("-- joint goals, a person standing beside the path for 4-12 s, then leaving\n");
    testing::run_joint_tasks(model, tasks, seed + 1, testing::beside_the_path).print(name.c_str());
  }
  return 0;
}
