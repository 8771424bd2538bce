// ISO/TS 15066:2016 clause 5.5.4, eq. (1), term by term (docs/ssm.md).
#include "dangerfield/ssm.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "dangerfield/detail/assert.hpp"
#include "require.hpp"

namespace dangerfield {

using detail::require;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

void SsmParams::validate() const {
  // Ranges: anything a cell could need, and nothing that makes S_p meaningless.
  const auto in = [](double v, double lo, double hi) { return v >= lo && v <= hi; };  // NaN: no
  require(in(human_speed, 1e-3, 10.0), "human_speed", "a speed in [0.001, 10] m/s (ISO 13855: 1.6)",
          human_speed);
  require(in(human_speed_near, human_speed, 10.0), "human_speed_near",
          "a speed in [human_speed, 10] m/s (ISO 13855: 2.0)", human_speed_near);
  require(in(near_distance_m, 0.0, 10.0), "near_distance_m", "a distance in [0, 10] m",
          near_distance_m);
  require(in(reaction_s, 0.0, 10.0), "reaction_s", "a time in [0, 10] s", reaction_s);
  require(in(stop_delay_s, 0.0, 10.0), "stop_delay_s", "a time in [0, 10] s", stop_delay_s);
  require(in(intrusion_m, 0.0, 2.0), "intrusion_m", "a distance in [0, 2] m", intrusion_m);
  require(in(sensor_error_m, 0.0, 2.0), "sensor_error_m", "a distance in [0, 2] m", sensor_error_m);
  require(in(robot_error_m, 0.0, 2.0), "robot_error_m", "a distance in [0, 2] m", robot_error_m);
  require(in(guard_margin_m, 0.0, 2.0), "guard_margin_m", "a distance in [0, 2] m", guard_margin_m);
}

SsmTerms protective_separation(const SsmParams& p, double separation_m, double approach,
                               double reaction_s, double braking_s,
                               double extra_intrusion_m) noexcept {
  SsmTerms t;
  t.separation = separation_m;
  t.approach_speed = std::max(approach, 0.0);
  t.human_speed = p.human_speed_at(separation_m);
  t.reaction_time = reaction_s;
  t.stopping_time = p.stop_delay_s + braking_s;
  t.s_h = t.human_speed * (t.reaction_time + t.stopping_time);
  t.s_r = t.approach_speed * t.reaction_time;
  // Constant deceleration: the approach speed falls linearly to 0 over braking_s.
  t.s_s = t.approach_speed * (p.stop_delay_s + 0.5 * braking_s);
  t.constant = p.intrusion_m + extra_intrusion_m + p.sensor_error_m + p.robot_error_m;
  t.required = t.s_h + t.s_r + t.s_s + t.constant;
  return t;
}

double braking_time(const Eigen::Ref<const VecX>& qd,
                    const Eigen::Ref<const VecX>& deceleration) noexcept {
  DANGERFIELD_ASSERT(qd.size() == deceleration.size(), "braking_time: sizes differ");
  double t = 0.0;
  for (Eigen::Index k = 0; k < qd.size(); ++k) t = std::max(t, std::abs(qd[k]) / deceleration[k]);
  return t;
}

double speed_scale_human_speed(const SsmParams& p, double separation_m, double reaction_s,
                               double braking_s) noexcept {
  // Near already, or near before an arm at full speed could stop: the
  // near speed, so that crossing near_distance_m does not make S_p jump
  // past S (ISO 13855's two speeds are a step in S_p).
  const double window = reaction_s + p.stop_delay_s + braking_s;
  return separation_m - p.human_speed_near * window <= p.near_distance_m ? p.human_speed_near
                                                                         : p.human_speed;
}

double largest_speed_scale(const SsmParams& p, double separation_m, double approach,
                           double reaction_s, double braking_s, double extra_intrusion_m) noexcept {
  // S_p(sigma) = c0 + b sigma + a sigma^2: v_r and the braking time scale with sigma.
  const double v = std::max(approach, 0.0);
  const double vh = speed_scale_human_speed(p, separation_m, reaction_s, braking_s);
  const double c0 = vh * (reaction_s + p.stop_delay_s) + p.intrusion_m + extra_intrusion_m +
                    p.sensor_error_m + p.robot_error_m;
  const double b = vh * braking_s + v * (reaction_s + p.stop_delay_s);
  const double a = 0.5 * v * braking_s;
  const double room = separation_m - p.guard_margin_m - c0;
  if (!(room > 0.0)) return 0.0;  // too close even at rest (NaN too)
  if (a + b <= room) return 1.0;
  // The positive root, in the form that stays exact as a -> 0.
  return std::clamp(2.0 * room / (b + std::sqrt(b * b + 4.0 * a * room)), 0.0, 1.0);
}

namespace {
// v_r of the point at s of a link whose ends move at va and vb.
double point_approach_speed(const Vec3& va, const Vec3& vb, double s, const Vec3& toward) noexcept {
  const Vec3 v = (1.0 - s) * va + s * vb;
  return toward.isZero(0.0) ? v.norm() : v.dot(toward);
}
}  // namespace

double approach_speed(const RobotData& data, int link, double s, const Vec3& toward,
                      const Eigen::Ref<const VecX>& qd) noexcept {
  const auto i = static_cast<std::size_t>(link);
  return point_approach_speed(data.link_jacobian_a[i] * qd, data.link_jacobian_b[i] * qd, s,
                              toward);
}

double approach_speed(const LinkEndVelocities& velocities, int link, double s,
                      const Vec3& toward) noexcept {
  return point_approach_speed(velocities.a(link), velocities.b(link), s, toward);
}

SsmMonitor::SsmMonitor(const RobotModel& model, SsmParams params, const VecX& deceleration,
                       int max_obstacles)
    : model_(&model), params_(params), deceleration_(deceleration), velocities_(model) {
  params_.validate();
  require(deceleration_.size() == model.dof() && (deceleration_.array() > 0.0).all() &&
              deceleration_.allFinite(),
          "deceleration", "one finite limit > 0 per joint");
  require(max_obstacles >= 0, "max_obstacles", "an integer >= 0", max_obstacles);
  pairs_.resize(model.links().size() * static_cast<std::size_t>(max_obstacles));
}

bool SsmMonitor::measure(const RobotData& data, std::span<const Obstacle> person) noexcept {
  DANGERFIELD_ASSERT(is_made_for(data, *model_), "SsmMonitor::measure: data of another model");
  used_ = 0;
  const std::size_t links = model_->links().size();
  if (person.size() * links > pairs_.size()) return false;
  for (const Obstacle& o : person)
    if (!is_valid(o)) return false;
  for (std::size_t i = 0; i < links; ++i) {
    const Segment& seg = data.link_segments[i];
    const double radius = model_->links()[i].radius;
    for (std::size_t j = 0; j < person.size(); ++j) {
      const ClosestPoints cp = closest_points(seg, person[j]);
      SsmPair& p = pairs_[used_++];
      p.link = static_cast<int>(i);
      p.obstacle = static_cast<int>(j);
      p.separation = signed_clearance(seg, radius, person[j], cp);
      p.s = cp.s;
      // Overlapping: no direction, every motion counts as approach.
      p.toward =
          cp.distance > 1e-12 ? Vec3((cp.on_second - cp.on_first) / cp.distance) : Vec3::Zero();
      if (p.separation <= 0.0) p.toward.setZero();
    }
  }
  return true;
}

void SsmMonitor::evaluate(const RobotData& data, const Eigen::Ref<const VecX>& qd,
                          double reaction_s, SsmResult& out) const noexcept {
  evaluate_pairs(
      data, qd, [reaction_s](const SsmPair&) { return SsmObstacleTerms{reaction_s}; }, out);
}

void SsmMonitor::evaluate(const RobotData& data, const Eigen::Ref<const VecX>& qd,
                          std::span<const double> reaction_s_per_obstacle,
                          SsmResult& out) const noexcept {
  const auto of = [reaction_s_per_obstacle](const SsmPair& p) {
    const auto j = static_cast<std::size_t>(p.obstacle);
    return SsmObstacleTerms{j < reaction_s_per_obstacle.size() ? reaction_s_per_obstacle[j] : kInf};
  };
  evaluate_pairs(data, qd, of, out);
}

void SsmMonitor::evaluate(const RobotData& data, const Eigen::Ref<const VecX>& qd,
                          std::span<const SsmObstacleTerms> per_obstacle,
                          SsmResult& out) const noexcept {
  const auto of = [per_obstacle](const SsmPair& p) {
    const auto j = static_cast<std::size_t>(p.obstacle);
    return j < per_obstacle.size() ? per_obstacle[j] : SsmObstacleTerms{kInf};
  };
  evaluate_pairs(data, qd, of, out);
}

template <class TermsOf>
void SsmMonitor::evaluate_pairs(const RobotData& data, const Eigen::Ref<const VecX>& qd,
                                const TermsOf& terms_of, SsmResult& out) const noexcept {
  out = SsmResult{};
  out.min_separation = kInf;
  if (used_ == 0) return;
  const double braking = braking_time(qd, deceleration_);
  velocities_.update(data, qd);
  double worst_margin = kInf;
  for (std::size_t k = 0; k < used_; ++k) {
    const SsmPair& p = pairs_[k];
    const SsmObstacleTerms o = terms_of(p);
    if (o.exempt) continue;  // the guiding person's: not SSM
    out.valid = true;
    const double reaction_s = o.reaction_s;
    const double c = std::max(o.intrusion_m, 0.0);
    const double v = approach_speed(velocities_, p.link, p.s, p.toward);
    SsmTerms t = protective_separation(params_, p.separation, v, reaction_s, braking, c);
    out.min_separation = std::min(out.min_separation, p.separation);
    out.speed_scale = std::min(
        out.speed_scale, largest_speed_scale(params_, p.separation, v, reaction_s, braking, c));
    // No bounded T_r (data of unknown age): no separation is enough (0 x inf
    // terms would be NaN and compare as nothing).
    if (!(reaction_s >= 0.0 && reaction_s < kInf)) {
      t.required = kInf;
      out.speed_scale = 0.0;
    }
    if (t.margin() < worst_margin) {
      worst_margin = t.margin();
      out.worst = t;
      out.worst_link = p.link;
      out.worst_obstacle = p.obstacle;
      out.worst_s = p.s;
    }
  }
  if (!out.valid) out = SsmResult{};  // every pair exempt: nobody to monitor
}

}  // namespace dangerfield
