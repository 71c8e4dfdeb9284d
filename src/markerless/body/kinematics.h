// Forward kinematics: world transforms of every joint for one frame of channel values.
//
// world_from_joint[j] = world_from_joint[parent(j)] * parent_from_joint_j(q)   (skeleton.h)
// Positions are in metres in the skeleton's world frame.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

#include "markerless/body/skeleton.h"

namespace markerless {

using JointTransforms = std::vector<Eigen::Isometry3d, Eigen::aligned_allocator<Eigen::Isometry3d>>;

// Fills world_from_joint (resized only if its size differs, so a reused buffer allocates nothing).
void ComputeJointTransforms(const Skeleton& skeleton,
                            const Eigen::Ref<const Eigen::VectorXd>& frame,
                            JointTransforms* world_from_joint);

// World positions of every joint origin.
std::vector<Eigen::Vector3d> ComputeJointPositions(const Skeleton& skeleton,
                                                   const Eigen::Ref<const Eigen::VectorXd>& frame);

// World position of joint's end site (or of its origin when it has none).
Eigen::Vector3d EndSitePosition(const Skeleton& skeleton, const JointTransforms& world_from_joint,
                                int joint);

// The largest distance, over all frames, between the joints of `a` and the corresponding joints
// of `b`: how far two motions of (possibly re-expressed) skeletons differ. The roots correspond
// (ASF renames its root "root"), other joints by name. Each joint's end site is compared too (its
// origin where it has none); in `b` an end site may have moved to a leaf "<joint>_to_end"
// (skeleton_convert.h). InvalidInputError when frame counts differ or `b` lacks a joint of `a`.
double MaxJointPositionDifference(const Skeleton& a, const Motion& motion_a, const Skeleton& b,
                                  const Motion& motion_b);

}  // namespace markerless
