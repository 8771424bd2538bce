// The danger field of the robot's wire model (paper eqs. 1-4, docs/design.md sec. 2)
// with its analytic gradients dSDF/dq and dDF/dqd.
//
// For each pair (link i, obstacle primitive j) the point r_ij is the point of
// primitive j closest to link i. The cumulative fields are integrals over the
// normalised link parameter s in [0, 1]:
//   SDF_ij = int k1 / |r - r_i(s)|^l1 ds,
//   DDF_ij = int k2 |v_i(s)|^l2 (1 + cos(r - r_i(s), v_i(s))) / |r - r_i(s)|^l3 ds,
// with distances clamped from below by d_min. The static part has closed forms
// for l1 = 1 and l1 = 2 (used, with their exact gradients); everything else is
// composite Gauss-Legendre, split where the integrand is not smooth (the clamp,
// the foot of the perpendicular, and where the speed along a link is least
// and nearly vanishes) and graded geometrically towards those points. The
// last break moves with qd; the integral does not depend on where it is split,
// so dDF/dqd at fixed nodes is the derivative of DDF to within the quadrature's
// error, and the closed-form SDF does not depend on qd at all.
#pragma once

#include <limits>
#include <span>
#include <string>
#include <vector>

#include "dangerfield/geometry.hpp"
#include "dangerfield/obstacle.hpp"
#include "dangerfield/point_cloud.hpp"
#include "dangerfield/robot_model.hpp"

namespace dangerfield {

/// Parameters of the field. Defaults: k1 = 1, k2 = 0.25, l1 = 1, l2 = 1, l3 = 2
/// are the values quoted for the original papers (docs/design.md sec. 2); d_min =
/// 0.01 m is ours (below the tracker's noise). The kinetic part uses
/// quadrature_order nodes on each piece of a mesh graded towards the point and
/// towards where the speed along a link is least: relative error below 1e-8 for
/// l2 in {0.5, 1, 1.5, 2, 3}, also where that speed is within 1 mm/s of zero
/// inside a link (tests/test_danger_field.cpp; seen: 1.5e-12 at worst).
struct FieldParams {
  double k1 = 1.0;
  double k2 = 0.25;
  double lambda1 = 1.0;
  double lambda2 = 1.0;
  double lambda3 = 2.0;
  double d_min = 0.01;           ///< Distance clamp (m), > 0.
  int quadrature_order = 16;     ///< Gauss-Legendre nodes per smooth piece, 1..64.
  bool use_closed_forms = true;  ///< Static part in closed form when l1 is 1 or 2.

  /// Throws Error naming the parameter and what was expected.
  void validate() const;
};

/// The field of one link at one point, and its partial derivatives with
/// respect to the link's end points (a, b) and end-point velocities (va, vb).
struct LinkField {
  double sdf = 0.0;
  double ddf = 0.0;
  Vec3 dsdf_da = Vec3::Zero();
  Vec3 dsdf_db = Vec3::Zero();
  Vec3 dddf_dva = Vec3::Zero();
  Vec3 dddf_dvb = Vec3::Zero();
};

/// Gauss-Legendre nodes and weights on [0, 1] (setup: allocates).
struct GaussLegendre {
  explicit GaussLegendre(int order);
  std::vector<double> nodes;
  std::vector<double> weights;
};

/// Which terms a field computes: both, or the static (SDF) alone, whose
/// kinetic integral is then never evaluated (DDF and dDF/dqd are 0).
enum class FieldTerms { kStaticAndKinetic, kStaticOnly };

/// Field of the link segment (a -> b, end velocities va, vb in m/s) at point r.
/// Zero-length links contribute nothing. Real-time safe.
LinkField link_field(const Segment& link, const Vec3& va, const Vec3& vb, const Vec3& r,
                     const FieldParams& params, const GaussLegendre& rule,
                     FieldTerms terms = FieldTerms::kStaticAndKinetic) noexcept;

/// Upper bounds of one pair's SDF and DDF (link_field() at a point whose
/// distance to the link axis is distance_m, end speeds at most
/// max_speed_mps): at most a few times the field when the point is far
/// against the link's length. Real-time safe.
struct FieldBound {
  double sdf = 0.0;
  double ddf = 0.0;
};
FieldBound pair_field_bound(double distance_m, double max_speed_mps, const FieldParams& params,
                            FieldTerms terms = FieldTerms::kStaticAndKinetic) noexcept;

/// One (link, obstacle) pair of an evaluation.
struct PairField {
  int link;
  int obstacle;      ///< Index into the obstacle list.
  Vec3 point;        ///< r_ij: the obstacle's point closest to the link (m).
  double distance;   ///< Link axis to obstacle (m), >= 0.
  double clearance;  ///< distance minus the link radius (m); <= 0 means contact.
  double sdf;
  double ddf;
};

/// Outcome of evaluate(); sized once by DangerField::make_result().
struct FieldResult {
  double sdf = 0.0;
  double ddf = 0.0;
  double df = 0.0;
  VecX grad_sdf_q;             ///< dSDF/dq (1/m^l1 per rad), size dof.
  VecX grad_df_qd;             ///< dDF/dqd = dDDF/dqd, size dof.
  double min_clearance = 0.0;  ///< Over all pairs (m); +inf without obstacles.
  int min_clearance_pair = -1;
  std::vector<PairField> pairs;  ///< Capacity links x max_obstacles; size = used pairs.
  /// Per (link, obstacle): the mesh triangle nearest at the last evaluation,
  /// tried first at the next (closest_points' hint); sized by make_result().
  std::vector<int> mesh_hints;
  /// Per (link, obstacle): the bounds of the link's earlier queries of that
  /// mesh (closest_points' cache), made by DangerField::prepare_mesh_queries();
  /// empty ones are ignored. They change the work, never the result.
  std::vector<MeshQueryCache> mesh_caches;
  /// True when evaluate()'s exact_above settled it: sdf, ddf, df and the
  /// pairs' sdf and ddf are then upper bounds (pair_field_bound()), the
  /// gradients 0; the geometry (pairs' points, clearances) is exact.
  bool bounded = false;
  /// Per link: its end points' velocities at the last evaluation (m/s).
  LinkEndVelocities link_velocities;
};

/// Resets a result to the field of no obstacle (zeros, infinite clearance,
/// no pairs). Real-time safe.
void reset_field(FieldResult& result) noexcept;

enum class FieldStatus { kOk, kTooManyObstacles, kNonFiniteInput };

/// The danger field of a robot. Immutable after construction; evaluate() is
/// noexcept and allocation-free for up to max_obstacles primitives.
class DangerField {
 public:
  /// Throws Error for invalid parameters. kStaticOnly: evaluate() leaves DDF
  /// and dDF/dqd at 0, at about a third of the cost (the generator's static
  /// obstacles: the control law uses their SDF gradient only).
  DangerField(const RobotModel& model, FieldParams params, int max_obstacles,
              FieldTerms terms = FieldTerms::kStaticAndKinetic);

  const FieldParams& params() const noexcept { return params_; }
  int max_obstacles() const noexcept { return max_obstacles_; }
  FieldResult make_result() const;
  /// Setup (allocates): readies `result` for evaluations against obstacle
  /// lists whose meshes are those of `obstacles`, at the same indices (the
  /// cell's, which do not change): each (link, mesh) pair keeps the bounds
  /// that let the next query skip most of the mesh. Without it, or for other
  /// obstacles at those indices, the evaluation is the same, at more work.
  /// Meshes of more than kMaxCachedMeshTriangles are left out: there, the
  /// bounds' memory traffic costs more than they save
  /// (BM_MeshClosestMovingLink). Throws Error for more obstacles than
  /// max_obstacles.
  static constexpr std::size_t kMaxCachedMeshTriangles = 4096;
  void prepare_mesh_queries(FieldResult& result, std::span<const Obstacle> obstacles) const;

  /// Field of the robot state against the obstacles. Preconditions:
  /// forward_kinematics() and compute_link_jacobians() ran on data for the
  /// same q; qd has size dof. `growth_m` (>= 0, finite, else
  /// kNonFiniteInput) grows every obstacle by that much toward each link:
  /// the field is evaluated at the grown surface's closest point (r_ij moved
  /// that far toward the link, never past its axis) and the clearance is that
  /// much less; how far a person may have moved since the data's capture
  /// (SupervisorParams::age_growth_mps). `exact_above`: when the pairs'
  /// bounds (pair_field_bound()) sum to at most this, the field is left at
  /// them (out.bounded; -inf, the default: always exact; NaN:
  /// kNonFiniteInput): for a caller that needs the field only above a value,
  /// e.g. a running maximum. Real-time safe.
  [[nodiscard]] FieldStatus evaluate(
      const RobotData& data, const Eigen::Ref<const VecX>& qd, std::span<const Obstacle> obstacles,
      FieldResult& out, double growth_m = 0.0,
      double exact_above = -std::numeric_limits<double>::infinity()) const noexcept;
  /// The same with each obstacle grown by its own amount (m): one value per
  /// obstacle, each >= 0 and finite (else kNonFiniteInput): people tracked
  /// apart, or the one guiding the arm by hand not grown. Real-time safe.
  [[nodiscard]] FieldStatus evaluate(
      const RobotData& data, const Eigen::Ref<const VecX>& qd, std::span<const Obstacle> obstacles,
      FieldResult& out, std::span<const double> growth_per_obstacle_m,
      double exact_above = -std::numeric_limits<double>::infinity()) const noexcept;

  /// The field of a point cloud (each point an obstacle point for every link,
  /// weighted), with dSDF/dq, dDF/dqd and the minimum clearance; no per-pair
  /// detail. Adds to `out` if `accumulate` (after evaluate() for the
  /// primitives), else resets it first. Preconditions as for evaluate(); the
  /// workspace holds cloud.size() points. Returns kTooManyObstacles beyond the
  /// workspace, kNonFiniteInput for NaN/Inf (out then unspecified). Real-time safe.
  [[nodiscard]] FieldStatus evaluate_cloud(const RobotData& data, const Eigen::Ref<const VecX>& qd,
                                           const PointCloud& cloud, const CloudParams& params,
                                           CloudWorkspace& workspace, FieldResult& out,
                                           bool accumulate = false,
                                           CloudStats* stats = nullptr) const noexcept;
  /// The same for points where they are (no copy: a binding's arrays).
  [[nodiscard]] FieldStatus evaluate_cloud(const RobotData& data, const Eigen::Ref<const VecX>& qd,
                                           const PointCloudView& cloud, const CloudParams& params,
                                           CloudWorkspace& workspace, FieldResult& out,
                                           bool accumulate = false,
                                           CloudStats* stats = nullptr) const noexcept;

  /// Static and kinetic field of the whole robot at a point of space (for the
  /// volumetric view), after forward_kinematics() and compute_link_jacobians().
  /// Real-time safe.
  void field_at(const RobotData& data, const Eigen::Ref<const VecX>& qd, const Vec3& point,
                double* sdf, double* ddf) const noexcept;

 private:
  const RobotModel* model_;
  FieldParams params_;
  int max_obstacles_;
  FieldTerms terms_;
  GaussLegendre rule_;
  GaussLegendre cloud_rule_{16};  // the fixed rule of evaluate_cloud()'s fast points
  template <class GrowthOf>
  FieldStatus evaluate_grown(const RobotData& data, const Eigen::Ref<const VecX>& qd,
                             std::span<const Obstacle> obstacles, FieldResult& out,
                             bool growth_valid, const GrowthOf& growth_of,
                             double exact_above) const noexcept;
};

}  // namespace dangerfield
