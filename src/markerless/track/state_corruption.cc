#include "markerless/track/state_corruption.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>

#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/geometry/rotation.h"
#include "markerless/util/error.h"

namespace markerless {
namespace {

constexpr std::array<const char*, 5> kNames = {"heading", "left_arm", "right_arm", "left_leg",
                                               "right_leg"};
constexpr std::array<const char*, 5> kTopJoint = {"", "l_shoulder", "r_shoulder", "l_hip", "r_hip"};
constexpr std::array<const char*, 5> kEndJoint = {"", "l_wrist", "r_wrist", "l_ankle", "r_ankle"};

// The state index of full-frame channel `frame_index`, or -1 when it is not free.
int StateIndexOf(const DofLayout& layout, int frame_index) {
  for (int d = 0; d < layout.Size(); ++d)
    if (layout.dofs[d].frame_index == frame_index) return d;
  return -1;
}

}  // namespace

const char* StateCorruptionName(StateCorruption corruption) {
  return kNames[static_cast<int>(corruption)];
}

StateCorruption StateCorruptionFromName(const std::string& name) {
  for (int k = 0; k < static_cast<int>(kNames.size()); ++k)
    if (name == kNames[k]) return static_cast<StateCorruption>(k);
  MARKERLESS_THROW(InvalidInputError,
                   "unknown state corruption '{}' (heading, left_arm, right_arm, left_leg or "
                   "right_leg)",
                   name);
}

Eigen::VectorXd CorruptState(const Skeleton& skeleton, const DofLayout& layout,
                             const Eigen::VectorXd& state, StateCorruption corruption,
                             const Eigen::Vector3d& world_up, double limb_angle) {
  Eigen::VectorXd frame = layout.FrameFromState(state);
  const int kind = static_cast<int>(corruption);
  if (corruption == StateCorruption::kHeading) {
    if (world_up.norm() < 1e-12) MARKERLESS_THROW(InvalidInputError, "world up is zero");
    const Joint& root = skeleton.joint(0);
    std::array<int, 3> channel{};
    for (int k = 0; k < 3; ++k) {
      const DofType type = static_cast<DofType>(static_cast<int>(DofType::kRx) +
                                                static_cast<int>(root.rotation_order.axes[k]));
      const std::optional<int> index = skeleton.FindChannel(0, type);
      if (!index)
        MARKERLESS_THROW(InvalidInputError,
                         "cannot turn the heading: the root joint '{}' lacks rotation channel {}",
                         root.name, DofTypeName(type));
      channel[k] = *index;
    }
    const Eigen::Vector3d q(frame[channel[0]], frame[channel[1]], frame[channel[2]]);
    const Eigen::Matrix3d rest = root.parent_from_joint_rest;
    const Eigen::Matrix3d turn =
        Eigen::AngleAxisd(std::numbers::pi, world_up.normalized()).toRotationMatrix();
    const Eigen::Vector3d turned = EulerFromRotation(
        rest.transpose() * turn * rest * RotationFromEuler(q, root.rotation_order),
        root.rotation_order);
    for (int k = 0; k < 3; ++k) frame[channel[k]] = turned[k];
  } else {
    const std::optional<int> top = FindJointByCanonicalName(skeleton, kTopJoint[kind]);
    const std::optional<int> end = FindJointByCanonicalName(skeleton, kEndJoint[kind]);
    if (!top || !end)
      MARKERLESS_THROW(InvalidInputError,
                       "cannot move the {}: the skeleton has no joint for {} or {}",
                       kNames[kind], kTopJoint[kind], kEndJoint[kind]);
    JointTransforms transforms;
    ComputeJointTransforms(skeleton, frame, &transforms);
    const Eigen::Vector3d end_before = transforms[*end].translation();
    Eigen::VectorXd best = frame;
    double moved = -1.0;
    const Joint& joint = skeleton.joint(*top);
    for (int c = 0; c < static_cast<int>(joint.channels.size()); ++c) {
      const int index = skeleton.ChannelOffset(*top) + c;
      const int d = StateIndexOf(layout, index);
      if (!IsRotation(joint.channels[c]) || d < 0) continue;
      for (const double sign : {1.0, -1.0}) {
        Eigen::VectorXd candidate = frame;
        const ChannelLimits& limits = layout.dofs[d].limits;
        candidate[index] = std::clamp(frame[index] + sign * limb_angle, limits.lower, limits.upper);
        ComputeJointTransforms(skeleton, candidate, &transforms);
        const double distance = (transforms[*end].translation() - end_before).norm();
        if (distance > moved) {
          moved = distance;
          best = candidate;
        }
      }
    }
    if (moved < 0)
      MARKERLESS_THROW(InvalidInputError,
                       "cannot move the {}: joint '{}' has no free rotation channel", kNames[kind],
                       joint.name);
    frame = best;
  }
  Eigen::VectorXd wrong = layout.SelectState(frame);
  for (int d = 0; d < wrong.size(); ++d) {
    const ChannelLimits& limits = layout.dofs[d].limits;
    if (limits.upper - limits.lower >= 2.0 * std::numbers::pi - 1e-9)
      wrong[d] = WrapAngle(wrong[d]);
    wrong[d] = std::clamp(wrong[d], limits.lower, limits.upper);
  }
  return wrong;
}

}  // namespace markerless
