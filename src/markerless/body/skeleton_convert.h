// Conversions between skeleton conventions that keep every joint's world position at every frame.
//
// BVH has no rest rotations (every joint frame is parallel to the world at rest) and three
// rotation channels per animated joint; ASF can only express skeletons whose joints have one bone
// tip each (all children of a joint start at the same point) and whose root children start at the
// root. These functions re-express a skeleton and its motion in those conventions. No I/O.
// Units as in skeleton.h: metres and radians.
#pragma once

#include <utility>
#include <vector>

#include "markerless/body/skeleton.h"
#include "markerless/geometry/rotation.h"

namespace markerless {

struct SkeletonMotion {
  Skeleton skeleton;
  Motion motion;
};

// Same joint world positions (and end sites) at every frame, but every joint's rest rotation is
// identity (BVH's convention). With G_j = world_from_joint_rest of joint j (G of the root's parent
// = I):
//   offsets      o'_j = G_parent o_j,  end sites e'_j = G_j e_j,
//   rotations    R'_j(q') = G_j R_j(q) G_j^-1, decomposed in `order` (angles kept continuous
//                from frame to frame: the nearest of the two Euler solutions, unwrapped by 2 pi),
//   translations t'_j = G_parent t_j.
// Joints with any rotation channel get three rotation channels, listed in `order`; joints without
// keep none. Translation channels are kept as they are where G_parent = I, else all three are
// created. Limits cannot be kept for re-expressed channels and become unbounded; where G_j = I and
// the values carry over unchanged (same order, or a single rotation channel) the limits are kept
// and added rotation channels get [0, 0], since the joint could not turn about those axes.
// The motion's frame time is kept.
SkeletonMotion ToIdentityRest(const Skeleton& skeleton, const Motion& motion,
                              EulerOrder order = EulerOrder::ZYX());

// Inserts channel-less connector joints so that every joint's children share one offset (the
// offset most children share; the root's children: zero) — what an ASF file can express. A
// connector sits at the joint's shared tip, with identity rest rotation, and carries the children
// that start elsewhere; it is named "<parent>_to_<child>" after its first child (a number is
// appended if that name is taken). The end site of the root or of a joint with children (ASF has
// one bone vector per joint) moves to a new channel-less leaf connector "<joint>_to_end" at the
// tip. Channels and frames are unchanged (connectors have no channels), so the motion is returned
// as it is. Rest rotations and names are kept: see IsAsfCompatible (io/asf_amc.h) for the other
// conditions (e.g. ToIdentityRest first for translation channels under a rest rotation).
SkeletonMotion ToAsfCompatible(const Skeleton& skeleton, const Motion& motion);

// A hinge joint to align (AlignHingeAxes): its index and its anatomical flexion axis, a unit
// vector in world at the rest pose (tracking_layout.h: AnatomicalHingeAxes).
struct HingeAxis {
  int joint = -1;
  Eigen::Vector3d axis_in_world = Eigen::Vector3d::UnitX();
};

// Same joint world positions (and end sites) at every frame, with a rest rotation B at each given
// hinge joint j such that one of its rotation channels turns about the hinge axis exactly:
// channel k, the one whose rest axis is closest to the hinge axis a (largest |cos|), and B the
// shortest-arc rotation taking e_k onto s a_j (a_j = a in the joint's rest frame, s = +-1 the
// sign of cos), so that the other channels move as little as they can. With B:
//   joint j      parent_from_joint_rest' = parent_from_joint_rest B,
//                R'(q') = B^-1 R(q) B, decomposed in the joint's rotation order (angles kept
//                continuous from frame to frame, as ToIdentityRest does),
//   children c   offset' = B^-1 offset, parent_from_joint_rest' = B^-1 parent_from_joint_rest,
//   end site     e' = B^-1 e.
// So a hinge motion about a (elbow or knee flexion) is one channel's value. Channels are kept
// (names, order, types); the re-expressed rotation channels of an aligned joint become unbounded.
// A joint is left as it is when its closest channel is already within 1e-9 rad of the axis,
// when it has fewer than 3 rotation channels (no rotation can be re-expressed in fewer), or when a
// child has translation channels (they would need re-expressing in B). `aligned` (optional)
// receives the joints changed and, for each, the angle [rad] between the axis and its closest
// channel before.
SkeletonMotion AlignHingeAxes(const Skeleton& skeleton, const Motion& motion,
                              const std::vector<HingeAxis>& hinges,
                              std::vector<std::pair<int, double>>* aligned = nullptr);

// True when every joint's rest rotation is the identity to within `tolerance` (max abs entry of
// R - I).
bool HasIdentityRest(const Skeleton& skeleton, double tolerance = 1e-12);

}  // namespace markerless
