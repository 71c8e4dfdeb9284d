// A person's proportions: the lengths `eval` compares, measured on a skeleton, and a skeleton
// re-scaled segment by segment (what `fit-body` searches).
//
// Segments, between the HumanEva evaluation joints of joint_map.h (rest pose, metres):
//   torso           pelvis - thorax
//   neck_head       thorax - head (centre)
//   shoulder_width  l_shoulder - r_shoulder
//   hip_width       l_hip - r_hip
//   upper_arm       shoulder - elbow    (mean of left and right)
//   forearm         elbow - wrist       (mean)
//   thigh           hip - knee          (mean)
//   shin            knee - ankle        (mean)
// and the standing height `stature`: |head - mid-ankle| in the rest pose (legs straight in the
// rest poses the project reads: T-poses and identity-rest BVH), i.e. stature without the ankle
// height and the top half of the head (they belong to the skin, BodyModel).
//
// Scaling (ScaleSkeleton): every joint offset and end site is multiplied by `overall`, then a
// segment's factor multiplies the offsets of the joints that carry it: for a segment from joint A
// to its descendant B, the offsets of the joints on the path (A, B] (B and its ancestors below A);
// for the widths, the path from the two sides' lowest common ancestor to each side (CMU: the
// hip joint and femur offsets; the clavicle and humerus offsets); the torso, the path from the
// pelvis to the thorax joint (the shoulders ride on it); neck_head, the path from the thorax to
// the head joint and the head's own bone (its end site or children). Left and right share one
// factor. Hands, feet and toes only follow `overall`. Joint frames, channels and limits are kept,
// so motions and tracking layouts of the template apply unchanged.
#pragma once

#include <array>
#include <string>

#include "markerless/body/body_model.h"
#include "markerless/body/skeleton.h"

namespace markerless {

enum class BodySegment {
  kTorso, kNeckHead, kShoulderWidth, kHipWidth, kUpperArm, kForearm, kThigh, kShin
};
constexpr int kNumBodySegments = 8;

// "torso", "neck_head", "shoulder_width", "hip_width", "upper_arm", "forearm", "thigh", "shin".
const char* BodySegmentName(BodySegment segment);

struct SkeletonMeasurements {
  double stature_m = 0.0;                            // |head - mid-ankle| at rest
  std::array<double, kNumBodySegments> length_m{};   // indexed by BodySegment
};

// The measurements of a skeleton (see the file comment). InvalidInputError naming the missing
// evaluation joint when the skeleton lacks one.
SkeletonMeasurements MeasureSkeleton(const Skeleton& skeleton);

// Scale factors relative to a template skeleton (1 = unchanged).
struct BodyProportions {
  double overall = 1.0;
  std::array<double, kNumBodySegments> segment{1, 1, 1, 1, 1, 1, 1, 1};

  // Empty when every factor is finite and > 0, else what is wrong.
  std::string Check() const;
};

// The template with its offsets scaled (see the file comment). InvalidInputError for bad factors
// or a skeleton whose joints cannot be named (joint_map.h) or lack an evaluation joint.
Skeleton ScaleSkeleton(const Skeleton& skeleton, const BodyProportions& proportions);

// A body of other proportions: the template's skeleton scaled (ScaleSkeleton) and its skin
// carried along bone by bone (BindSkinToSkeleton onto the scaled skeleton, skin_binding.h, with
// the leaf bones stretched to the scaled end sites and no weight smoothing: the template's skin
// is already bound to this very skeleton). Cross-sections scale by girth x proportions.overall.
// Name, tracking layout and skin weights are the template's. InvalidInputError as ScaleSkeleton
// and for a girth that is not finite and > 0.
BodyModel ScaleBody(const BodyModel& template_body, const BodyProportions& proportions,
                    double girth = 1.0);

}  // namespace markerless
