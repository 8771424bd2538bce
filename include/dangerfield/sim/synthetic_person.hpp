// A synthetic person for the simulator: walks along waypoints with a gait
// (leg and arm swing, body sway), stops, reaches with either arm, grabs the
// tool and guides it, lets go and leaves, following a timeline. A tracker model
// turns the true skeleton into what a camera delivers: frames at a rate, late,
// noisy, sometimes missing, sometimes with low-confidence joints; all seeded.
#pragma once

#include <deque>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "dangerfield/person.hpp"

namespace dangerfield::sim {

/// One timeline event, started at `at_s`.
struct PersonAction {
  enum class Kind {
    kWalkTo,    ///< Walk to `point` (x, y on the floor) at `speed`, then stand facing `face_deg`.
    kReach,     ///< Move the `arm` hand to `point` (x, y, z) over `duration_s`, and hold it there.
    kLowerArm,  ///< Bring the `arm` back to its rest pose over `duration_s`.
    kGuide,     ///< Grab the tool with the `arm` hand, move it to `point` over `duration_s`, hold.
    kRelease,   ///< Let go of the tool (the arm goes back to rest over `duration_s`).
  };
  double at_s = 0.0;
  Kind kind = Kind::kWalkTo;
  Vec3 point = Vec3::Zero();
  double speed = 1.2;              ///< Walking speed (m/s).
  std::optional<double> face_deg;  ///< Heading at the end of a walk (deg from +x); default: keep.
  bool right_arm = true;
  double duration_s = 1.0;
};

struct PersonParams {
  Vec3 start = Vec3(3.0, 0.0, 0.0);  ///< Floor position (z ignored).
  double heading_deg = 180.0;        ///< Facing direction, from +x towards +y.
  double height = 1.75;              ///< Standing height (m); the body scales with it.
  /// The floor's height in the base frame (m): 0 for a robot on the floor,
  /// minus the bench's height for one on a bench. The body stands on it;
  /// reach and guide points are base-frame points as they are.
  double floor_z = 0.0;
  std::vector<PersonAction> timeline;  ///< Sorted by at_s.
};

/// Tracker realism. Defaults: a perfect tracker at 30 Hz without latency.
struct TrackerParams {
  double rate_hz = 30.0;
  double latency_s = 0.0;       ///< Capture to delivery.
  double noise_m = 0.0;         ///< Standard deviation of each coordinate.
  double dropout = 0.0;         ///< Probability that a frame is lost.
  double low_confidence = 0.0;  ///< Probability that a joint of a frame has confidence 0.2.
  /// Periods of loss (the person occluded, the tracker lost): they start at
  /// random (a Poisson process of this rate, per minute) and last loss_s;
  /// every frame captured in one is lost.
  double loss_per_min = 0.0;
  double loss_s = 0.5;
  /// The joints the camera reports (nite15 or azure_kinect32): the frames'
  /// layout, and so which joints make the primitives (the Azure Kinect's
  /// forearm ends at the wrist, short of the hand).
  SkeletonLayout layout = SkeletonLayout::nite15();
};

/// The synthetic body (a NiTE-15 skeleton) as a tracker of `layout` reports
/// it: the same body, its joints named and placed as that layout's
/// (azure_kinect32: the wrist 0.07 m x height/1.75 before the hand along the
/// forearm, the hand tip as far past it, clavicles, spine, feet and face from
/// the body's frame). Throws Error for another layout. Not real-time safe.
Skeleton tracked_joints(const Skeleton& body, const SkeletonLayout& layout);

/// The true person: a NiTE-15 skeleton at any time (evaluated forward in time).
class SyntheticPerson {
 public:
  explicit SyntheticPerson(PersonParams params);

  /// Advances to time t (>= the last t) and returns the true skeleton.
  /// `tool` is the robot's tool position, used when a hand grabs it.
  const Skeleton& update(double t, const Vec3& tool);
  /// A hand holds the tool closer than this (m) when its grab ends, or the
  /// tool is out of the person's reach and the guide action does nothing.
  static constexpr double kGripDistance = 0.05;
  /// A held tool further than this (m) from the hand slips out of it.
  static constexpr double kLoseGrip = 0.20;

  /// Where the guiding hand is (within the person's reach), while it holds
  /// the tool: the simulator's hand force pulls the tool toward it.
  const std::optional<Vec3>& guide_anchor() const noexcept { return anchor_; }
  /// A hand holds the tool (and pulls it: guide_anchor()).
  bool holding_tool() const noexcept { return anchor_.has_value(); }
  /// A hand is on the tool on purpose: while it grabs or holds it, and
  /// during the release that follows (a grab out of reach ends at once).
  bool touching_tool() const noexcept { return guiding_arm_ >= 0 || t_ < released_until_; }
  /// Guide actions whose tool was out of reach, and grips lost.
  int missed_grabs() const noexcept { return missed_grabs_; }
  int lost_grips() const noexcept { return lost_grips_; }
  static const SkeletonLayout& layout();

 private:
  struct Arm {
    enum class Mode { kRest, kMoving, kHolding } mode = Mode::kRest;
    Vec3 from = Vec3::Zero(), to = Vec3::Zero();  // hand targets (world)
    double t0 = 0.0, duration = 1.0;
    bool to_rest = false;
  };
  void start(const PersonAction& a, double t, const Vec3& tool);
  Vec3 rest_hand(bool right) const;
  Vec3 shoulder(bool right) const;

  PersonParams params_;
  std::size_t next_ = 0;
  double t_ = 0.0;
  Vec3 position_;
  double heading_;
  std::optional<Vec3> walk_target_;
  double walk_speed_ = 1.2;
  std::optional<double> face_after_;
  double phase_ = 0.0;  // gait phase (rad)
  double gait_amplitude_ = 0.0;
  Arm arms_[2];           // 0 left, 1 right
  int guiding_arm_ = -1;  // grabbing (until guide_t0_), then holding the tool
  int missed_grabs_ = 0, lost_grips_ = 0;
  Vec3 guide_from_ = Vec3::Zero(), guide_to_ = Vec3::Zero();
  double guide_t0_ = 0.0, guide_duration_ = 1.0;
  std::optional<Vec3> anchor_;
  double released_until_ = -1e300;
  Skeleton skeleton_;
};

/// What the camera delivers from the true skeleton.
class Tracker {
 public:
  Tracker(TrackerParams params, std::uint64_t seed);
  /// Feeds the true skeleton at time t; returns the newest frame delivered by
  /// time t, if any (its t_s is the capture time).
  const Skeleton* update(double t, const Skeleton& truth);

 private:
  bool lost(double capture_t);  // in a period of loss
  TrackerParams params_;
  bool same_layout_;  // the body's (NiTE-15): frames copied as they are
  std::mt19937_64 rng_;
  std::mt19937_64 loss_rng_;  // its own stream: without losses the frames are as before
  double loss_from_ = 0.0, loss_to_ = -1.0;  // the current or next period of loss
  bool started_ = false;
  double next_capture_ = 0.0;  // from the first update's time
  long frame_ = 0;
  std::deque<Skeleton> in_flight_;
  std::optional<Skeleton> delivered_;
};

}  // namespace dangerfield::sim
