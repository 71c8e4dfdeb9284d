// A small library of whole-body poses (standing, walking strides, arms out / up / in a guard,
// reaching, kicking, a wide stance) for the automatic first-pose search
// (AnnealedParticleFilter::InitialiseAuto), built for any skeleton with the 15 evaluation joints.
//
// Each pose is written as limb directions in the body's own frame, not as joint angles, so that
// it means the same on skeletons whose rest poses differ (the CMU T-pose, the built-in humanoid's
// arms-down rest, a BVH with identity rests). From the reference state x_0 (the searched
// standing state: pelvis, thorax, head, shoulders and hips stay where x_0 puts them):
//   up       u = normalise(thorax - pelvis)
//   left     l = normalise(lhip - rhip - ((lhip - rhip) . u) u)   (the person's left)
//   forward  f = l x u
// and for a limb with upper and lower segment lengths L1, L2 (shoulder-elbow-wrist,
// hip-knee-ankle, measured at x_0) and directions a, b given as (forward, left, up) weights
// (normalised; the left weight's sign is flipped for right limbs of symmetric poses):
//   middle = base + L1 a,   end = middle + L2 b.
// The state is FitStateToPositions of these 15 targets from x_0 (joint limits respected), so a
// pose the layout cannot reach comes out as near as it can.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "markerless/body/dof_layout.h"
#include "markerless/body/joint_map.h"
#include "markerless/body/skeleton.h"

namespace markerless {

struct StartPose {
  std::string name;       // e.g. "stand", "stride_left", "arms_up"
  Eigen::VectorXd state;  // tracking state (layout order)
  double fit_error_m = 0; // mean distance of the fitted joints to the pose's targets
};

// The library's poses fitted from `reference` (see the file comment); the first is "stand".
// InvalidInputError when the skeleton lacks evaluation joints (MakeEvalJointSet) or its hips or
// torso are degenerate (coincident joints).
std::vector<StartPose> MakeStartPoses(const Skeleton& skeleton, const DofLayout& layout,
                                      const Eigen::VectorXd& reference);

// A limb of the search: 0 left arm, 1 right arm, 2 left leg, 3 right leg.
// Configurations of one limb covering its reachable space: states equal to `reference` except
// for that limb, whose upper segment points along each of the 26 directions of the 3x3x3 grid
// (forward, left, up in {-1, 0, 1}, not all 0; normalised, in the body frame of the file
// comment) and whose lower segment along each of those directions at most 150 degrees from the
// upper one (a hinge's reach), fitted as above (a direction the joint limits forbid comes out as
// near as they allow). About 26 x 24 states; neighbouring directions are 35-45 degrees apart.
std::vector<Eigen::VectorXd> MakeLimbConfigurations(const Skeleton& skeleton,
                                                    const DofLayout& layout,
                                                    const Eigen::VectorXd& reference, int limb);

// `state` with a pair of limbs swapped left for right: pair 0 the legs, 1 the arms. The pair's
// elbow/knee and wrist/ankle positions are reflected across the body's sagittal plane (through
// the pelvis, normal `left` of the file comment, measured at `state`) and exchanged, and the
// pair's DOFs refitted to them (FitStateToPositions, the other DOFs fixed). A stride with the
// legs crossed becomes the same stride with them the right way round.
Eigen::VectorXd SwapLimbPair(const Skeleton& skeleton, const DofLayout& layout,
                             const Eigen::VectorXd& state, int pair);

}  // namespace markerless
