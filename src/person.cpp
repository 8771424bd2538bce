#include "dangerfield/person.hpp"

#include <cmath>

#include "require.hpp"

namespace dangerfield {

int SkeletonLayout::index(const std::string& joint) const noexcept {
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (joints[i] == joint) return static_cast<int>(i);
  return -1;
}

SkeletonLayout SkeletonLayout::nite15() {
  return {"nite15", {kNite15Joints.begin(), kNite15Joints.end()}};
}

SkeletonLayout SkeletonLayout::azure_kinect32() {
  return {"azure_kinect32", {kAzureKinect32Joints.begin(), kAzureKinect32Joints.end()}};
}

Skeleton Skeleton::for_layout(const SkeletonLayout& layout) {
  Skeleton s;
  s.position.assign(layout.joints.size(), Vec3::Zero());
  s.confidence.assign(layout.joints.size(), 0.0);
  return s;
}

const char* to_string(BodyParts parts) noexcept {
  return parts == BodyParts::kFull ? "full" : "paper";
}

PrimitiveJoints PrimitiveJoints::nite15() {
  return {"head",        "left_shoulder", "left_elbow", "left_hand", "right_shoulder",
          "right_elbow", "right_hand",    "left_hip",   "right_hip", "left_knee",
          "left_foot",   "right_knee",    "right_foot"};
}

PrimitiveJoints PrimitiveJoints::azure_kinect32() {
  return {"HEAD",        "SHOULDER_LEFT", "ELBOW_LEFT",  "WRIST_LEFT", "SHOULDER_RIGHT",
          "ELBOW_RIGHT", "WRIST_RIGHT",   "HIP_LEFT",    "HIP_RIGHT",  "KNEE_LEFT",
          "ANKLE_LEFT",  "KNEE_RIGHT",    "ANKLE_RIGHT", 0.1};
}

PrimitiveJoints PrimitiveJoints::of(const SkeletonLayout& layout) {
  if (layout.name == "nite15") return nite15();
  if (layout.name == "azure_kinect32") return azure_kinect32();
  throw Error("layout", "expected nite15 or azure_kinect32, got '" + layout.name + "'");
}

void BodyRadii::validate() const {
  for (const auto& [v, name] :
       {std::pair{upper_arm, "upper_arm"}, std::pair{forearm, "forearm"}, std::pair{head, "head"},
        std::pair{thigh, "thigh"}, std::pair{shank, "shank"}})
    detail::require_in(std::isfinite(v) && v >= 0.0 && v <= 0.5, "radius", name,
                       "a value in [0, 0.5] (m)", v);
  detail::require_in(std::isfinite(leg_reach) && leg_reach >= 0.3 && leg_reach <= 1.5, "body",
                     "leg_reach", "a value in [0.3, 1.5] (m)", leg_reach);
}

PersonModel::PersonModel(const SkeletonLayout& layout, const PrimitiveJoints& joints,
                         BodyRadii radii, double min_confidence, BodyParts parts)
    : layout_(layout),
      radii_(radii),
      min_confidence_(min_confidence),
      parts_(parts),
      hand_past_m_(joints.hand_past_m) {
  radii_.validate();
  detail::require(std::isfinite(hand_past_m_) && hand_past_m_ >= 0.0 && hand_past_m_ <= 0.5,
                  "hand_past_m", "a value in [0, 0.5] (m)", hand_past_m_);
  detail::require(std::isfinite(min_confidence) && min_confidence >= 0.0 && min_confidence <= 1.0,
                  "min_confidence", "a value in [0, 1]", min_confidence);
  const std::string* names[] = {&joints.head,       &joints.left_shoulder,  &joints.left_elbow,
                                &joints.left_hand,  &joints.right_shoulder, &joints.right_elbow,
                                &joints.right_hand, &joints.left_hip,       &joints.right_hip,
                                &joints.left_knee,  &joints.left_foot,      &joints.right_knee,
                                &joints.right_foot};
  for (std::size_t i = 0; i < index_.size(); ++i) {
    // The legs' joints may be absent (an untracked leg); the others may not.
    if (i >= 9 && names[i]->empty()) {
      index_[i] = -1;
      continue;
    }
    index_[i] = layout_.index(*names[i]);
    detail::require(index_[i] >= 0, "joint '" + *names[i] + "'",
                    "a joint of the " + layout_.name + " layout");
  }
}

bool PersonModel::to_primitives(const Skeleton& frame, PersonPrimitives& out,
                                PersonIntrusions* intrusion) const noexcept {
  const std::size_t n = layout_.joints.size();
  if (frame.position.size() != n || frame.confidence.size() != n) return false;
  const auto usable = [&](int slot) {
    const int i = index_[static_cast<std::size_t>(slot)];
    if (i < 0) return false;
    const auto k = static_cast<std::size_t>(i);
    return frame.position[k].allFinite() && frame.confidence[k] >= min_confidence_;
  };
  // The arms, the torso and the head: every joint, or the person is unknown.
  for (int slot = 0; slot < 9; ++slot)
    if (!usable(slot)) return false;
  const auto p = [&](int slot) -> const Vec3& {
    return frame.position[static_cast<std::size_t>(index_[static_cast<std::size_t>(slot)])];
  };
  PersonIntrusions c{};
  c[1] = c[3] = hand_past_m_;  // the hand past the forearm's end joint
  out[0] = Capsule{{p(1), p(2)}, radii_.upper_arm};
  out[1] = Capsule{{p(2), p(3)}, radii_.forearm};
  out[2] = Capsule{{p(4), p(5)}, radii_.upper_arm};
  out[3] = Capsule{{p(5), p(6)}, radii_.forearm};
  out[4] = Triangle{p(1), p(4), 0.5 * (p(7) + p(8))};
  out[5] = Sphere{p(0), radii_.head};
  if (parts_ == BodyParts::kPaper) {
    // No legs: they hang from the hips, within leg_reach of either.
    c[4] = radii_.leg_reach + 0.5 * (p(7) - p(8)).norm();
  } else {
    for (int side = 0; side < 2; ++side) {
      const int hip = 7 + side, knee = 9 + 2 * side, foot = 10 + 2 * side;
      const std::size_t thigh = 6 + 2 * static_cast<std::size_t>(side), shank = thigh + 1;
      if (!usable(knee)) {
        // Not seen: anywhere within its reach of the hip.
        out[thigh] = Capsule{{p(hip), p(hip)}, radii_.thigh};
        out[shank] = Capsule{{p(hip), p(hip)}, radii_.shank};
        c[thigh] = c[shank] = radii_.leg_reach;
      } else if (!usable(foot)) {
        out[thigh] = Capsule{{p(hip), p(knee)}, radii_.thigh};
        out[shank] = Capsule{{p(knee), p(knee)}, radii_.shank};
        c[shank] = std::max(radii_.leg_reach - (p(knee) - p(hip)).norm(), 0.5 * radii_.leg_reach);
      } else {
        out[thigh] = Capsule{{p(hip), p(knee)}, radii_.thigh};
        out[shank] = Capsule{{p(knee), p(foot)}, radii_.shank};
      }
    }
  }
  if (intrusion != nullptr) *intrusion = c;
  return true;
}

}  // namespace dangerfield
