// The core alone: a two-link arm described in code, its danger field at a point.
#include <cstdio>

#include "dangerfield/danger_field.hpp"

int main() {
  using namespace dangerfield;
  RobotDescription d;
  d.name = "two_links";
  const JointLimits limits{-3.0, 3.0, 2.0, 10.0};
  d.joints = {{"j1", JointType::kRevolute, Vec3::UnitZ(), limits},
              {"j2", JointType::kRevolute, Vec3::UnitY(), limits}};
  Eigen::Isometry3d up = Eigen::Isometry3d::Identity();
  up.translation() = Vec3(0, 0, 0.5);
  d.frames = {{"base", -1, Eigen::Isometry3d::Identity(), -1, 0},
              {"l1", 0, Eigen::Isometry3d::Identity(), 0, 1},
              {"l2", 1, up, 1, 2},
              {"tip", 2, up, -1, 2}};
  d.links = {{"lower", {1, Vec3::Zero()}, {2, Vec3::Zero()}, 0.05},
             {"upper", {2, Vec3::Zero()}, {3, Vec3::Zero()}, 0.05}};
  d.tool_frame = 3;
  const RobotModel model(std::move(d));
  RobotData data(model);
  const VecX q = VecX::Zero(model.dof());
  forward_kinematics(model, data, q);
  compute_link_jacobians(model, data);
  const DangerField field(model, FieldParams{}, 1);
  FieldResult out = field.make_result();
  const std::vector<Obstacle> person{Point{Vec3(0.5, 0.0, 0.75)}};
  if (field.evaluate(data, VecX::Zero(model.dof()), person, out) != FieldStatus::kOk) return 1;
  std::printf("core_only: %d joints, SDF %.6f, clearance %.3f m\n", model.dof(), out.sdf,
              out.min_clearance);
  return 0;
}
