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
  return {"nite15",
          {"head", "neck", "torso", "left_shoulder", "left_elbow", "left_hand", "right_shoulder",
           "right_elbow", "right_hand", "left_hip", "left_knee", "left_foot", "right_hip",
           "right_knee", "right_foot"}};
}

SkeletonLayout SkeletonLayout::azure_kinect32() {
  return {"azure_kinect32",
          {"PELVIS",        "SPINE_NAVEL",    "SPINE_CHEST",    "NECK",        "CLAVICLE_LEFT",
           "SHOULDER_LEFT", "ELBOW_LEFT",     "WRIST_LEFT",     "HAND_LEFT",   "HANDTIP_LEFT",
           "THUMB_LEFT",    "CLAVICLE_RIGHT", "SHOULDER_RIGHT", "ELBOW_RIGHT", "WRIST_RIGHT",
           "HAND_RIGHT",    "HANDTIP_RIGHT",  "THUMB_RIGHT",    "HIP_LEFT",    "KNEE_LEFT",
           "ANKLE_LEFT",    "FOOT_LEFT",      "HIP_RIGHT",      "KNEE_RIGHT",  "ANKLE_RIGHT",
           "FOOT_RIGHT",    "HEAD",           "NOSE",           "EYE_LEFT",    "EAR_LEFT",
           "EYE_RIGHT",     "EAR_RIGHT"}};
}

Skeleton Skeleton::for_layout(const SkeletonLayout& layout) {
  Skeleton s;
  s.position.assign(layout.joints.size(), Vec3::Zero());
  s.confidence.assign(layout.joints.size(), 0.0);
  return s;
}

PrimitiveJoints PrimitiveJoints::nite15() {
  return {"head",        "left_shoulder", "left_elbow", "left_hand", "right_shoulder",
          "right_elbow", "right_hand",    "left_hip",   "right_hip"};
}

PrimitiveJoints PrimitiveJoints::azure_kinect32() {
  return {"HEAD",        "SHOULDER_LEFT", "ELBOW_LEFT", "WRIST_LEFT", "SHOULDER_RIGHT",
          "ELBOW_RIGHT", "WRIST_RIGHT",   "HIP_LEFT",   "HIP_RIGHT"};
}

PrimitiveJoints PrimitiveJoints::of(const SkeletonLayout& layout) {
  if (layout.name == "nite15") return nite15();
  if (layout.name == "azure_kinect32") return azure_kinect32();
  throw Error("layout", "expected nite15 or azure_kinect32, got '" + layout.name + "'");
}

void BodyRadii::validate() const {
  for (const auto& [v, name] :
       {std::pair{upper_arm, "upper_arm"}, std::pair{forearm, "forearm"}, std::pair{head, "head"}})
    detail::require_in(std::isfinite(v) && v >= 0.0, "radius", name, "a finite value >= 0 (m)", v);
}

PersonModel::PersonModel(const SkeletonLayout& layout, const PrimitiveJoints& joints,
                         BodyRadii radii, double min_confidence)
    : layout_(layout), radii_(radii), min_confidence_(min_confidence) {
  radii_.validate();
  detail::require(std::isfinite(min_confidence) && min_confidence >= 0.0 && min_confidence <= 1.0,
                  "min_confidence", "a value in [0, 1]", min_confidence);
  const std::string* names[] = {&joints.head,       &joints.left_shoulder,  &joints.left_elbow,
                                &joints.left_hand,  &joints.right_shoulder, &joints.right_elbow,
                                &joints.right_hand, &joints.left_hip,       &joints.right_hip};
  for (std::size_t i = 0; i < index_.size(); ++i) {
    index_[i] = layout_.index(*names[i]);
    detail::require(index_[i] >= 0, "joint '" + *names[i] + "'",
                    "a joint of the " + layout_.name + " layout");
  }
}

bool PersonModel::to_primitives(const Skeleton& frame,
                                std::array<Obstacle, kPrimitives>& out) const noexcept {
  const std::size_t n = layout_.joints.size();
  if (frame.position.size() != n || frame.confidence.size() != n) return false;
  for (const int i : index_) {
    const auto k = static_cast<std::size_t>(i);
    if (!frame.position[k].allFinite() || !(frame.confidence[k] >= min_confidence_)) return false;
  }
  const auto p = [&](int slot) -> const Vec3& {
    return frame.position[static_cast<std::size_t>(index_[static_cast<std::size_t>(slot)])];
  };
  out[0] = Capsule{{p(1), p(2)}, radii_.upper_arm};
  out[1] = Capsule{{p(2), p(3)}, radii_.forearm};
  out[2] = Capsule{{p(4), p(5)}, radii_.upper_arm};
  out[3] = Capsule{{p(5), p(6)}, radii_.forearm};
  out[4] = Triangle{p(1), p(4), 0.5 * (p(7) + p(8))};
  out[5] = Sphere{p(0), radii_.head};
  return true;
}

}  // namespace dangerfield
