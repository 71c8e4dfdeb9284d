// Puts a tracking state wrong on purpose, for recovery tests and experiments (issue 12: "put the
// state wrong at frame 60; the error is back under 50 mm within 30 frames").
//
//   heading    the whole body turned by 180 degrees about world_up through the root joint:
//              world_from_root' = H world_from_root with H = rotation(pi, world_up) about the root's
//              origin, i.e. R(q') = rest^T H rest R(q) for the root's rotation channels (rest =
//              the root's parent_from_joint_rest); the rest of the pose is unchanged.
//   left_arm / right_arm / left_leg / right_leg
//              the limb's top joint (canonical l_shoulder / r_shoulder / l_hip / r_hip,
//              body/joint_map.h) rotated by `limb_angle` about the one of its free channels, and in
//              the direction, that moves the limb's end (l_wrist / r_wrist / l_ankle / r_ankle)
//              the most: another plausible pose of that limb.
// The result is brought into the layout's limits (circular root angles wrapped, others clamped).
#pragma once

#include <Eigen/Core>

#include <string>

#include "markerless/body/dof_layout.h"
#include "markerless/body/skeleton.h"

namespace markerless {

enum class StateCorruption { kHeading, kLeftArm, kRightArm, kLeftLeg, kRightLeg };

// "heading", "left_arm", "right_arm", "left_leg", "right_leg", and back (InvalidInputError naming
// the accepted names for any other).
const char* StateCorruptionName(StateCorruption corruption);
StateCorruption StateCorruptionFromName(const std::string& name);

// The corrupted state (file comment). InvalidInputError when the skeleton lacks the joints the
// corruption needs (the root's three rotation channels, or the limb's top and end joint with a
// free channel at the top joint), or for a zero world_up.
Eigen::VectorXd CorruptState(const Skeleton& skeleton, const DofLayout& layout,
                             const Eigen::VectorXd& state, StateCorruption corruption,
                             const Eigen::Vector3d& world_up, double limb_angle = 1.2);

}  // namespace markerless
