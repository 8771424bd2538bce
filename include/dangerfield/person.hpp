// The tracked person (docs/design.md sec. 4): a skeleton of named joints with
// positions and confidences, mapped through a joint-name table onto
// primitives: four arm capsules (upper arms shoulder -> elbow, forearms
// elbow -> hand), the torso triangle (both shoulders and the mid-hip point),
// the head sphere (the paper's six), and four leg capsules (thighs hip ->
// knee, shanks knee -> foot).
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "dangerfield/obstacle.hpp"

namespace dangerfield {

/// The shipped layouts' joint names, in each tracker's order.
inline constexpr std::array<std::string_view, 15> kNite15Joints{
    "head",      "neck",           "torso",       "left_shoulder", "left_elbow",
    "left_hand", "right_shoulder", "right_elbow", "right_hand",    "left_hip",
    "left_knee", "left_foot",      "right_hip",   "right_knee",    "right_foot"};
inline constexpr std::array<std::string_view, 32> kAzureKinect32Joints{
    "PELVIS",        "SPINE_NAVEL",    "SPINE_CHEST",    "NECK",        "CLAVICLE_LEFT",
    "SHOULDER_LEFT", "ELBOW_LEFT",     "WRIST_LEFT",     "HAND_LEFT",   "HANDTIP_LEFT",
    "THUMB_LEFT",    "CLAVICLE_RIGHT", "SHOULDER_RIGHT", "ELBOW_RIGHT", "WRIST_RIGHT",
    "HAND_RIGHT",    "HANDTIP_RIGHT",  "THUMB_RIGHT",    "HIP_LEFT",    "KNEE_LEFT",
    "ANKLE_LEFT",    "FOOT_LEFT",      "HIP_RIGHT",      "KNEE_RIGHT",  "ANKLE_RIGHT",
    "FOOT_RIGHT",    "HEAD",           "NOSE",           "EYE_LEFT",    "EAR_LEFT",
    "EYE_RIGHT",     "EAR_RIGHT"};

/// The index of `joint` in a table of names, at compile time (a name not in
/// the table does not compile): for code that fills a known layout's joints.
template <std::size_t N>
consteval std::size_t joint_index(const std::array<std::string_view, N>& names,
                                  std::string_view joint) {
  for (std::size_t i = 0; i < N; ++i)
    if (names[i] == joint) return i;
  throw "joint_index: no such joint";  // not a constant expression: a compile error
}

/// The joint names of a tracker's skeleton, in the tracker's order.
struct SkeletonLayout {
  std::string name;
  std::vector<std::string> joints;
  /// Index of a joint by name, or -1.
  int index(const std::string& joint) const noexcept;
  /// OpenNI/NiTE, 15 joints: head, neck, torso, {left,right}_{shoulder,elbow,
  /// hand,hip,knee,foot}.
  static SkeletonLayout nite15();
  /// Azure Kinect Body Tracking, 32 joints (PELVIS ... EAR_RIGHT, upper case
  /// as in the SDK's k4abt_joint_id_t).
  static SkeletonLayout azure_kinect32();
};

/// One tracker frame. position and confidence are indexed like the layout.
struct Skeleton {
  double t_s = 0.0;  ///< Capture time (s), the clock of the receiver.
  long frame = 0;
  int person = 0;
  std::vector<Vec3> position;      ///< (m), base frame.
  std::vector<double> confidence;  ///< In [0, 1].
  /// Sized for the layout, at the origin with confidence 0 (setup: allocates).
  static Skeleton for_layout(const SkeletonLayout& layout);
};

/// One tracker frame of any number of people (docs/skeleton_stream.md): a
/// one-person frame (`person`, `joints`) names one person and says nothing of
/// the others; a full list (`bodies`, or "nobody in view") names everyone the
/// tracker sees, so that anyone not in it is gone.
struct TrackerFrame {
  double t_s = 0.0;  ///< Capture time (s).
  long frame = 0;
  bool lists_everyone = false;
  std::vector<Skeleton> bodies;  ///< Each with its `person` id >= 0.
};

/// Which body parts make a person.
enum class BodyParts {
  /// Arms, torso, head and legs (thigh and shank capsules): ten primitives.
  /// The default: a low transit meets legs.
  kFull,
  /// The paper's person (arms, torso, head): six primitives, for the paper's
  /// figures. The legs are not modelled, so SSM counts their reach as the
  /// torso's C (ISO 13855's intrusion distance; docs/ssm.md).
  kPaper,
};
/// "full" or "paper".
const char* to_string(BodyParts parts) noexcept;

/// Which joints of a layout make the primitives. A leg's knee or foot left
/// empty: the layout has no such joint, and the leg is never tracked (its
/// reach counts as C, as for a leg below confidence).
struct PrimitiveJoints {
  std::string head;
  std::string left_shoulder, left_elbow, left_hand;
  std::string right_shoulder, right_elbow, right_hand;
  std::string left_hip, right_hip;
  std::string left_knee, left_foot, right_knee, right_foot;
  /// How far the hand reaches past the forearm's end joint (m, >= 0): the
  /// forearms' C (0 for NiTE's hand joint, the palm; the Azure Kinect's
  /// forearm ends at the wrist, 0.1 m short of the palm).
  double hand_past_m = 0.0;
  static PrimitiveJoints nite15();
  static PrimitiveJoints azure_kinect32();  ///< Hands at the wrists, shanks to the ankles.
  /// The joints of a shipped layout (by its name): the one table of which
  /// joints make which primitive. Throws Error for another layout.
  static PrimitiveJoints of(const SkeletonLayout& layout);
};

/// Body dimensions (m): what a real body adds around the skeleton's lines.
/// The legs' defaults are about the 95th percentile of men's thigh and calf
/// girths (0.63-0.70 m and 0.40-0.44 m in DIN 33402-2 / ISO 7250-1 style
/// tables): a safety model errs large (docs/ssm.md).
struct BodyRadii {
  double upper_arm = 0.06;
  double forearm = 0.05;
  double head = 0.12;
  double thigh = 0.10;  ///< Hip to knee.
  double shank = 0.07;  ///< Knee to foot (NiTE) or ankle (Azure Kinect).
  /// How far a leg reaches from its hip joint (m): the C of a leg the
  /// tracker does not see (hip joint to sole, a tall man's, rounded up).
  double leg_reach = 1.0;
  /// Throws Error naming the radius.
  void validate() const;
};

/// The primitives of one person, and each one's own C (m): slots 0 left
/// upper arm, 1 left forearm, 2 right upper arm, 3 right forearm (capsules),
/// 4 torso (triangle), 5 head (sphere), then with the legs 6 left thigh, 7
/// left shank, 8 right thigh, 9 right shank (capsules).
using PersonPrimitives = std::array<Obstacle, 10>;
using PersonIntrusions = std::array<double, 10>;

/// Maps skeleton frames onto the person's primitives. Immutable;
/// to_primitives() is real-time safe.
class PersonModel {
 public:
  static constexpr int kMaxPrimitives = 10;
  static constexpr int kPaperPrimitives = 6;
  /// Throws Error if a joint of `joints` is not in the layout.
  PersonModel(const SkeletonLayout& layout, const PrimitiveJoints& joints, BodyRadii radii,
              double min_confidence, BodyParts parts = BodyParts::kFull);

  const SkeletonLayout& layout() const noexcept { return layout_; }
  const BodyRadii& radii() const noexcept { return radii_; }
  double min_confidence() const noexcept { return min_confidence_; }
  BodyParts parts() const noexcept { return parts_; }
  /// Primitives per person: 10 (kFull) or 6 (kPaper).
  int primitives() const noexcept {
    return parts_ == BodyParts::kFull ? kMaxPrimitives : kPaperPrimitives;
  }

  /// The primitives of a frame (the first primitives() slots of `out`) and,
  /// if `intrusion` is given, each one's C (m): 0 for a part as tracked, the
  /// forearms' PrimitiveJoints::hand_past_m.
  /// A leg whose knee or foot is missing from the layout, not finite or
  /// below min_confidence is not tracked: its primitives shrink to its hip
  /// (or its knee, when only the foot is missing) with C = the reach from
  /// there (leg_reach, or leg_reach less the thigh, at least half of it).
  /// The paper's person's torso has C = leg_reach + half the hips' width.
  /// Returns false, leaving `out` unspecified, when the frame has the wrong
  /// size, or a joint of the arms, the torso or the head is not finite or
  /// below min_confidence: the person is then unknown (docs/design.md sec.
  /// 4), not absent.
  bool to_primitives(const Skeleton& frame, PersonPrimitives& out,
                     PersonIntrusions* intrusion = nullptr) const noexcept;

 private:
  SkeletonLayout layout_;
  BodyRadii radii_;
  double min_confidence_;
  BodyParts parts_;
  double hand_past_m_;
  // Layout indices: head, l shoulder, l elbow, l hand, r shoulder, r elbow, r hand, l hip, r hip;
  // then l knee, l foot, r knee, r foot (-1: not in the layout).
  std::array<int, 13> index_{};
};

}  // namespace dangerfield
