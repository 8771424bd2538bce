// Kinematics against KDL (chains built independently: from the DH tables and
// from the URDF through urdfdom) and every Jacobian against central finite
// differences.
#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>

#include <fstream>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <nlohmann/json.hpp>

#include "dangerfield/inverse_kinematics.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "test_util.hpp"

namespace dangerfield {
namespace {

using testing::Rng;
using testing::test_count;

// KDL chain from a DH table file (robots/NAME/dh.json): segment i is
// Rz(q_i) * DH(a_i, alpha_i, d_i, theta_i).
KDL::Chain chain_from_dh(const std::string& path) {
  std::ifstream in(path);
  const auto p = nlohmann::json::parse(in);
  KDL::Chain chain;
  for (std::size_t i = 0; i < p["d"].size(); ++i)
    chain.addSegment(
        KDL::Segment(KDL::Joint(KDL::Joint::RotZ),
                     KDL::Frame::DH(p["a"][i], p["alpha"][i], p["d"][i], p["theta"][i])));
  return chain;
}

// KDL chain from the URDF, root to `tip` (the kdl_parser construction).
KDL::Chain chain_from_urdf(const std::string& path, const std::string& tip,
                           std::vector<std::string>* link_names) {
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto model = urdf::parseURDF(text);
  std::vector<urdf::LinkConstSharedPtr> path_links;
  for (auto l = model->getLink(tip); l->getParent(); l = l->getParent()) path_links.push_back(l);
  std::reverse(path_links.begin(), path_links.end());
  KDL::Chain chain;
  for (const auto& l : path_links) {
    const auto& j = *l->parent_joint;
    const auto& o = j.parent_to_joint_origin_transform;
    const KDL::Frame f(
        KDL::Rotation::Quaternion(o.rotation.x, o.rotation.y, o.rotation.z, o.rotation.w),
        KDL::Vector(o.position.x, o.position.y, o.position.z));
    const KDL::Vector axis = f.M * KDL::Vector(j.axis.x, j.axis.y, j.axis.z);
    KDL::Joint joint(j.name, KDL::Joint::Fixed);
    if (j.type == urdf::Joint::REVOLUTE || j.type == urdf::Joint::CONTINUOUS)
      joint = KDL::Joint(j.name, f.p, axis, KDL::Joint::RotAxis);
    else if (j.type == urdf::Joint::PRISMATIC)
      joint = KDL::Joint(j.name, f.p, axis, KDL::Joint::TransAxis);
    chain.addSegment(KDL::Segment(l->name, joint, f));
    link_names->push_back(l->name);
  }
  return chain;
}

Eigen::Isometry3d to_eigen(const KDL::Frame& f) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    t.translation()[r] = f.p(r);
    for (int c = 0; c < 3; ++c) t.linear()(r, c) = f.M(r, c);
  }
  return t;
}

double pose_error(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

std::string robot_file(const std::string& name, const std::string& file) {
  return io::robots_dir() + "/" + name + "/" + file;
}

// On random configurations: the tool pose and the tool Jacobian against KDL's
// solvers for `chain`, then `extra(q, qk, fk)` for further frame checks.
template <typename Extra>
void compare_with_kdl(const RobotModel& model, RobotData& data, const KDL::Chain& chain,
                      std::uint64_t seed, Extra extra) {
  ASSERT_EQ(static_cast<int>(chain.getNrOfJoints()), model.dof());
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainJntToJacSolver jac_solver(chain);
  Rng rng(seed);
  const int n = test_count(1000);
  for (int i = 0; i < n; ++i) {
    const VecX q = rng.config(model);
    KDL::JntArray qk(static_cast<unsigned>(model.dof()));
    qk.data = q;
    forward_kinematics(model, data, q);
    compute_tool_jacobian(model, data);
    KDL::Frame tip;
    fk.JntToCart(qk, tip);
    ASSERT_LT(pose_error(tool_pose(model, data), to_eigen(tip)), 1e-12) << "q = " << q.transpose();
    KDL::Jacobian jk(static_cast<unsigned>(model.dof()));
    jac_solver.JntToJac(qk, jk);
    ASSERT_LT((data.tool_jacobian - jk.data).cwiseAbs().maxCoeff(), 1e-12)
        << "q = " << q.transpose();
    extra(qk, fk);
    if (::testing::Test::HasFatalFailure()) return;
  }
}

class ShippedRobot : public ::testing::TestWithParam<std::string> {};

TEST_P(ShippedRobot, ForwardKinematicsAndJacobianMatchKdlFromDhTable) {
  const RobotModel model = io::load_robot(GetParam());
  RobotData data(model);
  const KDL::Chain chain = chain_from_dh(robot_file(GetParam(), "dh.json"));
  compare_with_kdl(model, data, chain, 201,
                   [&](const KDL::JntArray& qk, KDL::ChainFkSolverPos_recursive& fk) {
                     // DH frame k has the origin of URDF link_{k+1}.
                     for (int k = 1; k < model.dof(); ++k) {
                       KDL::Frame fk_k;
                       fk.JntToCart(qk, fk_k, k);
                       const int f = model.frame_index("link_" + std::to_string(k + 1));
                       ASSERT_LT((data.frame_poses[static_cast<std::size_t>(f)].translation() -
                                  to_eigen(fk_k).translation())
                                     .cwiseAbs()
                                     .maxCoeff(),
                                 1e-12);
                     }
                   });
}

// Inverse kinematics against KDL's Levenberg-Marquardt solver on the DH
// chain: from a start near a random configuration, KDL lands on a solution;
// ours, asked for that solution's branch from the same start, is the same
// configuration up to whole turns (a branch holds one solution).
TEST_P(ShippedRobot, InverseKinematicsMatchesKdl) {
  const RobotModel model = io::load_robot(GetParam());
  RobotData data(model);
  const KDL::Chain chain = chain_from_dh(robot_file(GetParam(), "dh.json"));
  const bool redundant = testing::robot_expectations(GetParam()).redundant();
  KDL::ChainIkSolverPos_LMA kdl_ik(chain, 1e-12, 1000, 1e-15);
  KDL::ChainFkSolverPos_recursive fk(chain);
  Rng rng(202);
  const int n = test_count(100);
  int compared = 0;
  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    const VecX q = rng.config(model);
    forward_kinematics(model, data, q);
    const Eigen::Isometry3d pose = tool_pose(model, data);
    VecX seed = q;
    for (int k = 0; k < model.dof(); ++k) seed[k] += rng.uniform(-0.3, 0.3);
    KDL::JntArray seed_k(static_cast<unsigned>(model.dof())), out_k(seed_k);
    seed_k.data = seed;
    KDL::Frame target;
    fk.JntToCart(
        [&] {
          KDL::JntArray a(static_cast<unsigned>(model.dof()));
          a.data = q;
          return a;
        }(),
        target);
    if (kdl_ik.CartToJnt(seed_k, target, out_k) < 0) continue;  // KDL did not converge
    const VecX q_kdl = out_k.data;
    // KDL knows no limits: compare where its solution is inside them, off the singularities.
    if (!check_limits(model, q_kdl, VecX::Zero(model.dof()), VecX()).ok()) continue;
    const Branch branch = branch_of(model, q_kdl, 0.05);
    if (std::count(branch.begin(), branch.end(), 0) > 0) continue;
    const auto ours = inverse_kinematics(model, pose, seed, branch);
    ASSERT_TRUE(ours.has_value()) << "case " << i << " " << describe(model, branch);
    // The same solution: KDL stops at its own tolerance (its residual, in the
    // joints, up to ~1e-5 rad), ours at 1e-9 m and rad on the pose.
    forward_kinematics(model, data, *ours);
    EXPECT_LT(pose_error(tool_pose(model, data), pose), 1e-8);
    // A redundant arm's branch holds a family of solutions: ours is one of
    // them, in KDL's branch, not necessarily KDL's.
    if (redundant) {
      EXPECT_EQ(branch_of(model, *ours), branch) << "case " << i;
      ++compared;
      continue;
    }
    for (int k = 0; k < model.dof(); ++k)
      EXPECT_NEAR(std::remainder((*ours)[k] - q_kdl[k], 2.0 * M_PI), 0.0, 1e-4)
          << "case " << i << " joint " << k << ": ours " << ours->transpose() << ", KDL "
          << q_kdl.transpose();
    worst = std::max(
        worst, (*ours - q_kdl)
                   .unaryExpr([](double d) { return std::abs(std::remainder(d, 2.0 * M_PI)); })
                   .maxCoeff());
    ++compared;
  }
  EXPECT_GT(compared, n / 2) << "KDL rarely converged inside the limits: the test would be vacuous";
  RecordProperty("compared", compared);
  RecordProperty("worst_joint_difference_rad", std::to_string(worst));
  if (redundant)
    std::printf("%s: %d of %d compared with KDL (redundant: the pose and the branch)\n",
                GetParam().c_str(), compared, n);
  else
    std::printf("%s: %d of %d compared with KDL, largest joint difference %.2g rad\n",
                GetParam().c_str(), compared, n, worst);
}

// The tool at q = 0 where the maker's data puts it (robots/NAME/expected.yaml).
TEST_P(ShippedRobot, ToolAtZeroWhereTheMakerPutsIt) {
  const RobotModel model = io::load_robot(GetParam());
  const auto expected = testing::robot_expectations(GetParam());
  RobotData data(model);
  forward_kinematics(model, data, VecX::Zero(model.dof()));
  EXPECT_LT((tool_pose(model, data).translation() - expected.tool_at_zero).norm(), 1e-12)
      << tool_pose(model, data).translation().transpose();
}

INSTANTIATE_TEST_SUITE_P(Robots, ShippedRobot, ::testing::ValuesIn(testing::shipped_robots()));

struct UrdfCase {
  std::string robot;  // name or YAML path
  std::string urdf;
  std::string tip;
  Eigen::Isometry3d tool_offset;  // tip -> tool, as in the YAML
};

std::vector<UrdfCase> urdf_cases() {
  Eigen::Isometry3d gantry_tool = Eigen::Isometry3d::Identity();  // tests/data/gantry.yaml
  gantry_tool.translation() = Vec3(0, 0, 0.05);
  gantry_tool.linear() =
      (Eigen::AngleAxisd(0.3, Vec3::UnitZ()) * Eigen::AngleAxisd(0.2, Vec3::UnitY()) *
       Eigen::AngleAxisd(0.1, Vec3::UnitX()))
          .toRotationMatrix();
  std::vector<UrdfCase> cases;
  for (const std::string& name : testing::shipped_robots()) {
    const auto e = testing::robot_expectations(name);
    cases.push_back({name, e.urdf, e.urdf_tip, Eigen::Isometry3d::Identity()});
  }
  cases.push_back({testing::data_path("gantry.yaml"), testing::data_path("gantry.urdf"), "tip_link",
                   gantry_tool});
  return cases;
}

TEST(Kinematics, AllFramesMatchKdlFromUrdfIncludingPrismaticJoints) {
  for (const UrdfCase& c : urdf_cases()) {
    SCOPED_TRACE(c.robot);
    const RobotModel model = io::load_robot(c.robot);
    RobotData data(model);
    std::vector<std::string> names;
    KDL::Chain chain = chain_from_urdf(c.urdf, c.tip, &names);
    KDL::Frame offset;
    for (int r = 0; r < 3; ++r) {
      offset.p(r) = c.tool_offset.translation()[r];
      for (int k = 0; k < 3; ++k) offset.M(r, k) = c.tool_offset.linear()(r, k);
    }
    chain.addSegment(KDL::Segment("tool", KDL::Joint(KDL::Joint::Fixed), offset));
    compare_with_kdl(
        model, data, chain, 202, [&](const KDL::JntArray& qk, KDL::ChainFkSolverPos_recursive& fk) {
          for (std::size_t k = 0; k < names.size(); ++k) {
            KDL::Frame f;
            fk.JntToCart(qk, f, static_cast<int>(k) + 1);
            const int idx = model.frame_index(names[k]);
            ASSERT_GE(idx, 0);
            ASSERT_LT(pose_error(data.frame_poses[static_cast<std::size_t>(idx)], to_eigen(f)),
                      1e-12)
                << names[k];
          }
        });
  }
}

// Central differences of a function of q, column by column.
template <typename F>
Eigen::MatrixXd central_difference(const VecX& q, int rows, F f, double h = 1e-6) {
  Eigen::MatrixXd j(rows, q.size());
  for (int k = 0; k < q.size(); ++k) {
    VecX qp = q, qm = q;
    qp[k] += h;
    qm[k] -= h;
    j.col(k) = (f(qp) - f(qm)) / (2 * h);
  }
  return j;
}

TEST(Kinematics, JacobiansMatchCentralDifferences) {
  for (const UrdfCase& c : urdf_cases()) {
    SCOPED_TRACE(c.robot);
    const RobotModel model = io::load_robot(c.robot);
    RobotData data(model), probe(model);
    Rng rng(203);
    const int n = test_count(300);
    for (int i = 0; i < n; ++i) {
      const VecX q = rng.config(model);
      forward_kinematics(model, data, q);
      compute_tool_jacobian(model, data);
      compute_link_jacobians(model, data);
      const Eigen::Isometry3d tool0 = tool_pose(model, data);

      // Tool: linear velocity of the tool point and angular velocity (log map).
      const auto tool_twist_fd = central_difference(q, 6, [&](const VecX& qq) {
        forward_kinematics(model, probe, qq);
        const Eigen::Isometry3d t = tool_pose(model, probe);
        const Eigen::AngleAxisd aa(t.linear() * tool0.linear().transpose());
        Eigen::Matrix<double, 6, 1> v;
        v << t.translation(), aa.angle() * aa.axis();
        return v;
      });
      ASSERT_LT((data.tool_jacobian - tool_twist_fd).cwiseAbs().maxCoeff(), 1e-7);

      // Every link point J_i(s) at a random s.
      for (std::size_t l = 0; l < model.links().size(); ++l) {
        const double s = rng.uniform();
        Matrix3X j(3, model.dof());
        link_point_jacobian(data, static_cast<int>(l), s, j);
        const auto fd = central_difference(q, 3, [&](const VecX& qq) {
          forward_kinematics(model, probe, qq);
          const Segment& seg = probe.link_segments[l];
          return Vec3(seg.a + s * (seg.b - seg.a));
        });
        ASSERT_LT((j - fd).cwiseAbs().maxCoeff(), 1e-7) << model.links()[l].name;
      }

      // A point rigidly attached to a random frame.
      const int f = rng.integer(0, static_cast<int>(model.frames().size()) - 1);
      const Vec3 local = rng.vec3(0.3);
      Matrix3X j(3, model.dof());
      point_jacobian(model, data, f, data.frame_poses[static_cast<std::size_t>(f)] * local, j);
      const auto fd = central_difference(q, 3, [&](const VecX& qq) {
        forward_kinematics(model, probe, qq);
        return Vec3(probe.frame_poses[static_cast<std::size_t>(f)] * local);
      });
      ASSERT_LT((j - fd).cwiseAbs().maxCoeff(), 1e-7);
    }
  }
}

TEST(Kinematics, LimitChecks) {
  const RobotModel model = io::load_robot("irb140");
  const VecX zero = VecX::Zero(model.dof());
  EXPECT_TRUE(check_limits(model, zero, zero, zero).ok());
  EXPECT_TRUE(check_limits(model, zero, zero, VecX()).ok());  // no acceleration given
  VecX q = zero;
  q[1] = model.joints()[1].limits.upper + 1e-3;
  LimitCheck c = check_limits(model, q, zero, zero);
  EXPECT_EQ(c.kind, LimitCheck::Kind::kPosition);
  EXPECT_EQ(c.joint, 1);
  EXPECT_TRUE(check_limits(model, q, zero, zero, 2e-3).ok());  // within tolerance
  VecX qd = zero;
  qd[5] = -model.joints()[5].limits.velocity * 1.01;
  c = check_limits(model, zero, qd, zero);
  EXPECT_EQ(c.kind, LimitCheck::Kind::kVelocity);
  EXPECT_EQ(c.joint, 5);
  VecX qdd = zero;
  qdd[2] = model.joints()[2].limits.acceleration * 2;
  EXPECT_EQ(check_limits(model, zero, zero, qdd).kind, LimitCheck::Kind::kAcceleration);
  qdd[3] = std::nan("");
  c = check_limits(model, q, qd, qdd);
  EXPECT_EQ(c.kind, LimitCheck::Kind::kNotFinite);  // reported before other violations
  EXPECT_EQ(c.joint, 3);
}

TEST(Kinematics, ForwardKinematicsDoesNotDependOnWorkspaceHistory) {
  const RobotModel model = io::load_robot("ur5e");
  RobotData a(model), b(model);
  Rng rng(204);
  const VecX q = rng.config(model);
  forward_kinematics(model, a, rng.config(model));
  forward_kinematics(model, a, q);
  forward_kinematics(model, b, q);
  for (std::size_t f = 0; f < a.frame_poses.size(); ++f)
    EXPECT_EQ(a.frame_poses[f].matrix(), b.frame_poses[f].matrix());
}

}  // namespace
}  // namespace dangerfield

namespace dangerfield {
namespace {

// Debug builds check the documented preconditions (DANGERFIELD_ASSERT) and
// stop at the first broken one, naming it; release builds compile them out.
TEST(Preconditions, AWrongSizeOrAnotherModelsDataStopsADebugBuild) {
#ifdef NDEBUG
  GTEST_SKIP() << "a release build: the checks are compiled out";
#else
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const RobotModel arm = io::load_robot("irb140");
  const RobotModel gantry = io::load_robot(testing::data_path("gantry.yaml"));
  RobotData data(arm), other(gantry);
  const VecX q = VecX::Zero(arm.dof());
  forward_kinematics(arm, data, q);  // the preconditions hold: no stop
  EXPECT_DEATH(forward_kinematics(arm, data, VecX::Zero(arm.dof() + 1)),
               "precondition failed: q has one value per joint");
  EXPECT_DEATH(forward_kinematics(arm, other, q), "precondition failed: data built for this model");
  const DangerField field(arm, FieldParams{}, 1);
  FieldResult out = field.make_result();
  const std::vector<Obstacle> point{Point{Vec3(1, 0, 1)}};
  EXPECT_DEATH((void)field.evaluate(data, VecX::Zero(2), point, out),
               "precondition failed: qd has one value per joint");
  FieldResult small;
  EXPECT_DEATH((void)field.evaluate(data, q, point, small), "out made by this field's make_result");
#endif
}

}  // namespace
}  // namespace dangerfield
