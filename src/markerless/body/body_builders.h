// Built-in skinned bodies made from a skeleton alone: the classic cylinder (truncated cone) body
// and a smooth procedural body.
//
// Frames and units: the skeleton's world frame at its rest pose (all channels zero), metres. Both
// bodies are bound at the rest pose (bind_frame = RestFrame()) with layout =
// AllChannelsLayout(skeleton); triangles are counter-clockwise seen from outside (body_model.h).
//
// Bones: joint j's bones run from its origin to each of its bone tips (Skeleton::BoneTips: the
// children's origins and the end site); tips that coincide are taken once and bones shorter than
// 1e-6 m are skipped. A bone's thickness comes from its body part (BodyPartOfJoint: the
// canonical joint name of joint_map.h when it has one, else keywords of the joint's own name);
// joints of no known part get radii from their bone length. Radii are given for a 1.75 m adult
// and scaled by height / 1.75.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "markerless/body/body_model.h"
#include "markerless/body/skeleton.h"

namespace markerless {

enum class BodyPart {
  kPelvis, kTorso, kChest, kNeck, kHead, kClavicle, kUpperArm, kForearm, kHand, kFingers,
  kThigh, kShank, kFoot, kToes, kUnknown
};
const char* BodyPartName(BodyPart part);

// The body part whose bones start at `joint` (e.g. the thigh starts at the hip joint).
BodyPart BodyPartOfJoint(const Skeleton& skeleton, int joint);

// Radii [m] at the start (joint) and end (tip) of a bone, per body part, for a 1.75 m adult.
struct BoneRadius {
  double start = 0.05;
  double end = 0.05;
};
struct BodyPartRadii {
  BoneRadius pelvis = {0.11, 0.11};
  BoneRadius torso = {0.12, 0.13};     // lumbar spine bones (circular cross-section)
  BoneRadius chest = {0.13, 0.085};    // thoracic spine bones, narrowing to the neck
  BoneRadius neck = {0.055, 0.05};
  double head = 0.09;                  // head ellipsoid: this radius across the head bone,
                                       // max(0.55 * bone length, this) along it
  BoneRadius clavicle = {0.06, 0.055};
  BoneRadius upper_arm = {0.05, 0.04};
  BoneRadius forearm = {0.04, 0.03};
  BoneRadius hand = {0.03, 0.025};
  BoneRadius fingers = {0.012, 0.01};
  BoneRadius thigh = {0.075, 0.055};
  BoneRadius shank = {0.055, 0.04};
  BoneRadius foot = {0.04, 0.035};
  BoneRadius toes = {0.03, 0.025};
  double unknown_per_length = 0.2;     // unknown part: radius = this * bone length,
  double unknown_min = 0.01;           // clamped to [unknown_min, unknown_max] (scaled by height)
  double unknown_max = 0.08;
  bool Check() const;                  // true when every radius is finite and > 0
};

// One bone of the body at the rest pose, in world coordinates.
struct BoneSegment {
  int joint = -1;               // the joint whose frame the bone moves with
  BodyPart part = BodyPart::kUnknown;
  Eigen::Vector3d start = Eigen::Vector3d::Zero();  // [m] joint origin
  Eigen::Vector3d end = Eigen::Vector3d::Zero();    // [m] bone tip
  double start_radius = 0.0;    // [m]
  double end_radius = 0.0;      // [m]
  // Head bones: an ellipsoid centred on the bone's midpoint with semi-axis `head_half_length`
  // along the bone and start_radius (== end_radius) across it; 0 for other parts.
  double head_half_length = 0.0;
};

// Height of a skeleton [m]: the largest extent of the axis-aligned box around its rest-pose joint
// origins and end sites (a T- or A-pose body's stature).
double SkeletonHeight(const Skeleton& skeleton);

// The bones of `skeleton` with their radii; height_m <= 0 uses SkeletonHeight.
std::vector<BoneSegment> MakeBoneSegments(const Skeleton& skeleton, const BodyPartRadii& radii = {},
                                          double height_m = 0.0);

struct CylinderBodyOptions {
  BodyPartRadii radii;      // per body part, for a 1.75 m adult
  double height_m = 0.0;    // stature the radii are scaled to; <= 0: SkeletonHeight(skeleton)
  int sides = 12;           // vertices around each cone (>= 3)
  bool caps = true;         // close each cone with a fan at both ends
  int head_rings = 8;       // latitude bands of the head ellipsoid (>= 2)
  bool Check() const;       // true when the fields are in range
};

// The classic baseline: one truncated cone per bone (from a joint to each bone tip), rigidly
// weighted (weight 1) to its joint, closed with caps; the head bone is an ellipsoid; the torso is
// the cones of the spine bones. All pieces in one mesh (each piece closed, pieces overlap).
// Throws InvalidInputError for bad options or a skeleton without any bone.
BodyModel MakeCylinderBody(const Skeleton& skeleton, const CylinderBodyOptions& options = {});

struct ProceduralBodyOptions {
  double voxel_size_m = 0.015;      // marching-cubes cell [m] (0.015: ~11k vertices for an adult,
                                    // 0.0135: ~13k, 0.057: ~740)
  BodyPartRadii radii;              // per body part, for a 1.75 m adult
  double height_m = 0.0;            // stature the radii are scaled to; <= 0: SkeletonHeight
  double blend_radius_m = 0.03;     // smooth-min width k where bones meet (scaled by height)
  double weight_falloff_m = 0.08;   // skin-weight band: a bone whose distance exceeds the
                                    // nearest bone's by this much gets no weight (scaled)...
  double weight_falloff_per_radius = 1.5;  // ...or by this many times its mean radius if more
  double weight_blur_radius_m = 0.04;  // spatial blur of the weights over the surface (scaled;
                                       // 0: none)
  int max_influences = 4;           // joints per vertex (>= 1)
  int weight_joint_hops = 0;        // joints within this many tree edges of a vertex's nearest
                                    // bone's joint may weight it fully (see below)
  bool Check() const;               // true when the fields are in range
};

// A smooth closed surface around the bones from the skeleton alone: the zero level set of
//   f(p) = smin_k over bones b of d_b(p),   smin_k(a, b) = min(a, b) - h^2 k / 4,
//   h = max(k - |a - b|, 0) / k   (polynomial smooth minimum),
// with d_b the signed distance to the bone's round cone (the convex hull of the spheres at its
// ends; the head: the capsule around its ellipsoid), polygonised by marching cubes at the rest
// pose (watertight 2-manifold, outward oriented). Skin weights by distance to the bones, with
// x_b = (d_b - d_min) / falloff and phi(x) = (1 - x)^2 for x < 1, else 0:
//   w_b = phi(x_b) * max(phi(x_b), max of phi(x_a) over bones a of joints within
//                        weight_joint_hops tree edges of b's joint);
// falloff = max(weight_falloff_m, weight_falloff_per_radius * mean radius of b). A joint takes
// the largest w_b of its bones (a channel-less joint's bones weight its nearest ancestor with
// channels, which moves identically); the field is blurred over the surface points within
// rho = weight_blur_radius_m (kernel (1 - r^2/rho^2)^2); the max_influences largest weights are
// kept minus the next largest (continuous where ranks swap) and normalised. Every step is
// continuous in the vertex position, so posing does not tear the surface.
// Throws InvalidInputError for bad options or a skeleton without any bone.
BodyModel MakeProceduralBody(const Skeleton& skeleton, const ProceduralBodyOptions& options = {});

}  // namespace markerless
