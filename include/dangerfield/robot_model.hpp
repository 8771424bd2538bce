// Serial robot: an immutable RobotModel and a RobotData workspace allocated
// once (the Pinocchio split). Free functions compute forward kinematics and
// Jacobians into the workspace; they are noexcept and allocation-free (real-
// time safe) once RobotData has been constructed for the model.
//
// Units: SI (m, rad, s). Revolute joints rotate about their axis, prismatic
// joints translate along it; both axes are unit vectors in the joint's child
// frame, passing through the child frame's origin (URDF convention).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "dangerfield/error.hpp"
#include "dangerfield/geometry.hpp"

namespace dangerfield {

using VecX = Eigen::VectorXd;
using Matrix3X = Eigen::Matrix<double, 3, Eigen::Dynamic>;
using Matrix6X = Eigen::Matrix<double, 6, Eigen::Dynamic>;

/// Thrown at setup when a robot description is invalid: key() (and
/// element()) names the offending element (e.g. "joint 'joint_2'"),
/// expected() what is wrong with it, what() both.
class ModelError : public Error {
 public:
  ModelError(std::string element, std::string message)
      : Error(std::move(element), std::move(message)) {}
  const std::string& element() const noexcept { return key(); }
};

enum class JointType { kRevolute, kPrismatic };

/// Per-joint limits: position [lower, upper] (rad or m), |velocity| and
/// |acceleration| bounds (rad/s, rad/s^2 or m/s, m/s^2), all finite.
struct JointLimits {
  double lower;
  double upper;
  double velocity;
  double acceleration;
};

/// A movable joint; its index in the chain is its index in q.
struct Joint {
  std::string name;
  JointType type;
  Vec3 axis;  ///< Unit axis in the child frame.
  JointLimits limits;
};

/// A frame of the kinematic tree: placement relative to the parent frame, then
/// the motion of `joint` (index into joints, or -1 for a fixed frame).
struct Frame {
  std::string name;
  int parent;  ///< Index of the parent frame, -1 for the root (the base frame).
  Eigen::Isometry3d placement;
  int joint;
  int joints_before;  ///< Number of movable joints between the root and this frame (inclusive).
};

/// End point of a wire-model link: a point fixed in a frame.
struct FramePoint {
  int frame;
  Vec3 offset;  ///< In the frame's coordinates (m).
};

/// Link i of the wire model: the segment from `a` to `b` with radius `radius`
/// (m), used for reported clearances only.
struct WireLink {
  std::string name;
  FramePoint a;
  FramePoint b;
  double radius;
};

/// A sign that tells an arm's inverse-kinematics branches apart (shoulder,
/// elbow, wrist): the branch of a configuration is the sign of each
/// indicator, and its zero set is the singularity between two branches.
///   kJointAngle: sin(q_joint - singular), e.g. the elbow or the wrist;
///   kPointSide:  (a x b).(p - o_a), a and b the axes of joints axis_a and
///                axis_b, o_a a point on a and p the origin of `frame`
///                (a shoulder: the wrist centre ahead of or behind axis 1).
struct BranchIndicator {
  enum class Kind { kJointAngle, kPointSide };
  std::string name;                ///< "shoulder", "elbow", "wrist".
  std::string positive, negative;  ///< What each sign is called ("up", "down").
  Kind kind = Kind::kJointAngle;
  int joint = -1;                ///< kJointAngle: the joint.
  double singular = 0.0;         ///< kJointAngle: its singular value (rad).
  int frame = -1;                ///< kPointSide: the frame whose origin is p.
  int axis_a = -1, axis_b = -1;  ///< kPointSide: the joints whose axes span the side.
};

/// What a loader (or user code) hands to RobotModel; validated on construction.
struct RobotDescription {
  std::string name;
  std::vector<Joint> joints;  ///< In chain order (root to tip).
  std::vector<Frame> frames;  ///< Topologically ordered: parents before children.
  std::vector<WireLink> links;
  int tool_frame = -1;
  std::vector<BranchIndicator> branches;  ///< May be empty: then any branch is one.
};

/// Immutable robot model. Construct once at setup; share between threads.
class RobotModel {
 public:
  /// Validates the description; throws ModelError naming the element otherwise.
  explicit RobotModel(RobotDescription description);

  const std::string& name() const noexcept { return d_.name; }
  int dof() const noexcept { return static_cast<int>(d_.joints.size()); }
  const std::vector<Joint>& joints() const noexcept { return d_.joints; }
  const std::vector<Frame>& frames() const noexcept { return d_.frames; }
  const std::vector<WireLink>& links() const noexcept { return d_.links; }
  int tool_frame() const noexcept { return d_.tool_frame; }
  const std::vector<BranchIndicator>& branches() const noexcept { return d_.branches; }
  /// The validated description (to derive a variant, e.g. other limits).
  const RobotDescription& description() const noexcept { return d_; }

  /// Index of a frame by name, or -1.
  int frame_index(const std::string& name) const noexcept;
  /// Index of a joint by name, or -1.
  int joint_index(const std::string& name) const noexcept;

  /// An upper bound on the tool point's distance from the root frame's origin
  /// over every configuration (m): the chain's offsets added up, with the
  /// prismatic joints at their longest travel. Setup only.
  double reach_bound() const;

  VecX lower_limits() const;
  VecX upper_limits() const;
  VecX velocity_limits() const;
  VecX acceleration_limits() const;

 private:
  RobotDescription d_;
};

/// Workspace for one model: allocate once, reuse every cycle.
struct RobotData {
  explicit RobotData(const RobotModel& model);

  std::vector<Eigen::Isometry3d> frame_poses;  ///< World (base) pose of every frame.
  std::vector<Vec3> axes;                      ///< World axis of every joint.
  std::vector<Vec3> origins;                   ///< World point on every joint axis.
  std::vector<Segment> link_segments;          ///< World segment of every wire link.
  std::vector<Matrix3X> link_jacobian_a;       ///< Position Jacobian of every link's end a.
  std::vector<Matrix3X> link_jacobian_b;       ///< Position Jacobian of every link's end b.
  Matrix6X tool_jacobian;                      ///< Geometric Jacobian of the tool point.
};

/// The paper's robot, the ABB IRB 140 (robots/irb140/): the robot of every
/// file and command that names none.
inline constexpr const char* kDefaultRobot = "irb140";

/// True if `data` has the sizes of a workspace built for `model` (its
/// frames, joints and links): the precondition of every function below,
/// checked by them in debug builds (DANGERFIELD_ASSERT). Real-time safe.
bool is_made_for(const RobotData& data, const RobotModel& model) noexcept;

/// Forward kinematics of every frame, joint axis and wire link for q (size
/// dof). Precondition: data was built for model. Real-time safe.
void forward_kinematics(const RobotModel& model, RobotData& data,
                        const Eigen::Ref<const VecX>& q) noexcept;

/// World pose of the tool frame after forward_kinematics(). Real-time safe.
const Eigen::Isometry3d& tool_pose(const RobotModel& model, const RobotData& data) noexcept;

/// Geometric Jacobian [linear; angular] (6 x dof, base frame) of the tool
/// point into data.tool_jacobian, after forward_kinematics(). Real-time safe.
void compute_tool_jacobian(const RobotModel& model, RobotData& data) noexcept;

/// Position Jacobian (3 x dof) of a world point `point` rigidly attached to
/// frame `frame`, after forward_kinematics(). Real-time safe.
void point_jacobian(const RobotModel& model, const RobotData& data, int frame, const Vec3& point,
                    Eigen::Ref<Matrix3X> jacobian) noexcept;

/// Position Jacobians of both ends of every wire link into data, after
/// forward_kinematics(). Real-time safe.
void compute_link_jacobians(const RobotModel& model, RobotData& data) noexcept;

/// J_i(s) = (1 - s) J_a + s J_b: the position Jacobian of the point r_i(s) of
/// link i, after compute_link_jacobians(). Real-time safe.
void link_point_jacobian(const RobotData& data, int link, double s,
                         Eigen::Ref<Matrix3X> jacobian) noexcept;

/// The velocities (m/s) of every wire link's end points at one joint
/// velocity, J_a qd and J_b qd: one product per link end, shared by the
/// danger field, SSM and the simulator's truth. A workspace: sized once for
/// a model (empty when default-made), one per thread.
class LinkEndVelocities {
 public:
  LinkEndVelocities() = default;
  explicit LinkEndVelocities(const RobotModel& model);

  /// Every link's end velocities at qd (size dof), after
  /// compute_link_jacobians() at the state of `data`. Precondition: made for
  /// data's model. Real-time safe.
  void update(const RobotData& data, const Eigen::Ref<const VecX>& qd) noexcept;

  /// Link `link`'s end a and end b velocities at the last update() (m/s).
  const Vec3& a(int link) const noexcept { return a_[static_cast<std::size_t>(link)]; }
  const Vec3& b(int link) const noexcept { return b_[static_cast<std::size_t>(link)]; }
  /// The links it holds (0 when default-made).
  std::size_t size() const noexcept { return a_.size(); }

 private:
  std::vector<Vec3> a_, b_;
};

/// Result of a limit check; `joint` is the first offending joint or -1.
struct LimitCheck {
  enum class Kind { kOk, kPosition, kVelocity, kAcceleration, kNotFinite };
  Kind kind = Kind::kOk;
  int joint = -1;
  bool ok() const noexcept { return kind == Kind::kOk; }
};

/// Checks q, qd and (optionally, may be empty) qdd against the model's limits
/// with a tolerance `tol` (same units). Non-finite values are reported first.
/// Real-time safe.
LimitCheck check_limits(const RobotModel& model, const Eigen::Ref<const VecX>& q,
                        const Eigen::Ref<const VecX>& qd, const Eigen::Ref<const VecX>& qdd,
                        double tol = 0.0) noexcept;

}  // namespace dangerfield
