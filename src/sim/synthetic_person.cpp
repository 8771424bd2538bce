#include "dangerfield/sim/synthetic_person.hpp"

#include <algorithm>
#include <cmath>

#include "dangerfield/error.hpp"

namespace dangerfield::sim {
namespace {

// A joint's index in the body's layout (NiTE-15) and in the Azure Kinect's, at compile time.
consteval std::size_t nite(std::string_view joint) { return joint_index(kNite15Joints, joint); }
consteval std::size_t azure(std::string_view joint) {
  return joint_index(kAzureKinect32Joints, joint);
}

constexpr double kStride = 1.4;    // m per gait cycle
constexpr double kTurnRate = 4.0;  // rad/s
constexpr double kGaitRamp = 3.0;  // 1/s: gait amplitude in and out
constexpr double kGrabTime = 0.5;  // s: hand to the tool before guiding

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// Elbow of a two-link arm (upper a, fore b) from shoulder s to hand h, bent
// downwards and outwards; the hand is pulled in to the arm's reach.
void arm_ik(const Vec3& s, Vec3* h, double a, double b, const Vec3& outward, Vec3* elbow) {
  Vec3 d = *h - s;
  double len = d.norm();
  const double reach = 0.999 * (a + b);
  if (len > reach) {
    *h = s + d * (reach / len);
    d = *h - s;
    len = reach;
  }
  if (len < 1e-6) {
    *elbow = s - Vec3(0, 0, a);
    return;
  }
  const Vec3 u = d / len;
  const double x = (a * a - b * b + len * len) / (2.0 * len);
  const double r = std::sqrt(std::max(0.0, a * a - x * x));
  Vec3 w = (Vec3(0, 0, -1) + 0.3 * outward);
  w -= w.dot(u) * u;
  if (w.norm() < 1e-9) w = outward - outward.dot(u) * u;
  *elbow = s + x * u + r * w.normalized();
}

}  // namespace

const SkeletonLayout& SyntheticPerson::layout() {
  static const SkeletonLayout l = SkeletonLayout::nite15();
  return l;
}

SyntheticPerson::SyntheticPerson(PersonParams params)
    : params_(std::move(params)),
      position_(params_.start.x(), params_.start.y(), params_.floor_z),
      heading_(params_.heading_deg * M_PI / 180.0),
      skeleton_(Skeleton::for_layout(layout())) {
  std::stable_sort(params_.timeline.begin(), params_.timeline.end(),
                   [](const PersonAction& a, const PersonAction& b) { return a.at_s < b.at_s; });
}

Vec3 SyntheticPerson::shoulder(bool right) const {
  const double k = params_.height / 1.75;
  const Vec3 left(-std::sin(heading_), std::cos(heading_), 0.0);
  const double sway = 0.02 * k * gait_amplitude_ * std::sin(phase_);
  return position_ + Vec3(0, 0, 1.45 * k) + ((right ? -0.2 : 0.2) * k + sway) * left;
}

Vec3 SyntheticPerson::rest_hand(bool right) const {
  const double k = params_.height / 1.75;
  const Vec3 fwd(std::cos(heading_), std::sin(heading_), 0.0);
  // Arm swing, opposite to the leg on the same side.
  const double swing = (right ? 1.0 : -1.0) * 0.22 * k * gait_amplitude_ * std::sin(phase_);
  return shoulder(right) + Vec3(0, 0, -0.56 * k) + (0.06 * k + swing) * fwd;
}

void SyntheticPerson::start(const PersonAction& a, double t, const Vec3& tool) {
  const int side = a.right_arm ? 1 : 0;
  Arm& arm = arms_[side];
  const Vec3 hand = skeleton_.position[a.right_arm ? nite("right_hand") : nite("left_hand")];
  switch (a.kind) {
    case PersonAction::Kind::kWalkTo:
      walk_target_ = Vec3(a.point.x(), a.point.y(), params_.floor_z);
      walk_speed_ = a.speed;
      face_after_ = a.face_deg;
      break;
    case PersonAction::Kind::kReach:
      arm = {Arm::Mode::kMoving, hand, a.point, t, a.duration_s, false};
      break;
    case PersonAction::Kind::kLowerArm:
    case PersonAction::Kind::kRelease:
      if (a.kind == PersonAction::Kind::kRelease) {
        if (anchor_) released_until_ = t + a.duration_s;
        anchor_.reset();
        guiding_arm_ = -1;
      }
      arm = {Arm::Mode::kMoving, hand, hand, t, a.duration_s, true};
      break;
    case PersonAction::Kind::kGuide:
      arm = {Arm::Mode::kMoving, hand, tool, t, kGrabTime, false};
      guiding_arm_ = side;
      guide_from_ = tool;
      guide_to_ = a.point;
      guide_t0_ = t + kGrabTime;
      guide_duration_ = a.duration_s;
      anchor_.reset();
      break;
  }
}

const Skeleton& SyntheticPerson::update(double t, const Vec3& tool) {
  const double dt = std::max(0.0, t - t_);
  t_ = t;
  while (next_ < params_.timeline.size() && params_.timeline[next_].at_s <= t)
    start(params_.timeline[next_++], t, tool);

  // Walking: turn towards the target, step at the walking speed.
  bool walking = false;
  if (walk_target_) {
    const Vec3 d = *walk_target_ - position_;
    const double dist = d.head<2>().norm();
    if (dist <= walk_speed_ * dt || dist < 1e-6) {
      position_ = *walk_target_;
      walk_target_.reset();
    } else {
      walking = true;
      const double want = std::atan2(d.y(), d.x());
      heading_ += std::clamp(wrap(want - heading_), -kTurnRate * dt, kTurnRate * dt);
      const double step = walk_speed_ * dt;
      position_ += Vec3(d.x(), d.y(), 0.0) * (step / dist);
      phase_ += 2.0 * M_PI * step / kStride;
    }
  }
  if (!walking && face_after_) {
    const double want = *face_after_ * M_PI / 180.0;
    heading_ += std::clamp(wrap(want - heading_), -kTurnRate * dt, kTurnRate * dt);
  }
  gait_amplitude_ = std::clamp(gait_amplitude_ + (walking ? 1.0 : -1.0) * kGaitRamp * dt, 0.0, 1.0);

  // Grabbing: the hand follows the tool; guiding: the hand carries it from
  // where it was gripped to the goal.
  std::optional<Vec3> want;
  if (guiding_arm_ >= 0 && t < guide_t0_) arms_[guiding_arm_].to = tool;
  if (guiding_arm_ >= 0 && t >= guide_t0_) {
    if (!anchor_) guide_from_ = tool;  // the grip starts where the tool is
    want = guide_from_ + smoothstep((t - guide_t0_) / guide_duration_) * (guide_to_ - guide_from_);
  }

  const double k = params_.height / 1.75;
  const Vec3 fwd(std::cos(heading_), std::sin(heading_), 0.0);
  const Vec3 left(-fwd.y(), fwd.x(), 0.0);
  const auto set = [&](std::size_t i, const Vec3& p) {
    skeleton_.position[i] = p;
    skeleton_.confidence[i] = 1.0;
  };
  const double sway = 0.02 * k * gait_amplitude_ * std::sin(phase_);
  const Vec3 up = position_ + sway * left;
  set(nite("head"), up + Vec3(0, 0, 1.65 * k));
  set(nite("neck"), up + Vec3(0, 0, 1.50 * k));
  set(nite("torso"), up + Vec3(0, 0, 1.20 * k));
  for (int side = 0; side < 2; ++side) {
    const bool right = side == 1;
    const double lat = right ? -1.0 : 1.0;
    // Legs: the feet swing along the walking direction, in antiphase.
    const double leg = lat * 0.25 * k * gait_amplitude_ * std::sin(phase_);
    const Vec3 hip = position_ + Vec3(0, 0, 0.93 * k) + lat * 0.1 * k * left;
    set(right ? nite("right_hip") : nite("left_hip"), hip);
    set(right ? nite("right_knee") : nite("left_knee"),
        position_ + Vec3(0, 0, 0.5 * k) + lat * 0.1 * k * left + (0.5 * leg + 0.03 * k) * fwd);
    set(right ? nite("right_foot") : nite("left_foot"),
        position_ + Vec3(0, 0, 0.05 * k) + lat * 0.1 * k * left + leg * fwd);
    // Arms.
    Arm& arm = arms_[side];
    Vec3 hand = rest_hand(right);
    if (arm.mode == Arm::Mode::kMoving) {
      const double s = smoothstep((t - arm.t0) / arm.duration);
      const Vec3 to = arm.to_rest ? rest_hand(right) : arm.to;
      hand = arm.from + s * (to - arm.from);
      if (s >= 1.0) arm.mode = arm.to_rest ? Arm::Mode::kRest : Arm::Mode::kHolding;
    } else if (arm.mode == Arm::Mode::kHolding) {
      hand = arm.to;
    }
    if (guiding_arm_ == side && want) hand = *want;
    const Vec3 sh = shoulder(right);
    Vec3 elbow;
    arm_ik(sh, &hand, 0.30 * k, 0.28 * k, lat * left, &elbow);  // within reach
    if (guiding_arm_ == side && want) {
      // A hand holds the tool only within the person's reach, and only while
      // the tool stays in it.
      const double gap = (tool - hand).norm();
      if (anchor_ ? gap > kLoseGrip : gap > kGripDistance) {
        ++(anchor_ ? lost_grips_ : missed_grabs_);
        anchor_.reset();
        guiding_arm_ = -1;
        arm = {Arm::Mode::kHolding, hand, hand, t, 1.0, false};
      } else {
        anchor_ = hand;
      }
    }
    set(right ? nite("right_shoulder") : nite("left_shoulder"), sh);
    set(right ? nite("right_elbow") : nite("left_elbow"), elbow);
    set(right ? nite("right_hand") : nite("left_hand"), hand);
  }
  skeleton_.t_s = t;
  return skeleton_;
}

Skeleton tracked_joints(const Skeleton& body, const SkeletonLayout& layout) {
  const SkeletonLayout& own = SyntheticPerson::layout();
  if (layout.name == own.name) return body;
  if (layout.name != "azure_kinect32")
    throw Error("tracker.layout", "expected nite15 or azure_kinect32, got '" + layout.name + "'");
  if (!std::equal(layout.joints.begin(), layout.joints.end(), kAzureKinect32Joints.begin(),
                  kAzureKinect32Joints.end()))
    throw Error("tracker.layout", "azure_kinect32 with joints other than the SDK's 32");
  const auto at = [&](std::size_t i) -> const Vec3& { return body.position[i]; };
  // The body's scale (neck 1.50 k, hips 0.93 k above the floor) and frame.
  const double k = (at(nite("neck")).z() - at(nite("left_hip")).z()) / 0.57;
  Vec3 left = at(nite("left_hip")) - at(nite("right_hip"));
  left.z() = 0.0;
  left = left.norm() > 1e-9 ? Vec3(left.normalized()) : Vec3::UnitY();
  const Vec3 fwd(left.y(), -left.x(), 0.0), up = Vec3::UnitZ();
  Skeleton out = Skeleton::for_layout(layout);
  out.t_s = body.t_s;
  out.frame = body.frame;
  out.person = body.person;
  const auto set = [&](std::size_t i, const Vec3& p) {
    out.position[i] = p;
    out.confidence[i] = 1.0;
  };
  const Vec3 pelvis = 0.5 * (at(nite("left_hip")) + at(nite("right_hip")));
  set(azure("PELVIS"), pelvis);
  set(azure("SPINE_NAVEL"), pelvis + 0.45 * (at(nite("torso")) - pelvis));
  set(azure("SPINE_CHEST"), at(nite("torso")) + 0.4 * (at(nite("neck")) - at(nite("torso"))));
  set(azure("NECK"), at(nite("neck")));
  set(azure("HEAD"), at(nite("head")));
  set(azure("NOSE"), at(nite("head")) + 0.10 * k * fwd - 0.03 * k * up);
  for (int side = 0; side < 2; ++side) {
    const bool l = side == 0;
    const double lat = l ? 1.0 : -1.0;
    const Vec3 &shoulder = at(l ? nite("left_shoulder") : nite("right_shoulder")),
               &elbow = at(l ? nite("left_elbow") : nite("right_elbow")),
               &hand = at(l ? nite("left_hand") : nite("right_hand"));
    // Along the forearm: the wrist before the hand (the palm), the tip past it.
    const Vec3 fore = hand - elbow;
    const Vec3 along = fore.norm() > 1e-9 ? Vec3(fore.normalized()) : Vec3(-up);
    set(l ? azure("CLAVICLE_LEFT") : azure("CLAVICLE_RIGHT"), 0.5 * (at(nite("neck")) + shoulder));
    set(l ? azure("SHOULDER_LEFT") : azure("SHOULDER_RIGHT"), shoulder);
    set(l ? azure("ELBOW_LEFT") : azure("ELBOW_RIGHT"), elbow);
    set(l ? azure("WRIST_LEFT") : azure("WRIST_RIGHT"), hand - 0.07 * k * along);
    set(l ? azure("HAND_LEFT") : azure("HAND_RIGHT"), hand);
    set(l ? azure("HANDTIP_LEFT") : azure("HANDTIP_RIGHT"), hand + 0.07 * k * along);
    set(l ? azure("THUMB_LEFT") : azure("THUMB_RIGHT"),
        hand + 0.03 * k * along + 0.03 * k * lat * left);
    set(l ? azure("HIP_LEFT") : azure("HIP_RIGHT"), at(l ? nite("left_hip") : nite("right_hip")));
    set(l ? azure("KNEE_LEFT") : azure("KNEE_RIGHT"),
        at(l ? nite("left_knee") : nite("right_knee")));
    const Vec3& foot = at(l ? nite("left_foot") : nite("right_foot"));
    set(l ? azure("ANKLE_LEFT") : azure("ANKLE_RIGHT"), foot + 0.03 * k * up);
    set(l ? azure("FOOT_LEFT") : azure("FOOT_RIGHT"), foot + 0.12 * k * fwd - 0.03 * k * up);
    set(l ? azure("EYE_LEFT") : azure("EYE_RIGHT"),
        at(nite("head")) + 0.08 * k * fwd + 0.03 * k * lat * left);
    set(l ? azure("EAR_LEFT") : azure("EAR_RIGHT"), at(nite("head")) + 0.07 * k * lat * left);
  }
  return out;
}

Tracker::Tracker(TrackerParams params, std::uint64_t seed)
    : params_(std::move(params)),
      same_layout_(params_.layout.name == SyntheticPerson::layout().name),
      rng_(seed),
      loss_rng_(seed ^ 0x6a09e667f3bcc909ULL) {
  if (!same_layout_)
    (void)tracked_joints(Skeleton::for_layout(SyntheticPerson::layout()), params_.layout);
}

bool Tracker::lost(double t) {
  if (params_.loss_per_min <= 0.0) return false;
  // The next period after the one that ended: exponential gaps, start to start.
  while (t >= loss_to_) {
    std::exponential_distribution<double> gap(params_.loss_per_min / 60.0);
    loss_from_ = std::max(loss_to_, loss_from_) + gap(loss_rng_);
    loss_to_ = loss_from_ + params_.loss_s;
  }
  return t >= loss_from_;
}

const Skeleton* Tracker::update(double t, const Skeleton& truth) {
  if (!started_) {
    started_ = true;
    next_capture_ = t;
  }
  // Capture at the frame rate.
  while (next_capture_ <= t + 1e-12) {
    Skeleton frame = same_layout_ ? truth : tracked_joints(truth, params_.layout);
    frame.t_s = next_capture_;
    frame.frame = frame_++;
    std::normal_distribution<double> noise(0.0, params_.noise_m);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (std::size_t i = 0; i < frame.position.size(); ++i) {
      if (params_.noise_m > 0.0) frame.position[i] += Vec3(noise(rng_), noise(rng_), noise(rng_));
      if (params_.low_confidence > 0.0 && u(rng_) < params_.low_confidence)
        frame.confidence[i] = 0.2;
    }
    const bool dropped = params_.dropout > 0.0 && u(rng_) < params_.dropout;
    if (!dropped && !lost(frame.t_s)) in_flight_.push_back(std::move(frame));
    next_capture_ += 1.0 / params_.rate_hz;
  }
  // Deliver what has arrived.
  while (!in_flight_.empty() && in_flight_.front().t_s + params_.latency_s <= t + 1e-12) {
    delivered_ = std::move(in_flight_.front());
    in_flight_.pop_front();
  }
  return delivered_ ? &*delivered_ : nullptr;
}

}  // namespace dangerfield::sim
