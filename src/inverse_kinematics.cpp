#include "dangerfield/inverse_kinematics.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <random>

#include "dangerfield/generator.hpp"

namespace dangerfield {

void branch_values(const RobotModel& model, const RobotData& data, const Eigen::Ref<const VecX>& q,
                   Eigen::Ref<VecX> values) noexcept {
  const auto& branches = model.branches();
  for (std::size_t i = 0; i < branches.size(); ++i) {
    const BranchIndicator& b = branches[i];
    if (b.kind == BranchIndicator::Kind::kJointAngle) {
      values[static_cast<Eigen::Index>(i)] = std::sin(q[b.joint] - b.singular);
    } else {
      const Vec3& a = data.axes[static_cast<std::size_t>(b.axis_a)];
      const Vec3& axis_b = data.axes[static_cast<std::size_t>(b.axis_b)];
      const Vec3& o_a = data.origins[static_cast<std::size_t>(b.axis_a)];
      const Vec3 p = data.frame_poses[static_cast<std::size_t>(b.frame)].translation();
      values[static_cast<Eigen::Index>(i)] = a.cross(axis_b).dot(p - o_a);
    }
  }
}

namespace {

// The signs of the branch indicators at q, after forward_kinematics(q).
Branch signs_at(const RobotModel& model, const RobotData& data, const Eigen::Ref<const VecX>& q,
                double singular_tolerance) {
  VecX v(static_cast<Eigen::Index>(model.branches().size()));
  branch_values(model, data, q, v);
  Branch b(static_cast<std::size_t>(v.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i)
    b[static_cast<std::size_t>(i)] = v[i] > singular_tolerance    ? 1
                                     : v[i] < -singular_tolerance ? -1
                                                                  : 0;
  return b;
}

}  // namespace

Branch branch_of(const RobotModel& model, const Eigen::Ref<const VecX>& q,
                 double singular_tolerance) {
  RobotData data(model);
  forward_kinematics(model, data, q);
  return signs_at(model, data, q, singular_tolerance);
}

std::string describe(const RobotModel& model, const Branch& branch) {
  std::string out;
  for (std::size_t i = 0; i < branch.size() && i < model.branches().size(); ++i) {
    const BranchIndicator& b = model.branches()[i];
    if (!out.empty()) out += ", ";
    out += b.name + " " +
           (branch[i] > 0   ? b.positive
            : branch[i] < 0 ? b.negative
                            : "(either: singular)");
  }
  return out.empty() ? "(the robot names no branches)" : out;
}

namespace {

// The pose error [p_d - p; theta n], R_d R^T = exp(theta [n]x): the
// generator's task error (its gains only shape the pull, not e).
Eigen::Matrix<double, 6, 1> pose_error(const Eigen::Isometry3d& tool,
                                       const Eigen::Isometry3d& target) {
  return task_error(tool, target, GeneratorGains{}).e;
}

// Levenberg-Marquardt from q inside the limits; true when it converged.
bool solve_from(const RobotModel& model, RobotData& data, const Eigen::Isometry3d& pose,
                const VecX& lower, const VecX& upper, const IkOptions& o, VecX& q) {
  double lambda = 1e-3;
  forward_kinematics(model, data, q);
  Eigen::Matrix<double, 6, 1> e = pose_error(tool_pose(model, data), pose);
  double cost = e.squaredNorm();
  double previous_cost = cost;
  int slow = 0;  // iterations in a row that gained less than 0.1 %
  for (int it = 0; it < o.max_iterations; ++it) {
    if (e.head<3>().norm() <= o.position_tolerance && e.tail<3>().norm() <= o.orientation_tolerance)
      return true;
    compute_tool_jacobian(model, data);
    const Matrix6X& jac = data.tool_jacobian;
    const Eigen::MatrixXd jtj = jac.transpose() * jac;
    const VecX g = jac.transpose() * e;
    bool improved = false;
    for (int tries = 0; tries < 12 && !improved; ++tries) {
      Eigen::MatrixXd a = jtj;
      a.diagonal().array() += lambda * (1.0 + jtj.diagonal().array());
      const VecX step = a.ldlt().solve(g);
      VecX trial = (q + step).cwiseMax(lower).cwiseMin(upper);
      forward_kinematics(model, data, trial);
      const Eigen::Matrix<double, 6, 1> et = pose_error(tool_pose(model, data), pose);
      if (et.squaredNorm() < cost) {
        q = trial;
        e = et;
        cost = et.squaredNorm();
        lambda = std::max(lambda * 0.3, 1e-12);
        improved = true;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
    // Stagnating (a pose out of reach): no point in more iterations.
    if (cost > 0.999 * previous_cost && ++slow > 10) break;
    if (cost <= 0.999 * previous_cost) slow = 0;
    previous_cost = cost;
  }
  forward_kinematics(model, data, q);
  e = pose_error(tool_pose(model, data), pose);
  return e.head<3>().norm() <= o.position_tolerance &&
         e.tail<3>().norm() <= o.orientation_tolerance;
}

// Moves joints whose range exceeds a turn by whole turns towards `seed`.
void turns_towards(const RobotModel& model, const VecX& lower, const VecX& upper,
                   const Eigen::Ref<const VecX>& seed, VecX& q) {
  for (int k = 0; k < model.dof(); ++k) {
    if (model.joints()[static_cast<std::size_t>(k)].type != JointType::kRevolute) continue;
    for (double t = std::round((seed[k] - q[k]) / (2.0 * M_PI)); t != 0.0;
         t -= t > 0.0 ? 1.0 : -1.0) {
      const double moved = q[k] + 2.0 * M_PI * t;
      if (moved >= lower[k] && moved <= upper[k]) {
        q[k] = moved;
        break;
      }
    }
  }
}

bool in_branch(const Branch& wanted, const Branch& b) {
  for (std::size_t i = 0; i < wanted.size() && i < b.size(); ++i)
    if (wanted[i] != 0 && b[i] != wanted[i]) return false;
  return true;
}

// Solutions from the seed, then from the fixed starts; stops at the first in
// `stop_at` when given.
std::vector<IkSolution> search(const RobotModel& model, const Eigen::Isometry3d& pose,
                               const Eigen::Ref<const VecX>& seed, const IkOptions& options,
                               const Branch* stop_at) {
  const int n = model.dof();
  const VecX lower = model.lower_limits(), upper = model.upper_limits();
  RobotData data(model);
  std::vector<IkSolution> found;
  std::mt19937_64 rng(0x1d5eedULL);  // fixed: the same file loads to the same goals
  for (int start = 0; start <= options.random_starts; ++start) {
    VecX q(n);
    if (start == 0) {
      q = seed.cwiseMax(lower).cwiseMin(upper);
    } else {
      for (int k = 0; k < n; ++k)
        q[k] = std::uniform_real_distribution<double>(lower[k], upper[k])(rng);
    }
    if (!solve_from(model, data, pose, lower, upper, options, q)) continue;
    turns_towards(model, lower, upper, seed, q);
    const bool duplicate = std::any_of(found.begin(), found.end(), [&](const IkSolution& s) {
      return (s.q - q).cwiseAbs().maxCoeff() < 1e-6;
    });
    if (duplicate) continue;
    // solve_from left the kinematics at q less whole turns: the same frames.
    found.push_back({q, signs_at(model, data, q, 1e-6)});
    if (stop_at != nullptr && in_branch(*stop_at, found.back().branch)) break;
  }
  return found;
}

}  // namespace

std::vector<IkSolution> inverse_kinematics_all(const RobotModel& model,
                                               const Eigen::Isometry3d& pose,
                                               const Eigen::Ref<const VecX>& seed,
                                               const IkOptions& options) {
  return search(model, pose, seed, options, nullptr);
}

std::optional<VecX> inverse_kinematics(const RobotModel& model, const Eigen::Isometry3d& pose,
                                       const Eigen::Ref<const VecX>& seed, const Branch& branch,
                                       const IkOptions& options, std::vector<IkSolution>* found) {
  std::vector<IkSolution> seen = search(model, pose, seed, options, &branch);
  std::optional<VecX> q;
  if (!seen.empty() && in_branch(branch, seen.back().branch)) q = seen.back().q;
  if (found != nullptr) *found = std::move(seen);
  return q;
}

}  // namespace dangerfield
