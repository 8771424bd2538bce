#include "dangerfield/sim/simulator.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "dangerfield/detail/visit.hpp"
#include "dangerfield/io/config_error.hpp"

namespace dangerfield::sim {

double ArmParams::stop_delay_s() const noexcept {
  // Behind a ramp a second-order follower lags 2 zeta / omega; underdamped,
  // it coasts past the reference's stop by its overshoot, at most
  // exp(-zeta pi / sqrt(1 - zeta^2)) / omega per unit of speed.
  const double w = 2.0 * M_PI * natural_frequency_hz;
  const double z = damping_ratio;
  const double coast = z < 1.0 ? std::exp(-z * M_PI / std::sqrt(1.0 - z * z)) / w : 0.0;
  return delay_s + 2.0 * z / w + coast;
}

SimulatedArm::SimulatedArm(const RobotModel& model, ArmParams params, double period_s,
                           const VecX& q0)
    : params_(params),
      period_(period_s),
      delay_line_(static_cast<std::size_t>(std::lround(params.delay_s / period_s)) + 1, q0),
      q_(q0),
      qd_(VecX::Zero(q0.size())),
      lower_(model.lower_limits()),
      upper_(model.upper_limits()),
      v_max_(model.velocity_limits()) {}

void SimulatedArm::step(const VecX& q_ref) {
  // Pure delay, then q'' = w^2 (q_ref - q) - 2 zeta w q', inside the arm's limits.
  delay_line_[head_] = q_ref;
  head_ = (head_ + 1) % delay_line_.size();
  const VecX& delayed = delay_line_[head_];
  const double w = 2.0 * M_PI * params_.natural_frequency_hz;
  const int substeps = 4;  // the lag is stiff against the 4 ms period
  const double h = period_ / substeps;
  for (int i = 0; i < substeps; ++i) {
    const VecX acc = w * w * (delayed - q_) - 2.0 * params_.damping_ratio * w * qd_;
    qd_ = (qd_ + h * acc).cwiseMax(-v_max_).cwiseMin(v_max_);
    q_ = (q_ + h * qd_).cwiseMax(lower_).cwiseMin(upper_);
  }
}

namespace {

// How far any point of an obstacle moved from `was` to `now` (m); +inf if
// it changed in a way this does not bound (another type, a box, a mesh).
double moved(const Obstacle& was, const Obstacle& now) {
  if (was.index() != now.index()) return std::numeric_limits<double>::infinity();
  const auto d = [](const Vec3& a, const Vec3& b) { return (a - b).norm(); };
  return std::visit(
      [&](const auto& a) -> double {
        using T = std::decay_t<decltype(a)>;
        const T& b = std::get<T>(now);
        if constexpr (std::is_same_v<T, Point>) {
          return d(a.p, b.p);
        } else if constexpr (std::is_same_v<T, Segment>) {
          return std::max(d(a.a, b.a), d(a.b, b.b));
        } else if constexpr (std::is_same_v<T, Triangle>) {
          return std::max({d(a.a, b.a), d(a.b, b.b), d(a.c, b.c)});
        } else if constexpr (std::is_same_v<T, Sphere>) {
          return d(a.center, b.center) + std::abs(a.radius - b.radius);
        } else if constexpr (std::is_same_v<T, Capsule>) {
          return std::max(d(a.axis.a, b.axis.a), d(a.axis.b, b.axis.b)) +
                 std::abs(a.radius - b.radius);
        } else if constexpr (std::is_same_v<T, MeshRef>) {
          return a.mesh == b.mesh ? 0.0 : std::numeric_limits<double>::infinity();
        } else if constexpr (std::is_same_v<T, Box>) {
          return a.center == b.center && a.rotation == b.rotation &&
                         a.half_extents == b.half_extents
                     ? 0.0
                     : std::numeric_limits<double>::infinity();
        } else {
          static_assert(detail::always_false<T>, "moved: an obstacle type not handled");
        }
      },
      was);
}

// The truth, cycle after cycle: the least signed clearance (a link inside an
// obstacle reports how deep) over every link and obstacle, and the first
// obstacle that has it. Exact, and cheaper than every pair each cycle: a
// pair's clearance falls at most by how far its link and its obstacle moved,
// so a pair whose last clearance less that is still above the least found
// this cycle cannot have the least and is not computed (the nearest pair of
// the last cycle is computed first). Allocates on the first call and when
// the number of obstacles changes.
class LeastClearance {
 public:
  double operator()(const RobotModel& model, const RobotData& data,
                    std::span<const Obstacle> obstacles, int* nearest = nullptr,
                    std::span<const std::uint8_t> skip = {}) {
    const std::size_t nl = data.link_segments.size(), no = obstacles.size();
    if (nearest != nullptr) *nearest = -1;
    if (no != last_obstacles_.size() || links_.size() != nl) {  // start over
      links_ = data.link_segments;
      last_obstacles_.assign(obstacles.begin(), obstacles.end());
      bound_.assign(nl * no, -std::numeric_limits<double>::infinity());
      value_.assign(nl * no, 0.0);
      warm_ = 0;
    }
    // The bounds, lowered by how far each link and obstacle moved.
    for (std::size_t l = 0; l < nl; ++l) {
      const Segment& now = data.link_segments[l];
      const double dl = std::max((now.a - links_[l].a).norm(), (now.b - links_[l].b).norm());
      links_[l] = now;
      for (std::size_t j = 0; j < no; ++j) bound_[l * no + j] -= dl;
    }
    for (std::size_t j = 0; j < no; ++j) {
      const double dj = moved(last_obstacles_[j], obstacles[j]);
      last_obstacles_[j] = obstacles[j];
      if (dj == 0.0) continue;
      for (std::size_t l = 0; l < nl; ++l) bound_[l * no + j] -= dj;
    }
    double best = std::numeric_limits<double>::infinity();
    // Obstacles left out (the guiding person's) keep their bounds, lowered as
    // they move, for when they count again.
    const auto skipped = [&](std::size_t k) { return k % no < skip.size() && skip[k % no] != 0; };
    const auto compute = [&](std::size_t k) {
      const double c = signed_clearance(data.link_segments[k / no], model.links()[k / no].radius,
                                        obstacles[k % no]);
      bound_[k] = value_[k] = c;
      best = std::min(best, c);
    };
    if (nl * no == 0) return best;
    if (!skipped(warm_)) compute(warm_);
    for (std::size_t k = 0; k < nl * no; ++k) {
      if (k == warm_ && !skipped(k)) continue;
      if (skipped(k) || bound_[k] > best) {  // strictly: a bounded-out pair is never the least
        value_[k] = std::numeric_limits<double>::infinity();
        continue;
      }
      compute(k);
    }
    // The first pair in order with the least (as a loop over every pair finds).
    for (std::size_t k = 0; k < nl * no && std::isfinite(best); ++k)
      if (value_[k] == best) {
        warm_ = k;
        if (nearest != nullptr) *nearest = static_cast<int>(k % no);
        break;
      }
    return best;
  }

 private:
  std::vector<Segment> links_;
  std::vector<Obstacle> last_obstacles_;
  std::vector<double> bound_, value_;  // per pair (link-major)
  std::size_t warm_ = 0;
};

// Percentiles of compute times in fixed memory: log-spaced bins from 0.01 us
// to 10 s, each 0.5 % wide; a percentile is its bin's geometric centre.
class TimeHistogram {
 public:
  void add(double us) {
    ++count_;
    max_ = std::max(max_, us);
    const double x = std::log(std::max(us, kLow) / kLow) / kLogStep;
    ++bins_[static_cast<std::size_t>(std::min(x, static_cast<double>(kBins - 1)))];
  }
  // The smallest bin holding the ceil(p n)-th sample (p = 1: the maximum).
  double percentile(double p) const {
    if (count_ == 0) return 0.0;
    if (p >= 1.0) return max_;
    const long rank = std::max(1L, static_cast<long>(std::ceil(p * static_cast<double>(count_))));
    long seen = 0;
    for (std::size_t b = 0; b < kBins; ++b) {
      seen += bins_[b];
      if (seen >= rank)
        return std::min(max_, kLow * std::exp((static_cast<double>(b) + 0.5) * kLogStep));
    }
    return max_;
  }

 private:
  static constexpr std::size_t kBins = 4096;
  static constexpr double kLow = 0.01;
  static constexpr double kLogStep = 20.7232658369 / kBins;  // ln(1e9) / bins
  std::array<long, kBins> bins_{};
  long count_ = 0;
  double max_ = 0.0;
};

}  // namespace

SimResult run_scenario(const Scenario& sc, const std::function<void(double)>& progress,
                       const std::function<void(const TrackerFrame&)>& on_frame,
                       const std::function<void(const CycleView&)>& on_cycle) {
  return run_scenario(sc, RunOptions{progress, on_frame, on_cycle, true});
}

namespace {

// Everyone in the cell, as the supervisor sees them and as they are: each
// synthetic person through their own tracker model, or a recording (of one
// or several people, in either form of the stream) replayed at its capture
// times plus the latency (then the best truth there is too). The tracks
// (PeopleTracks, fed frame by frame as a cell's receiver feeds them) are
// what the supervisor gets: one per person, each with its own age.
class PersonSource {
 public:
  PersonSource(const Scenario& sc, const std::function<void(const TrackerFrame&)>& on_frame)
      : sc_(sc),
        tracks_(sc.max_people, body_primitives(sc.body_parts)),
        replay_model_(layout(sc), PrimitiveJoints::of(layout(sc)), sc.replay_radii,
                      sc.replay_min_confidence, sc.body_parts),
        on_frame_(on_frame) {
    people_.reserve(sc.people.size());
    for (const ScenarioPerson& p : sc.people)
      people_.push_back(Synthetic{
          p.id, SyntheticPerson(p.motion),
          // Person 0 keeps the scenario's seed: one person runs as before.
          Tracker(p.tracker, sc.seed ^ (static_cast<std::uint64_t>(p.id) * 0x9E3779B97F4A7C15ull)),
          // As tracked (the camera's joints, the scenario's body), and as
          // they are (the whole body, legs included).
          PersonModel(p.tracker.layout, PrimitiveJoints::of(p.tracker.layout), p.radii,
                      p.min_confidence, sc.body_parts),
          PersonModel(SyntheticPerson::layout(), PrimitiveJoints::nite15(), p.radii, 0.0)});
    truth_.resize(people_.size() * kTruthPrimitives);
    truth_prev_.resize(truth_.size());
    truth_seen_.resize(truth_.size());
    // The truth of the last kHistoryS, cycle by cycle: where each person was
    // when the data the controller has were captured.
    history_.resize(static_cast<std::size_t>(std::ceil(kHistoryS / sc.generator.period_s)) + 1);
    for (auto& h : history_) h.resize(truth_.size());
    history_t_.assign(history_.size(), -std::numeric_limits<double>::infinity());
    guides_.reserve(people_.size());
    guide_skip_.assign(truth_.size(), 0);
    frame_.bodies.reserve(1);
  }

  static int body_primitives(BodyParts parts) {
    return parts == BodyParts::kFull ? PersonModel::kMaxPrimitives : PersonModel::kPaperPrimitives;
  }

  // The trackers run for a second before the robot starts: the cell is
  // watched before anything moves.
  void watch_before_start(double period, const Vec3& tool) {
    for (Synthetic& p : people_)
      for (long k = -static_cast<long>(std::lround(1.0 / period)); k < 0; ++k) {
        const double t = static_cast<double>(k) * period;
        deliver(p, p.tracker.update(t, p.person.update(t, tool)));
      }
  }

  // What the supervisor gets at t: every person's tracked primitives, their
  // own C and whose hand is on the tool, the oldest data's age, and the
  // guiding hands' force on the tool (base frame).
  struct View {
    std::span<const Obstacle> obstacles;
    std::span<const ObstacleInfo> info;
    double age = 0.0;
    Vec3 force = Vec3::Zero();
  };
  View step(double t, const Vec3& tool, const Vec3& tool_v) {
    View v;
    guides_.clear();
    std::copy(truth_.begin(), truth_.end(), truth_prev_.begin());
    for (std::size_t i = 0; i < people_.size(); ++i) {
      Synthetic& p = people_[i];
      const Skeleton& s = p.person.update(t, tool);
      std::span<Obstacle> truth(truth_.data() + i * kTruthPrimitives, kTruthPrimitives);
      if (!p.body.to_primitives(s, candidate_))
        throw std::logic_error("synthetic person produced an invalid skeleton");
      std::copy(candidate_.begin(), candidate_.begin() + kTruthPrimitives, truth.begin());
      deliver(p, p.tracker.update(t, s));
      if (const auto& anchor = p.person.guide_anchor()) {
        Vec3 f = sc_.hand.stiffness * (*anchor - tool) - sc_.hand.damping * tool_v;
        if (f.norm() > sc_.hand.max_force) f *= sc_.hand.max_force / f.norm();
        v.force += f;
      }
      // A hand on the tool on purpose: this person guides (and only they).
      const bool guiding = p.person.touching_tool();
      std::fill_n(guide_skip_.begin() + static_cast<long>(i * kTruthPrimitives), kTruthPrimitives,
                  guiding ? 1 : 0);
      if (guiding) guides_.push_back(p.id);
    }
    while (next_frame_ < sc_.replay.size() &&
           sc_.replay[next_frame_].t_s + sc_.replay_latency_s <= t + 1e-12) {
      const TrackerFrame& f = sc_.replay[next_frame_++];
      tracks_.see_frame(f, replay_model_, f.t_s);
      if (on_frame_) on_frame_(f);
    }
    if (!people_.empty()) {
      head_ = (head_ + 1) % history_.size();
      history_[head_] = truth_;
      history_t_[head_] = t;
    }
    v.obstacles = tracks_.obstacles();
    v.info = tracks_.obstacle_info(t, guides_);
    // No tracker at all: an empty cell, always fresh.
    v.age = people_.empty() && sc_.replay.empty() ? 0.0 : tracks_.age(t);
    return v;
  }

  // The people where they are (a recording: as tracked), whose each is, and
  // the guides' (1) to leave out of what is counted against the arm.
  std::span<const Obstacle> truth() const {
    return people_.empty() ? tracks_.obstacles() : std::span<const Obstacle>(truth_);
  }
  // The truth one cycle before (empty for a recording: no truth between frames).
  std::span<const Obstacle> truth_before() const {
    return people_.empty() ? std::span<const Obstacle>{} : std::span<const Obstacle>(truth_prev_);
  }
  // Everyone where they truly were when the controller's data of them were
  // captured (a recording: as tracked, which is then the truth), at t; false
  // for a person's data older than the history (then their oldest there).
  std::span<const Obstacle> truth_when_captured(double t, std::vector<std::uint8_t>& too_old) {
    too_old.assign(people_.size(), 0);
    if (people_.empty()) return tracks_.obstacles();
    for (std::size_t i = 0; i < people_.size(); ++i) {
      const double captured = t - tracks_.age_of_person(people_[i].id, t);
      // The cycle that captured it: the first one at or after its stamp.
      std::size_t k = head_, steps = 0;
      while (steps + 1 < history_.size()) {
        const std::size_t before = (k + history_.size() - 1) % history_.size();
        if (!(history_t_[before] >= captured - 1e-9)) break;
        k = before;
        ++steps;
      }
      if (steps + 1 == history_.size() || !std::isfinite(captured)) too_old[i] = 1;
      std::copy_n(history_[k].begin() + static_cast<long>(i * kTruthPrimitives), kTruthPrimitives,
                  truth_seen_.begin() + static_cast<long>(i * kTruthPrimitives));
    }
    return truth_seen_;
  }
  static constexpr double kHistoryS = 1.5;
  std::span<const std::uint8_t> guide_skip() const {
    return people_.empty() ? std::span<const std::uint8_t>{}
                           : std::span<const std::uint8_t>(guide_skip_);
  }
  int truth_person(int obstacle) const {
    return people_.empty() ? tracks_.person_of(obstacle)
                           : people_[static_cast<std::size_t>(obstacle) / kTruthPrimitives].id;
  }
  int tracked_person(int obstacle) const { return tracks_.person_of(obstacle); }
  // A tracked obstacle's data age at t (its person's last good frame).
  double tracked_age(int obstacle, double t) const { return tracks_.age_of(obstacle, t); }
  // A person's data age at t (+inf: not tracked).
  double person_age(int id, double t) const { return tracks_.age_of_person(id, t); }
  std::span<const int> guides() const { return guides_; }
  bool is_guide(int id) const {
    return std::find(guides_.begin(), guides_.end(), id) != guides_.end();
  }
  bool synthetic() const { return !people_.empty(); }
  const PeopleTracks& tracks() const { return tracks_; }
  // Hands on the tool: someone holds it.
  bool holding_tool() const {
    return std::any_of(people_.begin(), people_.end(),
                       [](const Synthetic& p) { return p.person.holding_tool(); });
  }
  int missed_grabs() const {
    int n = 0;
    for (const Synthetic& p : people_) n += p.person.missed_grabs();
    return n;
  }
  int lost_grips() const {
    int n = 0;
    for (const Synthetic& p : people_) n += p.person.lost_grips();
    return n;
  }
  static constexpr std::size_t kTruthPrimitives = PersonModel::kMaxPrimitives;

 private:
  struct Synthetic {
    int id;
    SyntheticPerson person;
    Tracker tracker;
    PersonModel model;  // the tracker's frames
    PersonModel body;   // the true skeleton
    double last_capture = -std::numeric_limits<double>::infinity();
    double last_recorded = -std::numeric_limits<double>::infinity();
  };
  static const SkeletonLayout& layout(const Scenario& sc) {
    return sc.replay.empty() ? SyntheticPerson::layout() : sc.replay_layout;
  }
  // A frame from a person's tracker: the newest one updates their track
  // (an unusable one leaves them unknown, their data ageing).
  void deliver(Synthetic& p, const Skeleton* f) {
    if (f == nullptr) return;
    if (f->t_s > p.last_capture) {
      const bool ok = p.model.to_primitives(*f, candidate_, &intrusion_);
      if (ok) p.last_capture = f->t_s;
      tracks_.see(p.id, ok ? &candidate_ : nullptr, f->t_s, &intrusion_);
    }
    if (on_frame_ && f->t_s > p.last_recorded) {
      frame_.t_s = f->t_s;
      frame_.frame = f->frame;
      frame_.lists_everyone = false;
      frame_.bodies.assign(1, *f);
      frame_.bodies.front().person = p.id;
      on_frame_(frame_);
      p.last_recorded = f->t_s;
    }
  }

  const Scenario& sc_;
  std::vector<Synthetic> people_;
  PeopleTracks tracks_;
  PersonModel replay_model_;
  const std::function<void(const TrackerFrame&)>& on_frame_;
  std::size_t next_frame_ = 0;
  std::vector<Obstacle> truth_, truth_prev_;    // kTruthPrimitives per synthetic person
  std::vector<Obstacle> truth_seen_;            // truth_when_captured()'s
  std::vector<std::vector<Obstacle>> history_;  // a ring of truth_, cycle by cycle
  std::vector<double> history_t_;
  std::size_t head_ = 0;
  std::vector<std::uint8_t> guide_skip_;  // beside truth_: 1 for a guide's
  std::vector<int> guides_;               // the guides' tracker ids
  PersonPrimitives candidate_{};
  PersonIntrusions intrusion_{};
  TrackerFrame frame_;
};

// The truth of SSM (docs/ssm.md, "Ground truth"): the arm where it is, at
// its measured speed, against the people where they are, at their true
// speed toward it, T_r the true age of what the controller had, T_s the
// arm's own stop (ArmParams::stop_delay_s()); C = Z_d = Z_r = 0. Each cycle
// with S_true < S_p_true while the arm moves is put down to a reason: the
// person came faster than v_h, or was unseen (stale or not yet tracked)
// within T_r + T_s of it, or neither (within SSM's assumptions).
// The most true primitives a scenario's people can have at once.
std::size_t max_truth_primitives(const Scenario& sc) {
  return std::max<std::size_t>(
      sc.people.size() * PersonSource::kTruthPrimitives,
      static_cast<std::size_t>(sc.max_people) * PersonModel::kMaxPrimitives * 2);
}

class TruthMonitor {
 public:
  enum Reason { kFaster = 0, kUnseen = 1, kWithin = 2 };
  struct Result {
    bool valid = false;  // someone who counts was there
    double separation = std::numeric_limits<double>::infinity();
    double required = std::numeric_limits<double>::quiet_NaN();
    double margin = std::numeric_limits<double>::quiet_NaN();
    int person = -1;
    Reason reason = kWithin;
  };

  TruthMonitor(const RobotModel& model, const Scenario& sc, const VecX& deceleration)
      : sc_(sc),
        params_(truth_params(sc)),
        monitor_(model, params_, deceleration, static_cast<int>(max_truth_primitives(sc))),
        velocities_(model),
        point_speeds_(max_truth_primitives(sc)) {}

  // After forward_kinematics() and compute_link_jacobians() of the measured q.
  const Result& evaluate(const RobotData& data, const VecX& qd, PersonSource& people, double t) {
    result_ = Result{};
    const std::span<const Obstacle> truth = people.truth_when_captured(t, too_old_);
    const std::span<const Obstacle> now = people.truth(), before = people.truth_before();
    const std::span<const std::uint8_t> skip = people.guide_skip();
    if (truth.empty() || !monitor_.measure(data, truth)) return result_;
    const double period = sc_.generator.period_s;
    const double braking = braking_time(qd, monitor_.deceleration());
    const double stopping = params_.stop_delay_s + braking;
    velocities_.update(data, qd);
    // Each primitive's point velocities once, not once per link.
    const bool recorded = before.size() == now.size() && now.size() == truth.size();
    if (recorded)
      for (std::size_t j = 0; j < now.size() && j < point_speeds_.size(); ++j)
        point_speeds_[j] = point_velocities(before[j], now[j], period);
    double worst = std::numeric_limits<double>::infinity();
    for (const SsmPair& pair : monitor_.pairs()) {
      const auto j = static_cast<std::size_t>(pair.obstacle);
      if (j < skip.size() && skip[j] != 0) continue;  // the guide's hand on the tool
      const int person = people.truth_person(pair.obstacle);
      const double reaction = people.person_age(person, t) + period + sc_.generator.ssm.reaction_s;
      // The person's speed toward the arm: of their primitive's fastest
      // point along the pair's normal (a recording: ISO's v_h).
      const double iso = sc_.generator.ssm.human_speed_at(pair.separation);
      const double vh =
          recorded && j < point_speeds_.size() ? point_speeds_[j].toward(-pair.toward) : iso;
      const double vr = approach_speed(velocities_, pair.link, pair.s, pair.toward);
      SsmParams p = params_;
      p.human_speed = p.human_speed_near = vh;
      SsmTerms terms = protective_separation(p, pair.separation, vr, reaction, braking);
      if (!(reaction < std::numeric_limits<double>::infinity())) terms.required = reaction;
      // Unseen: stale now (or older than the history), or (a recording's
      // person) seen for the first time.
      const std::size_t who = j / PersonSource::kTruthPrimitives;
      note(person, t, vh > iso,
           !(people.person_age(person, t) <= sc_.supervisor.max_obstacle_age_s) ||
               (who < too_old_.size() && too_old_[who] != 0) ||
               (!people.synthetic() && seen_.find(person) == seen_.end()));
      result_.valid = true;
      result_.separation = std::min(result_.separation, pair.separation);
      if (terms.margin() < worst) {
        worst = terms.margin();
        result_.required = terms.required;
        result_.margin = terms.margin();
        result_.person = person;
        result_.reason = reason(person, t, reaction + stopping);
      }
    }
    return result_;
  }

 private:
  static SsmParams truth_params(const Scenario& sc) {
    SsmParams p = sc.generator.ssm;
    p.stop_delay_s = sc.arm.stop_delay_s();
    p.intrusion_m = p.sensor_error_m = p.robot_error_m = p.guard_margin_m = 0.0;
    return p;
  }
  // The velocities (m/s) of a primitive's defining points from `was` to
  // `now` over dt (none when its type changed: speed 0).
  struct PointVelocities {
    std::array<Vec3, 3> v;
    int n = 0;
    // The largest along unit n; their full speed for a zero n (overlap).
    double toward(const Vec3& dir) const {
      double best = 0.0;
      for (int k = 0; k < n; ++k)
        best = std::max(best, dir.isZero(0.0) ? v[static_cast<std::size_t>(k)].norm()
                                              : v[static_cast<std::size_t>(k)].dot(dir));
      return best;
    }
  };
  static PointVelocities point_velocities(const Obstacle& was, const Obstacle& now, double dt) {
    PointVelocities out;
    if (was.index() != now.index()) return out;
    const auto point = [&](const Vec3& a, const Vec3& b) {
      out.v[static_cast<std::size_t>(out.n++)] = (b - a) / dt;
    };
    std::visit(
        [&](const auto& a) {
          using T = std::decay_t<decltype(a)>;
          const T& b = std::get<T>(now);
          if constexpr (std::is_same_v<T, Point>) {
            point(a.p, b.p);
          } else if constexpr (std::is_same_v<T, Segment>) {
            point(a.a, b.a);
            point(a.b, b.b);
          } else if constexpr (std::is_same_v<T, Triangle>) {
            point(a.a, b.a);
            point(a.b, b.b);
            point(a.c, b.c);
          } else if constexpr (std::is_same_v<T, Sphere>) {
            point(a.center, b.center);
          } else if constexpr (std::is_same_v<T, Capsule>) {
            point(a.axis.a, b.axis.a);
            point(a.axis.b, b.axis.b);
          } else if constexpr (std::is_same_v<T, Box> || std::is_same_v<T, MeshRef>) {
            // A person is never one.
          } else {
            static_assert(detail::always_false<T>,
                          "point_velocities: an obstacle type not handled");
          }
        },
        was);
    return out;
  }
  // When each person was last faster than v_h, or unseen.
  void note(int person, double t, bool faster, bool unseen) {
    if (person < 0) return;
    auto& s = seen_[person];
    if (faster) s.fast_t = t;
    if (unseen) s.unseen_t = t;
  }
  Reason reason(int person, double t, double window) const {
    const auto it = seen_.find(person);
    if (it == seen_.end()) return kWithin;
    if (t - it->second.fast_t <= window) return kFaster;
    if (t - it->second.unseen_t <= window) return kUnseen;
    return kWithin;
  }

  struct Seen {
    double fast_t = -std::numeric_limits<double>::infinity();
    double unseen_t = -std::numeric_limits<double>::infinity();
  };
  const Scenario& sc_;
  SsmParams params_;
  SsmMonitor monitor_;
  LinkEndVelocities velocities_;
  std::vector<PointVelocities> point_speeds_;  // per truth primitive, this cycle
  std::map<int, Seen> seen_;
  std::vector<std::uint8_t> too_old_;  // per synthetic person: data older than the history
  Result result_;
};

// The oracle of false stops (docs/ssm.md, "False stops"): SSM seeing the
// true people (the guide apart) with no latency and no sensor error (T_r one
// period + reaction_s, Z_d = 0, no reserve), at the held arm at rest: would
// it have let the arm move?
class StopOracle {
 public:
  StopOracle(const RobotModel& model, const Scenario& sc, const VecX& deceleration)
      : sc_(sc),
        params_(oracle_params(sc)),
        monitor_(model, params_, deceleration, static_cast<int>(max_truth_primitives(sc))) {}

  // After forward_kinematics() of the held reference.
  bool allows_motion(const RobotData& data, const PersonSource& people) {
    const std::span<const Obstacle> truth = people.truth();
    const std::span<const std::uint8_t> skip = people.guide_skip();
    if (truth.empty()) return true;
    if (!monitor_.measure(data, truth)) return false;
    const double reaction = sc_.generator.period_s + sc_.generator.ssm.reaction_s;
    for (const SsmPair& pair : monitor_.pairs()) {
      const auto j = static_cast<std::size_t>(pair.obstacle);
      if (j < skip.size() && skip[j] != 0) continue;
      if (protective_separation(params_, pair.separation, 0.0, reaction, 0.0).margin() < 0.0)
        return false;
    }
    return true;
  }

 private:
  static SsmParams oracle_params(const Scenario& sc) {
    SsmParams p = sc.generator.ssm;
    p.stop_delay_s = sc.arm.stop_delay_s();
    p.sensor_error_m = p.guard_margin_m = 0.0;
    return p;
  }
  const Scenario& sc_;
  SsmParams params_;
  SsmMonitor monitor_;
};

// The run's summary, cycle by cycle. Lists keep their first kMaxListed
// entries; the totals count all.
class SummaryBuilder {
 public:
  explicit SummaryBuilder(SimSummary& sum) : sum_(sum) {
    sum_.min_clearance_m = std::numeric_limits<double>::infinity();
    sum_.min_separation_m = std::numeric_limits<double>::infinity();
    sum_.min_static_clearance_m = std::numeric_limits<double>::infinity();
    sum_.true_min_separation_m = std::numeric_limits<double>::infinity();
    sum_.true_min_ssm_margin_m = std::numeric_limits<double>::infinity();
  }
  void compute_us(double us) { compute_.add(us); }
  // The truth of one cycle: the clearances and contacts, the field's
  // maximum. `clearance` leaves the guides out (their hand on the tool is
  // on purpose), `guide_clearance` is theirs alone.
  void cycle(const GeneratorOutput& g, double clearance, int nearest, double guide_clearance,
             double static_clearance, const PersonSource& people, const Vec3& force,
             bool arm_moving, bool measured_moving) {
    if (people.synthetic()) sum_.max_hand_force_n = std::max(sum_.max_hand_force_n, force.norm());
    if (people.holding_tool()) ++sum_.hand_on_tool_cycles;
    if (guide_clearance <= 0.0) ++sum_.guided_contact_cycles;
    if (clearance < sum_.min_clearance_m) sum_.min_clearance_person = nearest;
    sum_.min_clearance_m = std::min(sum_.min_clearance_m, clearance);
    if (clearance <= 0.0) ++sum_.contacts;
    if (clearance <= 0.0 && !arm_moving) ++sum_.contacts_standstill;
    if (clearance <= 0.0 && measured_moving) ++sum_.true_contacts_moving;
    if (g.field_valid && !g.field.bounded) sum_.max_df = std::max(sum_.max_df, g.df);
    sum_.min_static_clearance_m = std::min(sum_.min_static_clearance_m, static_clearance);
    if (static_clearance <= 0.0) ++sum_.static_contacts;
  }
  // SSM of one cycle as the controller saw it (the guides' pairs left out):
  // violations while moving and at standstill.
  void ssm(double separation, int person, const SsmResult& r, bool moving, double period) {
    if (separation < sum_.min_separation_m) {  // +inf: nobody
      sum_.min_separation_m = separation;
      sum_.min_separation_person = person;
    }
    const bool violated = r.valid && r.worst.margin() < 0.0;
    if (violated && moving) {
      sum_.ssm_violation_s += period;
      if (!in_violation_) ++sum_.ssm_violations;
    } else if (violated) {
      sum_.ssm_violation_standstill_s += period;
    }
    in_violation_ = violated && moving;
  }
  // A cycle the arm was held for people (a protective stop for stale data or
  // a person first seen inside S_p, or a controller's hold to standstill),
  // and whether the oracle would have let it move; an interval of them the
  // oracle would have let it move throughout is a false stop.
  void held(bool held, bool oracle_allows, double period) {
    if (held) {
      if (!in_hold_) {
        in_hold_ = true;
        hold_s_ = 0.0;
        hold_false_ = true;
      }
      hold_s_ += period;
      hold_false_ = hold_false_ && oracle_allows;
      return;
    }
    end_hold();
  }
  void end_hold() {
    if (in_hold_ && hold_false_) {
      ++sum_.false_stops;
      sum_.false_stop_s += hold_s_;
    }
    if (in_hold_) ++sum_.holds;
    in_hold_ = false;
  }
  // What SSM's speed rule cost, by the arm's link whose pair set it.
  void slowdown(const SsmResult& ssm, double speed_scale, double period) {
    if (!ssm.valid || ssm.worst_link < 0 ||
        ssm.worst_link >= static_cast<int>(sum_.ssm_slowdown_by_link_s.size()))
      return;
    sum_.ssm_slowdown_by_link_s[static_cast<std::size_t>(ssm.worst_link)].second +=
        (1.0 - std::clamp(speed_scale, 0.0, 1.0)) * period;
  }
  // Where the cycle's time went.
  void state_time(SupervisorState state, bool dwelling, bool held, double speed_scale,
                  double period) {
    switch (state) {
      case SupervisorState::kRunning:
        (dwelling ? sum_.dwelling_s : held ? sum_.held_s : sum_.moving_s) += period;
        if (!dwelling) {
          scale_sum_ += std::clamp(speed_scale, 0.0, 1.0);
          ++scale_cycles_;
        }
        break;
      case SupervisorState::kSuspended:
        sum_.suspended_s += period;
        break;
      case SupervisorState::kProtectiveStop:
        sum_.stopped_s += period;
        break;
      default:
        sum_.other_s += period;
    }
  }
  // SSM's truth of one cycle (TruthMonitor), while the measured arm moves.
  void truth(const TruthMonitor::Result& r, bool measured_moving, double period) {
    if (!r.valid || !measured_moving) {
      in_true_violation_ = false;
      return;
    }
    sum_.true_min_separation_m = std::min(sum_.true_min_separation_m, r.separation);
    if (r.margin < sum_.true_min_ssm_margin_m) {
      sum_.true_min_ssm_margin_m = r.margin;
      sum_.true_min_ssm_margin_person = r.person;
    }
    const bool violated = !(r.margin >= 0.0);
    if (violated) {
      sum_.true_ssm_violation_s += period;
      sum_.true_ssm_violation_by_reason_s[static_cast<std::size_t>(r.reason)] += period;
      if (!in_true_violation_) ++sum_.true_ssm_violations;
    }
    in_true_violation_ = violated;
  }
  void cycles_completed(int completed, double t) {
    if (completed <= completed_) return;
    completed_ = completed;
    if (sum_.cycle_times_s.size() < SimSummary::kMaxListed)
      sum_.cycle_times_s.push_back(t - cycle_start_);
    cycle_time_sum_ += t - cycle_start_;
    cycle_start_ = t;
  }
  void transition(const Transition& tr) {
    ++sum_.transitions_total;
    if (sum_.transitions.size() < SimSummary::kMaxListed) sum_.transitions.push_back(tr);
    if (tr.to == SupervisorState::kSuspended) {
      ++sum_.suspensions_total;
      suspension_listed_ = sum_.suspensions.size() < SimSummary::kMaxListed;
      if (suspension_listed_) sum_.suspensions.push_back({tr.t_s, -1.0});
    }
    if (tr.from == SupervisorState::kSuspended && suspension_listed_)
      sum_.suspensions.back().second = tr.t_s;
    if (tr.to == SupervisorState::kProtectiveStop) ++sum_.protective_stops;
    // The first time: a stop after the task is done and its recovery do not move it.
    if (tr.to == SupervisorState::kDone && sum_.done_at_s < 0.0) sum_.done_at_s = tr.t_s;
    if (tr.reason == TransitionReason::kStalled && sum_.stalls++ == 0) {
      sum_.goal_not_reached = tr.detail;
      sum_.goal_not_reached_at_s = tr.t_s;
    }
  }
  void finish(const Supervisor& supervisor, const PersonSource& people, double duration_s) {
    end_hold();
    sum_.dwell_lost_s = supervisor.dwell_lost_s();
    if (scale_cycles_ > 0) sum_.mean_speed_scale = scale_sum_ / static_cast<double>(scale_cycles_);
    sum_.identity_jumps = people.tracks().identity_jumps();
    sum_.missed_grabs = people.missed_grabs();
    sum_.lost_grips = people.lost_grips();
    sum_.cycles_completed = completed_;
    sum_.done = supervisor.state() == SupervisorState::kDone;
    sum_.duration_s = duration_s;
    if (completed_ > 0) sum_.cycle_time_mean_s = cycle_time_sum_ / completed_;
    sum_.controller = to_string(supervisor.params().controller);
    sum_.throughput_cycles_per_h = duration_s > 0.0 ? completed_ * 3600.0 / duration_s : 0.0;
    sum_.compute_median_us = compute_.percentile(0.5);
    sum_.compute_p99_us = compute_.percentile(0.99);
    sum_.compute_max_us = compute_.percentile(1.0);
  }

 private:
  SimSummary& sum_;
  TimeHistogram compute_;
  double cycle_start_ = 0.0, cycle_time_sum_ = 0.0;
  bool suspension_listed_ = false;             // the newest suspension is the list's last
  bool in_violation_ = false;                  // the last cycle violated S_p while moving
  bool in_true_violation_ = false;             // the same of the truth
  bool in_hold_ = false, hold_false_ = false;  // held(): the current interval
  double hold_s_ = 0.0;
  double scale_sum_ = 0.0;  // state_time(): the speed scale over RUNNING off a dwell
  long scale_cycles_ = 0;
  int completed_ = 0;
};

}  // namespace

// Everything a run holds, set up once; step() is one cycle of the loop the
// run_scenario of before was, in the same order (its logs are the same).
struct Simulation::Impl {
  Impl(std::shared_ptr<const RobotModel> robot, const Scenario& scenario, RunOptions run)
      : model_ptr(checked(std::move(robot), scenario)),
        model(*model_ptr),
        sc(scenario),
        options(std::move(run)),
        period(sc.generator.period_s),
        per_person(PersonSource::body_primitives(sc.body_parts)),
        // Room for everyone, and the ghosts of identity jumps beside them.
        person_primitives(2 * sc.max_people * per_person),
        gp(generator_params(sc, person_primitives, cloud)),
        supervisor(model, gp, sc.supervisor, sc.task),
        in(supervisor.make_input()),
        out(options.mesh_query_bounds ? supervisor.make_output(sc.statics.obstacles)
                                      : supervisor.make_output()),
        arm(model, sc.arm, period, sc.start_q),
        data(model),
        // SSM whatever the controller, with the braking limits the references keep.
        commanded_ssm(model, gp.ssm, supervisor.generator().acceleration_bounds(),
                      person_primitives),
        truth_ssm(model, sc, supervisor.generator().acceleration_bounds()),
        oracle(model, sc, supervisor.generator().acceleration_bounds()),
        people(sc, options.on_frame),
        summary(result.summary),
        total_steps(static_cast<long>(std::ceil(sc.duration_s / period))) {
    in.static_obstacles = sc.statics.obstacles;  // the cell does not move
    terms.reserve(static_cast<std::size_t>(person_primitives));
    tool = tool_state(arm.q(), arm.qd(), &tool_v);
    people.watch_before_start(period, tool);
    for (const WireLink& link : model.links())
      result.summary.ssm_slowdown_by_link_s.emplace_back(link.name, 0.0);
    if (options.keep_records) result.records.reserve(static_cast<std::size_t>(total_steps));
    over = total_steps <= 0;
  }

  static std::shared_ptr<const RobotModel> checked(std::shared_ptr<const RobotModel> robot,
                                                   const Scenario& sc) {
    if (robot == nullptr)
      throw std::invalid_argument("Simulation: no robot model (the scenario was not read)");
    if (robot->dof() != sc.start_q.size())
      throw std::invalid_argument("Simulation: the robot has " + std::to_string(robot->dof()) +
                                  " joints, the scenario's start_q " +
                                  std::to_string(sc.start_q.size()));
    return robot;
  }

  // The scenario's generator, sized for its people; the people as a sampled
  // surface: room for far more points than people of these radii give at
  // this spacing (a frame with more is refused).
  static GeneratorParams generator_params(const Scenario& sc, int person_primitives,
                                          PointCloud& cloud) {
    GeneratorParams gp = sc.generator;
    gp.max_obstacles = std::max(gp.max_obstacles, person_primitives);
    if (sc.surface_cloud_m > 0.0) {
      const double s = sc.surface_cloud_m;
      gp.max_cloud_points = std::max(
          gp.max_cloud_points, static_cast<int>(std::min(2e6, 90.0 * sc.max_people / (s * s))));
      cloud.reserve(static_cast<std::size_t>(gp.max_cloud_points));
    }
    return gp;
  }

  Vec3 tool_state(const VecX& q, const VecX& qd, Vec3* v) {
    forward_kinematics(model, data, q);
    compute_tool_jacobian(model, data);
    *v = data.tool_jacobian.topRows<3>() * qd;
    return tool_pose(model, data).translation();
  }

  bool step() {
    if (over) return false;
    const double t = static_cast<double>(k) * period;
    tool = tool_state(arm.q(), arm.qd(), &tool_v);
    // The person, what the camera delivers, and the hand on the tool.
    const PersonSource::View seen = people.step(t, tool, tool_v);
    const double us = control(t, seen);
    const Truth truth = measure_truth(t, seen);
    measure_commanded(t, seen);
    account(truth);
    record(t, seen, truth, us);
    if (options.progress && k % 2500 == 0)
      options.progress(static_cast<double>(k) / static_cast<double>(total_steps));
    ++k;
    over = k >= total_steps ||
           ((options.stop_when_done || sc.end_when_done) && state == SupervisorState::kDone);
    return true;
  }

  // The supervisor's cycle, timed (us); the arm follows its reference.
  double control(double t, const PersonSource::View& seen) {
    in.t_s = t;
    in.has_measured = true;
    in.measured_q = arm.q();
    in.measured_qd = arm.qd();
    in.obstacles = seen.obstacles;
    in.obstacle_info = seen.info;
    in.cloud = nullptr;
    if (sc.surface_cloud_m > 0.0 && !seen.obstacles.empty()) {
      cloud.clear();
      sample_surfaces(seen.obstacles, sc.surface_cloud_m, cloud);
      in.obstacles = {};
      in.obstacle_info = {};
      in.cloud = &cloud;
    }
    in.obstacles_age_s = seen.age;
    in.person_primitives = per_person;  // the tracks' obstacles: each person's DF
    // A path controller's field only where it may raise the run's maximum.
    in.field_exact_above = options.field_only_for_max_df ? result.summary.max_df
                                                         : -std::numeric_limits<double>::infinity();
    in.h_ext.head<3>() = seen.force;
    in.h_ext.tail<3>().setZero();
    const auto t0 = std::chrono::steady_clock::now();
    state = supervisor.update(in, out);
    const double us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    summary.compute_us(us);
    const GeneratorOutput& g = out.generator;
    if (out.reference_valid) {
      if (!check_limits(model, g.q, g.qd, g.qdd, 1e-9).ok()) ++result.summary.limit_violations;
      arm.step(g.q);
    } else {
      arm.step(arm.q());
    }
    return us;
  }

  // The truth of one cycle: the arm where it is against the people where
  // they are, the guides apart (their hand on the tool is on purpose).
  struct Truth {
    double clearance, guided, static_clearance;
    int nearest;
    bool commanded_moving, measured_moving;
    const TruthMonitor::Result* ssm;
  };
  Truth measure_truth(double t, const PersonSource::View& seen) {
    Truth tr{};
    forward_kinematics(model, data, arm.q());
    const std::span<const std::uint8_t> guide_skip = people.guide_skip();
    not_guides.resize(guide_skip.size());
    for (std::size_t j = 0; j < guide_skip.size(); ++j) not_guides[j] = guide_skip[j] == 0 ? 1 : 0;
    int nearest_obstacle = -1;
    tr.clearance = person_clearance(model, data, people.truth(), &nearest_obstacle, guide_skip);
    tr.guided = people.guides().empty()
                    ? std::numeric_limits<double>::infinity()
                    : guide_clearance(model, data, people.truth(), nullptr, not_guides);
    tr.nearest = nearest_obstacle < 0 ? -1 : people.truth_person(nearest_obstacle);
    tr.static_clearance = cell_clearance(model, data, sc.statics.obstacles);
    // Moving: commanded to, or still coasting (a person may walk into a stopped arm).
    const GeneratorOutput& g = out.generator;
    const double still = sc.supervisor.standstill_speed;
    tr.commanded_moving = out.reference_valid && g.qd.cwiseAbs().maxCoeff() > still;
    // The measured arm moves until its own stop is over: its stop delay after
    // its reference came to rest (what is left of the lag's tail is not
    // motion; a person may walk into a stopped arm).
    if (tr.commanded_moving) last_commanded_moving_t = t;
    const bool coasting = arm.qd().cwiseAbs().maxCoeff() > still;
    tr.measured_moving = coasting && t - last_commanded_moving_t <= sc.arm.stop_delay_s() + period;
    summary.cycle(g, tr.clearance, tr.nearest, tr.guided, tr.static_clearance, people, seen.force,
                  tr.commanded_moving || coasting, tr.measured_moving);
    compute_link_jacobians(model, data);
    tr.ssm = &truth_ssm.evaluate(data, arm.qd(), people, t);
    summary.truth(*tr.ssm, tr.measured_moving, period);
    return tr;
  }

  // SSM of the commanded motion (the reference and its velocity) against the
  // people as the tracker delivered them, each one's T_r counted from their
  // own capture, C their own, the guides left out; the robot's lag behind
  // its reference is its part of T_s (ssm.stop_delay_s). docs/ssm.md.
  void measure_commanded(double t, const PersonSource::View& seen) {
    commanded = SsmResult{};
    if (!out.reference_valid || seen.obstacles.empty() || !std::isfinite(seen.age)) return;
    const GeneratorOutput& g = out.generator;
    forward_kinematics(model, data, g.q);
    compute_link_jacobians(model, data);
    if (!commanded_ssm.measure(data, seen.obstacles)) return;
    terms.clear();
    for (std::size_t j = 0; j < seen.obstacles.size(); ++j)
      terms.push_back({people.tracked_age(static_cast<int>(j), t) + period + gp.ssm.reaction_s,
                       seen.info[j].intrusion_m, seen.info[j].on_tool});
    commanded_ssm.evaluate(data, g.qd, terms, commanded);
  }

  // The cycle in the summary: SSM as the controller saw it, the holds and
  // the oracle's view of them, where the time went, what SSM's rule cost.
  void account(const Truth& tr) {
    // Moving: the controller still commands motion (the arm's own stop after
    // a stop command is the robot's part of T_s, ssm.stop_delay_s).
    ssm_person = commanded.valid ? people.tracked_person(commanded.worst_obstacle) : -1;
    summary.ssm(commanded.min_separation, ssm_person, commanded, tr.commanded_moving, period);
    // Held for people: stopped for them, or a controller's hold at rest short
    // of its waypoint; would the oracle have let the arm move?
    const bool hold = state == SupervisorState::kRunning && !out.dwelling &&
                      out.speed_scale <= 0.0 && !tr.commanded_moving;
    const bool held = (state == SupervisorState::kProtectiveStop && stopped_for_people) || hold;
    bool allows = false;
    if (held && out.reference_valid) {
      forward_kinematics(model, data, out.generator.q);
      allows = oracle.allows_motion(data, people);
    }
    summary.held(held, allows, period);
    summary.state_time(state, out.dwelling, hold, out.speed_scale, period);
    if (state == SupervisorState::kRunning && !out.dwelling)
      summary.slowdown(commanded, out.speed_scale, period);
  }

  // The record, the caller's view, the task's cycles and the transitions.
  void record(double t, const PersonSource::View& seen, const Truth& tr, double us) {
    const GeneratorOutput& g = out.generator;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    last = CycleRecord{t,
                       state,
                       out.gamma,
                       out.cycle,
                       out.waypoint,
                       arm.q(),
                       arm.qd(),
                       g.q,
                       tool,
                       tool_v.norm(),
                       g.sdf,
                       g.ddf,
                       g.df,
                       std::min(tr.clearance, tr.guided),
                       g.min_clearance,
                       seen.age,
                       tr.static_clearance,
                       seen.force,
                       commanded.min_separation,
                       commanded.valid ? commanded.worst.required : nan,
                       commanded.valid ? commanded.worst.margin() : nan,
                       out.speed_scale,
                       tr.nearest,
                       ssm_person,
                       tr.ssm->separation,
                       tr.ssm->required,
                       tr.ssm->margin,
                       us};
    if (options.keep_records) result.records.push_back(last);
    if (options.on_cycle)
      options.on_cycle(CycleView{last, seen.obstacles, people.truth(), out,
                                 sc.task.waypoints[static_cast<std::size_t>(out.waypoint)].pose,
                                 commanded});
    summary.cycles_completed(out.cycles_completed, t);
    Transition transition;
    while (supervisor.pop_transition(transition)) {
      if (transition.to == SupervisorState::kProtectiveStop)
        stopped_for_people = transition.reason == TransitionReason::kStaleObstacles ||
                             transition.reason == TransitionReason::kFirstSeenInside;
      summary.transition(transition);
    }
  }

  SimResult finish() {
    if (!finished) {
      over = finished = true;
      if (options.progress) options.progress(1.0);
      summary.finish(supervisor, people, static_cast<double>(k) * period);
    }
    return std::move(result);
  }

  std::shared_ptr<const RobotModel> model_ptr;
  const RobotModel& model;
  const Scenario sc;  // a copy: the run's, whatever becomes of the caller's
  const RunOptions options;
  const double period;
  const int per_person, person_primitives;
  PointCloud cloud;  // before gp: generator_params() reserves it
  const GeneratorParams gp;
  Supervisor supervisor;
  SupervisorInput in;
  SupervisorOutput out;
  SimulatedArm arm;
  RobotData data;
  SsmMonitor commanded_ssm;
  SsmResult commanded;
  std::vector<SsmObstacleTerms> terms;  // T_r, C and the guide's exemption of each tracked obstacle
  TruthMonitor truth_ssm;
  StopOracle oracle;
  PersonSource people;
  LeastClearance person_clearance, guide_clearance, cell_clearance;
  std::vector<std::uint8_t> not_guides;  // the complement of people.guide_skip()
  SimResult result;
  SummaryBuilder summary;
  const long total_steps;
  long k = 0;
  bool over = false, finished = false;
  bool stopped_for_people = false;  // the current protective stop's reason is a person's
  double last_commanded_moving_t = -std::numeric_limits<double>::infinity();
  SupervisorState state = SupervisorState::kStarting;
  int ssm_person = -1;
  Vec3 tool = Vec3::Zero(), tool_v = Vec3::Zero();
  CycleRecord last{};
};

Simulation::Simulation(std::shared_ptr<const RobotModel> model, const Scenario& scenario,
                       RunOptions options)
    : impl_(std::make_unique<Impl>(std::move(model), scenario, std::move(options))) {}
Simulation::Simulation(const Scenario& scenario, RunOptions options)
    : Simulation(scenario.model, scenario, std::move(options)) {}
Simulation::~Simulation() = default;
bool Simulation::step() { return impl_->step(); }
bool Simulation::finished() const noexcept { return impl_->over; }
double Simulation::t_s() const noexcept { return static_cast<double>(impl_->k) * impl_->period; }
long Simulation::steps() const noexcept { return impl_->k; }
const CycleRecord& Simulation::last() const {
  if (impl_->k == 0) throw std::logic_error("Simulation::last: no step yet");
  return impl_->last;
}
const Scenario& Simulation::scenario() const noexcept { return impl_->sc; }
const RobotModel& Simulation::model() const noexcept { return impl_->model; }
const Supervisor& Simulation::supervisor() const noexcept { return impl_->supervisor; }
const SimulatedArm& Simulation::arm() const noexcept { return impl_->arm; }
const PeopleTracks& Simulation::tracks() const noexcept { return impl_->people.tracks(); }
std::span<const Obstacle> Simulation::people() const { return impl_->people.truth(); }
const SsmResult& Simulation::commanded_ssm() const noexcept { return impl_->commanded; }
SimResult Simulation::finish() { return impl_->finish(); }

std::vector<TrackerFrame> people_frames(const Scenario& sc) {
  std::vector<TrackerFrame> frames;
  if (sc.people.empty()) return frames;
  const std::function<void(const TrackerFrame&)> record = [&](const TrackerFrame& f) {
    frames.push_back(f);
  };
  // The people and their trackers alone, the tool where the arm starts (a
  // scenario's reader makes synthetic people or a replay, never both).
  PersonSource people(sc, record);
  RobotData data(*sc.model);
  forward_kinematics(*sc.model, data, sc.start_q);
  const Vec3 tool = tool_pose(*sc.model, data).translation();
  const double period = sc.generator.period_s;
  people.watch_before_start(period, tool);
  const auto steps = static_cast<long>(std::ceil(sc.duration_s / period));
  for (long k = 0; k < steps; ++k) people.step(static_cast<double>(k) * period, tool, Vec3::Zero());
  std::stable_sort(frames.begin(), frames.end(),
                   [](const TrackerFrame& a, const TrackerFrame& b) { return a.t_s < b.t_s; });
  return frames;
}

SimResult run_scenario(const Scenario& sc, const RunOptions& options) {
  Simulation sim(sc, options);
  while (sim.step()) {
  }
  return sim.finish();
}

LogWriter::LogWriter(const std::string& path, const RobotModel& model)
    : path_(path), dof_(model.dof()), file_(std::fopen(path.c_str(), "w")) {
  if (file_ == nullptr) throw std::runtime_error(path + ": cannot write");
  std::fprintf(file_, "t,state,gamma,cycle,waypoint");
  for (const char* what : {"q", "qd", "q_ref"})
    for (int k = 1; k <= dof_; ++k) std::fprintf(file_, ",%s%d", what, k);
  std::fprintf(file_,
               ",tool_x,tool_y,tool_z,tool_speed,sdf,ddf,df,clearance,tracked_clearance,"
               "person_age,force_x,force_y,force_z,static_clearance,separation,ssm_required,"
               "ssm_margin,speed_scale,nearest_person,ssm_person,true_separation,"
               "true_ssm_required,true_ssm_margin\n");
}

LogWriter::~LogWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

void LogWriter::write(const CycleRecord& r) {
  std::fprintf(file_, "%.3f,%s,%.6g,%d,%d", r.t, to_string(r.state), r.gamma, r.cycle + 1,
               r.waypoint + 1);
  for (const VecX* v : {&r.q, &r.qd, &r.q_ref})
    for (int k = 0; k < dof_; ++k) std::fprintf(file_, ",%.9g", (*v)[k]);
  std::fprintf(file_,
               ",%.6f,%.6f,%.6f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%."
               "6g,%.6g,%d,%d,%.6g,%.6g,%.6g\n",
               r.tool.x(), r.tool.y(), r.tool.z(), r.tool_speed, r.sdf, r.ddf, r.df, r.clearance,
               r.tracked_clearance, r.person_age_s, r.force.x(), r.force.y(), r.force.z(),
               r.static_clearance, r.separation, r.ssm_required, r.ssm_margin, r.speed_scale,
               r.nearest_person, r.ssm_person, r.true_separation, r.true_ssm_required,
               r.true_ssm_margin);
  ++rows_;
}

void LogWriter::close() {
  std::FILE* f = file_;
  file_ = nullptr;
  if (f == nullptr) return;
  const bool failed = std::ferror(f) != 0;
  if (std::fclose(f) != 0 || failed) throw std::runtime_error(path_ + ": write failed");
}

void write_log_csv(const std::string& path, const RobotModel& model, const SimResult& result) {
  LogWriter log(path, model);
  for (const CycleRecord& r : result.records) log.write(r);
  log.close();
}

Scenario with_controller(Scenario sc, const std::string& name, const std::string& key) {
  if (name.empty()) return sc;
  if (!controller_from_string(name, sc.supervisor.controller))
    throw Error(key, "expected " + controller_name_list() + ", got " + io::excerpt(name));
  if (const std::string problem = controller_task_problem(sc.supervisor.controller, sc.task);
      !problem.empty())
    throw Error(key, problem);
  return sc;
}

std::array<std::pair<const char*, double>, kStateCount> state_seconds(const SimSummary& s) {
  return {{{"moving", s.moving_s},
           {"dwelling", s.dwelling_s},
           {"held", s.held_s},
           {"suspended", s.suspended_s},
           {"protective_stop", s.stopped_s},
           {"other", s.other_s}}};
}

void add_cycle_time_loss(const Scenario& sc, SimSummary& summary) {
  if (sc.people.empty() && sc.replay.empty()) return;
  Scenario empty = sc;
  empty.people.clear();
  empty.replay.clear();
  RunOptions quiet;
  quiet.keep_records = false;
  const SimResult base = run_scenario(empty, quiet);
  if (summary.cycles_completed > 0 && base.summary.cycles_completed > 0)
    summary.cycle_time_loss_s = summary.cycle_time_mean_s - base.summary.cycle_time_mean_s;
}

nlohmann::json summary_json(const RobotModel& model, const Scenario& sc, const SimResult& result) {
  const SimSummary& s = result.summary;
  using nlohmann::json;
  json limits = json::array();
  for (const Joint& j : model.joints())
    limits.push_back({{"name", j.name},
                      {"lower", j.limits.lower},
                      {"upper", j.limits.upper},
                      {"velocity", j.limits.velocity}});
  const auto finite_or_null = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  json suspensions = json::array();
  for (const auto& [a, b] : s.suspensions)
    suspensions.push_back({a, b >= 0.0 ? json(b) : json(nullptr)});
  json transitions = json::array();
  for (const Transition& t : s.transitions)
    transitions.push_back({{"t_s", t.t_s},
                           {"from", to_string(t.from)},
                           {"to", to_string(t.to)},
                           {"reason", to_string(t.reason)},
                           {"detail", t.detail},
                           {"df", t.df},
                           {"cycle", t.cycle + 1},
                           {"waypoint", t.waypoint + 1}});
  json doc = {
      {"scenario", sc.name},
      {"file", sc.file},
      {"duration_s", s.duration_s},
      {"task_done", s.done},
      {"task_done_at_s", s.done ? json(s.done_at_s) : json(nullptr)},
      {"cycles_completed", s.cycles_completed},
      {"cycle_times_s", s.cycle_times_s},
      {"cycle_time_mean_s", s.cycle_time_mean_s},
      {"suspensions", suspensions},
      {"suspensions_total", s.suspensions_total},
      {"max_df", s.max_df},
      {"df_sup", sc.supervisor.df_sup},
      {"df_inf", sc.supervisor.df_inf},
      {"min_clearance_m", finite_or_null(s.min_clearance_m)},
      {"min_clearance_person", s.min_clearance_person},
      {"people", sc.people.size()},
      {"contacts", s.contacts},
      {"contacts_standstill", s.contacts_standstill},
      {"static_obstacles", sc.statics.names},
      {"min_static_clearance_m", finite_or_null(s.min_static_clearance_m)},
      {"static_contacts", s.static_contacts},
      {"guided_contact_cycles", s.guided_contact_cycles},
      {"hand_on_tool_cycles", s.hand_on_tool_cycles},
      {"max_hand_force_n", s.max_hand_force_n},
      {"missed_grabs", s.missed_grabs},
      {"lost_grips", s.lost_grips},
      {"limit_violations", s.limit_violations},
      {"protective_stops", s.protective_stops},
      {"stalls", s.stalls},
      {"goal_not_reached",
       s.stalls > 0 ? json{{"t_s", s.goal_not_reached_at_s}, {"detail", s.goal_not_reached}}
                    : json(nullptr)},
      {"compute_us",
       {{"median", s.compute_median_us}, {"p99", s.compute_p99_us}, {"max", s.compute_max_us}}},
      {"transitions", transitions},
      {"transitions_total", s.transitions_total},
      {"controller", s.controller},
      {"min_separation_m", finite_or_null(s.min_separation_m)},
      {"min_separation_person", s.min_separation_person},
      {"ssm_violation_s", s.ssm_violation_s},
      {"ssm_violations", s.ssm_violations},
      {"ssm_violation_standstill_s", s.ssm_violation_standstill_s},
      {"true_min_separation_m", finite_or_null(s.true_min_separation_m)},
      {"true_min_ssm_margin_m", finite_or_null(s.true_min_ssm_margin_m)},
      {"true_min_ssm_margin_person", s.true_min_ssm_margin_person},
      {"true_ssm_violation_s", s.true_ssm_violation_s},
      {"true_ssm_violations", s.true_ssm_violations},
      {"true_ssm_violation_by_reason_s",
       {{"faster_than_v_h", s.true_ssm_violation_by_reason_s[0]},
        {"unseen", s.true_ssm_violation_by_reason_s[1]},
        {"within_assumptions", s.true_ssm_violation_by_reason_s[2]}}},
      {"true_contacts_moving", s.true_contacts_moving},
      {"identity_jumps", s.identity_jumps},
      {"holds", s.holds},
      {"false_stops", s.false_stops},
      {"false_stop_s", s.false_stop_s},
      {"dwell_lost_s", s.dwell_lost_s},
      {"mean_speed_scale", finite_or_null(s.mean_speed_scale)},
      {"body", to_string(sc.body_parts)},
      {"warnings", sc.warnings},
      {"throughput_cycles_per_h", s.throughput_cycles_per_h},
      {"cycle_time_loss_s", finite_or_null(s.cycle_time_loss_s)},
      {"joint_limits", limits}};
  for (const auto& [name, seconds] : state_seconds(s)) doc["state_s"][name] = seconds;
  doc["ssm_slowdown_by_link_s"] = nlohmann::json::object();
  for (const auto& [link, seconds] : s.ssm_slowdown_by_link_s)
    doc["ssm_slowdown_by_link_s"][link] = seconds;
  return doc;
}

void write_summary_json(const std::string& path, const RobotModel& model, const Scenario& sc,
                        const SimResult& result) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write");
  out << summary_json(model, sc, result).dump(2) << "\n";
}

}  // namespace dangerfield::sim
