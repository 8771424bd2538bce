#include "dangerfield/robot_model.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

#include "dangerfield/detail/assert.hpp"

namespace dangerfield {
namespace {

std::string quoted(const char* kind, const std::string& name) {
  return std::string(kind) + " '" + name + "'";
}

bool finite(const Vec3& v) { return v.allFinite(); }

void validate_joint(Joint& j) {
  const std::string el = quoted("joint", j.name);
  if (!finite(j.axis) || j.axis.norm() < 1e-9)
    throw ModelError(el, "axis must be a finite non-zero vector");
  j.axis.normalize();
  const JointLimits& l = j.limits;
  if (!std::isfinite(l.lower) || !std::isfinite(l.upper))
    throw ModelError(el, "position limits must be finite");
  if (!(l.lower < l.upper)) {
    std::ostringstream m;
    m << "position limits out of order: lower " << l.lower << " >= upper " << l.upper
      << "; expected lower < upper";
    throw ModelError(el, m.str());
  }
  if (!std::isfinite(l.velocity) || !(l.velocity > 0.0))
    throw ModelError(el,
                     "velocity limit must be finite and > 0, got " + std::to_string(l.velocity));
  if (!std::isfinite(l.acceleration) || !(l.acceleration > 0.0))
    throw ModelError(
        el, "acceleration limit must be finite and > 0, got " + std::to_string(l.acceleration));
}

}  // namespace

RobotModel::RobotModel(RobotDescription description) : d_(std::move(description)) {
  const std::string robot = quoted("robot", d_.name);
  if (d_.joints.empty()) throw ModelError(robot, "has no movable joints");
  for (Joint& j : d_.joints) validate_joint(j);
  if (d_.frames.empty()) throw ModelError(robot, "has no frames");

  // Frames: parents first, each movable joint exactly once, joints in chain order
  // along every path from the root (this is what makes the robot serial).
  std::vector<int> seen(d_.joints.size(), 0);
  for (std::size_t f = 0; f < d_.frames.size(); ++f) {
    Frame& fr = d_.frames[f];
    const std::string el = quoted("frame", fr.name);
    if (fr.parent >= static_cast<int>(f) || (f == 0) != (fr.parent < 0))
      throw ModelError(el, "frames must be ordered parents first with a single root");
    if (!fr.placement.matrix().allFinite()) throw ModelError(el, "placement is not finite");
    const int before =
        fr.parent < 0 ? 0 : d_.frames[static_cast<std::size_t>(fr.parent)].joints_before;
    if (fr.joint >= static_cast<int>(d_.joints.size()) || fr.joint < -1)
      throw ModelError(el, "joint index out of range");
    if (fr.joint >= 0) {
      if (fr.joint != before)
        throw ModelError(
            el, "its " + quoted("joint", d_.joints[static_cast<std::size_t>(fr.joint)].name) +
                    " is not next in the serial chain; expected a single chain "
                    "of movable joints from the base to the tool");
      ++seen[static_cast<std::size_t>(fr.joint)];
      fr.joints_before = before + 1;
    } else {
      fr.joints_before = before;
    }
  }
  for (std::size_t k = 0; k < seen.size(); ++k)
    if (seen[k] != 1)
      throw ModelError(quoted("joint", d_.joints[k].name),
                       "must move exactly one frame, moves " + std::to_string(seen[k]));

  const int n_frames = static_cast<int>(d_.frames.size());
  if (d_.tool_frame < 0 || d_.tool_frame >= n_frames)
    throw ModelError(robot, "tool frame index out of range");
  if (d_.links.empty()) throw ModelError(robot, "has no wire-model links");
  for (const WireLink& l : d_.links) {
    const std::string el = quoted("link", l.name);
    for (const FramePoint* p : {&l.a, &l.b}) {
      if (p->frame < 0 || p->frame >= n_frames) throw ModelError(el, "frame index out of range");
      if (!finite(p->offset)) throw ModelError(el, "offset is not finite");
    }
    if (!std::isfinite(l.radius) || l.radius < 0.0)
      throw ModelError(el, "radius must be finite and >= 0, got " + std::to_string(l.radius));
  }
  const int n_joints = static_cast<int>(d_.joints.size());
  for (const BranchIndicator& b : d_.branches) {
    const std::string el = quoted("branch", b.name);
    if (b.name.empty() || b.positive.empty() || b.negative.empty() || b.positive == b.negative)
      throw ModelError(el, "needs a name and two different names for its signs");
    for (const BranchIndicator& o : d_.branches)
      if (&o != &b && o.name == b.name) throw ModelError(el, "is named twice");
    const auto joint_ok = [&](int j) { return j >= 0 && j < n_joints; };
    if (b.kind == BranchIndicator::Kind::kJointAngle &&
        (!joint_ok(b.joint) || !std::isfinite(b.singular)))
      throw ModelError(el, "needs a joint of the chain and a finite singular value");
    if (b.kind == BranchIndicator::Kind::kPointSide &&
        (b.frame < 0 || b.frame >= n_frames || !joint_ok(b.axis_a) || !joint_ok(b.axis_b) ||
         b.axis_a == b.axis_b))
      throw ModelError(el, "needs a frame and two different joints of the chain");
  }
}

int RobotModel::frame_index(const std::string& name) const noexcept {
  for (std::size_t i = 0; i < d_.frames.size(); ++i)
    if (d_.frames[i].name == name) return static_cast<int>(i);
  return -1;
}

int RobotModel::joint_index(const std::string& name) const noexcept {
  for (std::size_t i = 0; i < d_.joints.size(); ++i)
    if (d_.joints[i].name == name) return static_cast<int>(i);
  return -1;
}

namespace {
template <typename Get>
VecX collect(const std::vector<Joint>& joints, Get get) {
  VecX v(static_cast<Eigen::Index>(joints.size()));
  for (std::size_t i = 0; i < joints.size(); ++i)
    v[static_cast<Eigen::Index>(i)] = get(joints[i].limits);
  return v;
}
}  // namespace

double RobotModel::reach_bound() const {
  double reach = 0.0;
  for (int f = d_.tool_frame; f > 0 && d_.frames[static_cast<std::size_t>(f)].parent >= 0;
       f = d_.frames[static_cast<std::size_t>(f)].parent) {
    const Frame& frame = d_.frames[static_cast<std::size_t>(f)];
    reach += frame.placement.translation().norm();
    if (frame.joint >= 0) {
      const Joint& j = d_.joints[static_cast<std::size_t>(frame.joint)];
      if (j.type == JointType::kPrismatic)
        reach += std::max(std::abs(j.limits.lower), std::abs(j.limits.upper));
    }
  }
  return reach;
}

VecX RobotModel::lower_limits() const {
  return collect(d_.joints, [](const JointLimits& l) { return l.lower; });
}
VecX RobotModel::upper_limits() const {
  return collect(d_.joints, [](const JointLimits& l) { return l.upper; });
}
VecX RobotModel::velocity_limits() const {
  return collect(d_.joints, [](const JointLimits& l) { return l.velocity; });
}
VecX RobotModel::acceleration_limits() const {
  return collect(d_.joints, [](const JointLimits& l) { return l.acceleration; });
}

RobotData::RobotData(const RobotModel& model)
    : frame_poses(model.frames().size(), Eigen::Isometry3d::Identity()),
      axes(model.joints().size(), Vec3::Zero()),
      origins(model.joints().size(), Vec3::Zero()),
      link_segments(model.links().size(), Segment{Vec3::Zero(), Vec3::Zero()}),
      link_jacobian_a(model.links().size(), Matrix3X::Zero(3, model.dof())),
      link_jacobian_b(model.links().size(), Matrix3X::Zero(3, model.dof())),
      tool_jacobian(Matrix6X::Zero(6, model.dof())) {}

bool is_made_for(const RobotData& data, const RobotModel& model) noexcept {
  const auto dof = static_cast<std::size_t>(model.dof());
  return data.frame_poses.size() == model.frames().size() && data.axes.size() == dof &&
         data.origins.size() == dof && data.link_segments.size() == model.links().size() &&
         data.link_jacobian_a.size() == model.links().size() &&
         data.tool_jacobian.cols() == model.dof();
}

void forward_kinematics(const RobotModel& model, RobotData& data,
                        const Eigen::Ref<const VecX>& q) noexcept {
  DANGERFIELD_ASSERT(is_made_for(data, model), "data built for this model");
  DANGERFIELD_ASSERT(q.size() == model.dof(), "q has one value per joint");
  const auto& frames = model.frames();
  const auto& joints = model.joints();
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const Frame& fr = frames[f];
    Eigen::Isometry3d& pose = data.frame_poses[f];
    pose = fr.parent < 0 ? fr.placement
                         : data.frame_poses[static_cast<std::size_t>(fr.parent)] * fr.placement;
    if (fr.joint < 0) continue;
    const auto k = static_cast<std::size_t>(fr.joint);
    const Joint& j = joints[k];
    const double qk = q[fr.joint];
    if (j.type == JointType::kRevolute)
      pose.linear() = pose.linear() * Eigen::AngleAxisd(qk, j.axis).toRotationMatrix();
    else
      pose.translation() += pose.linear() * (qk * j.axis);
    data.axes[k] = pose.linear() * j.axis;
    data.origins[k] = pose.translation();
  }
  const auto& links = model.links();
  for (std::size_t i = 0; i < links.size(); ++i) {
    const WireLink& l = links[i];
    data.link_segments[i].a = data.frame_poses[static_cast<std::size_t>(l.a.frame)] * l.a.offset;
    data.link_segments[i].b = data.frame_poses[static_cast<std::size_t>(l.b.frame)] * l.b.offset;
  }
}

const Eigen::Isometry3d& tool_pose(const RobotModel& model, const RobotData& data) noexcept {
  return data.frame_poses[static_cast<std::size_t>(model.tool_frame())];
}

void point_jacobian(const RobotModel& model, const RobotData& data, int frame, const Vec3& point,
                    Eigen::Ref<Matrix3X> jacobian) noexcept {
  DANGERFIELD_ASSERT(is_made_for(data, model), "data built for this model");
  DANGERFIELD_ASSERT(frame >= 0 && frame < static_cast<int>(model.frames().size()),
                     "a frame of the model");
  DANGERFIELD_ASSERT(jacobian.cols() == model.dof(), "the Jacobian has one column per joint");
  const int moving = model.frames()[static_cast<std::size_t>(frame)].joints_before;
  const auto& joints = model.joints();
  for (int k = 0; k < model.dof(); ++k) {
    const auto ku = static_cast<std::size_t>(k);
    if (k >= moving)
      jacobian.col(k).setZero();
    else if (joints[ku].type == JointType::kRevolute)
      jacobian.col(k) = data.axes[ku].cross(point - data.origins[ku]);
    else
      jacobian.col(k) = data.axes[ku];
  }
}

void compute_tool_jacobian(const RobotModel& model, RobotData& data) noexcept {
  const int tool = model.tool_frame();
  const Vec3 p = tool_pose(model, data).translation();
  point_jacobian(model, data, tool, p, data.tool_jacobian.topRows<3>());
  const int moving = model.frames()[static_cast<std::size_t>(tool)].joints_before;
  for (int k = 0; k < model.dof(); ++k) {
    const auto ku = static_cast<std::size_t>(k);
    const bool rotates = k < moving && model.joints()[ku].type == JointType::kRevolute;
    data.tool_jacobian.col(k).tail<3>() = rotates ? data.axes[ku] : Vec3::Zero();
  }
}

void compute_link_jacobians(const RobotModel& model, RobotData& data) noexcept {
  const auto& links = model.links();
  for (std::size_t i = 0; i < links.size(); ++i) {
    point_jacobian(model, data, links[i].a.frame, data.link_segments[i].a, data.link_jacobian_a[i]);
    point_jacobian(model, data, links[i].b.frame, data.link_segments[i].b, data.link_jacobian_b[i]);
  }
}

void link_point_jacobian(const RobotData& data, int link, double s,
                         Eigen::Ref<Matrix3X> jacobian) noexcept {
  const auto i = static_cast<std::size_t>(link);
  jacobian = (1.0 - s) * data.link_jacobian_a[i] + s * data.link_jacobian_b[i];
}

LinkEndVelocities::LinkEndVelocities(const RobotModel& model)
    : a_(model.links().size(), Vec3::Zero()), b_(model.links().size(), Vec3::Zero()) {}

void LinkEndVelocities::update(const RobotData& data, const Eigen::Ref<const VecX>& qd) noexcept {
  DANGERFIELD_ASSERT(data.link_jacobian_a.size() == a_.size(), "LinkEndVelocities: another model");
  for (std::size_t i = 0; i < a_.size(); ++i) {
    a_[i] = data.link_jacobian_a[i] * qd;
    b_[i] = data.link_jacobian_b[i] * qd;
  }
}

LimitCheck check_limits(const RobotModel& model, const Eigen::Ref<const VecX>& q,
                        const Eigen::Ref<const VecX>& qd, const Eigen::Ref<const VecX>& qdd,
                        double tol) noexcept {
  using Kind = LimitCheck::Kind;
  const auto& joints = model.joints();
  const bool with_acc = qdd.size() > 0;
  for (int k = 0; k < model.dof(); ++k)
    if (!std::isfinite(q[k]) || !std::isfinite(qd[k]) || (with_acc && !std::isfinite(qdd[k])))
      return {Kind::kNotFinite, k};
  for (int k = 0; k < model.dof(); ++k) {
    const JointLimits& l = joints[static_cast<std::size_t>(k)].limits;
    if (q[k] < l.lower - tol || q[k] > l.upper + tol) return {Kind::kPosition, k};
    if (std::abs(qd[k]) > l.velocity + tol) return {Kind::kVelocity, k};
    if (with_acc && std::abs(qdd[k]) > l.acceleration + tol) return {Kind::kAcceleration, k};
  }
  return {};
}

}  // namespace dangerfield
