// Inverse kinematics of the tool pose in a named configuration branch, for
// waypoints taught as poses: the pose becomes a joint goal at load, in the
// branch of the waypoint before it, so the arm keeps the configuration it was
// taught in. Setup only (allocates); nothing here runs in the control cycle.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "dangerfield/robot_model.hpp"

namespace dangerfield {

/// The value of every branch indicator of the model at q (RobotModel::branches(),
/// same order), after forward_kinematics(model, data, q). Real-time safe.
void branch_values(const RobotModel& model, const RobotData& data, const Eigen::Ref<const VecX>& q,
                   Eigen::Ref<VecX> values) noexcept;

/// A branch: one sign per indicator, +1, -1, or 0 for "either".
using Branch = std::vector<int>;

/// The branch of q (signs of branch_values; 0 where |value| <= singular_tolerance,
/// i.e. on the singularity between two branches).
Branch branch_of(const RobotModel& model, const Eigen::Ref<const VecX>& q,
                 double singular_tolerance = 1e-6);

/// "shoulder front, elbow up, wrist noflip" ("either" for a 0).
std::string describe(const RobotModel& model, const Branch& branch);

struct IkOptions {
  double position_tolerance = 1e-9;     ///< (m)
  double orientation_tolerance = 1e-9;  ///< (rad)
  int max_iterations = 200;             ///< Levenberg-Marquardt iterations per start.
  int random_starts = 200;              ///< Starts besides `seed` (fixed-seed, deterministic).
};

struct IkSolution {
  VecX q;
  Branch branch;
};

/// Every distinct solution found for the tool pose within the position
/// limits (Levenberg-Marquardt from `seed` and from random_starts fixed
/// starts), each with its branch. Joints whose range exceeds a turn are moved
/// by whole turns to lie closest to `seed`.
std::vector<IkSolution> inverse_kinematics_all(const RobotModel& model,
                                               const Eigen::Isometry3d& pose,
                                               const Eigen::Ref<const VecX>& seed,
                                               const IkOptions& options = {});

/// A solution in `branch` (0 entries: either sign), or none: the one
/// Levenberg-Marquardt reaches from `seed` if it lies in the branch, else the
/// first from the fixed starts. Where the indicators tell every solution
/// apart (tested for the shipped arms) it is the branch's only one, up to
/// whole turns, which are taken closest to `seed`. `found`, if given,
/// receives the solutions seen on the way (all of them when none is in the
/// branch), to say where else the pose is reachable. An empty branch stops at
/// the first solution of any branch.
std::optional<VecX> inverse_kinematics(const RobotModel& model, const Eigen::Isometry3d& pose,
                                       const Eigen::Ref<const VecX>& seed, const Branch& branch,
                                       const IkOptions& options = {},
                                       std::vector<IkSolution>* found = nullptr);

}  // namespace dangerfield
