// The tracked person (docs/design.md sec. 4): a skeleton of named joints with
// positions and confidences, mapped through a joint-name table onto the
// paper's primitives: four arm capsules (upper arms shoulder -> elbow,
// forearms elbow -> hand), the torso triangle (both shoulders and the mid-hip
// point) and the head sphere.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "dangerfield/obstacle.hpp"

namespace dangerfield {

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

/// Which joints of a layout make the primitives.
struct PrimitiveJoints {
  std::string head;
  std::string left_shoulder, left_elbow, left_hand;
  std::string right_shoulder, right_elbow, right_hand;
  std::string left_hip, right_hip;
  static PrimitiveJoints nite15();
  static PrimitiveJoints azure_kinect32();  ///< Hands at the wrists.
  /// The joints of a shipped layout (by its name): the one table of which
  /// joints make which primitive. Throws Error for another layout.
  static PrimitiveJoints of(const SkeletonLayout& layout);
};

/// Body radii (m): what a real body adds around the skeleton's lines.
struct BodyRadii {
  double upper_arm = 0.06;
  double forearm = 0.05;
  double head = 0.12;
  /// Throws Error naming the radius.
  void validate() const;
};

/// Maps skeleton frames onto the six primitives. Immutable; to_primitives()
/// is real-time safe.
class PersonModel {
 public:
  static constexpr int kPrimitives = 6;
  /// Throws Error if a joint of `joints` is not in the layout.
  PersonModel(const SkeletonLayout& layout, const PrimitiveJoints& joints, BodyRadii radii,
              double min_confidence);

  const SkeletonLayout& layout() const noexcept { return layout_; }
  const BodyRadii& radii() const noexcept { return radii_; }
  double min_confidence() const noexcept { return min_confidence_; }

  /// The primitives of a frame: 0 left upper arm, 1 left forearm, 2 right upper
  /// arm, 3 right forearm (capsules), 4 torso (triangle), 5 head (sphere).
  /// Returns false, leaving `out` unspecified, when the frame has the wrong
  /// size, a non-finite position, or a needed joint below min_confidence: the
  /// person is then unknown (docs/design.md sec. 4), not absent.
  bool to_primitives(const Skeleton& frame, std::array<Obstacle, kPrimitives>& out) const noexcept;

 private:
  SkeletonLayout layout_;
  BodyRadii radii_;
  double min_confidence_;
  // Layout indices: head, l shoulder, l elbow, l hand, r shoulder, r elbow, r hand, l hip, r hip.
  std::array<int, 9> index_{};
};

}  // namespace dangerfield
