#include "markerless/body/body_proportions.h"

#include <fmt/format.h>

#include <cmath>
#include <vector>

#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skin_binding.h"
#include "markerless/util/error.h"

namespace markerless {

namespace {

// The joints on the path (ancestor, descendant]: the descendant and its ancestors below
// `ancestor`. InvalidInputError when `ancestor` is not above `descendant`.
std::vector<int> PathBelow(const Skeleton& skeleton, int ancestor, int descendant) {
  std::vector<int> path;
  for (int j = descendant; j != ancestor; j = skeleton.joint(j).parent) {
    if (j < 0)
      MARKERLESS_THROW(InvalidInputError, "joint '{}' is not below joint '{}' in the skeleton",
                       skeleton.joint(descendant).name, skeleton.joint(ancestor).name);
    path.push_back(j);
  }
  return path;
}

int LowestCommonAncestor(const Skeleton& skeleton, int a, int b) {
  std::vector<bool> above_a(skeleton.NumJoints(), false);
  for (int j = a; j >= 0; j = skeleton.joint(j).parent) above_a[j] = true;
  for (int j = b; j >= 0; j = skeleton.joint(j).parent)
    if (above_a[j]) return j;
  MARKERLESS_THROW(InvalidInputError, "joints '{}' and '{}' have no common ancestor",
                   skeleton.joint(a).name, skeleton.joint(b).name);
}

}  // namespace

const char* BodySegmentName(BodySegment segment) {
  switch (segment) {
    case BodySegment::kTorso: return "torso";
    case BodySegment::kNeckHead: return "neck_head";
    case BodySegment::kShoulderWidth: return "shoulder_width";
    case BodySegment::kHipWidth: return "hip_width";
    case BodySegment::kUpperArm: return "upper_arm";
    case BodySegment::kForearm: return "forearm";
    case BodySegment::kThigh: return "thigh";
    case BodySegment::kShin: return "shin";
  }
  return "?";
}

SkeletonMeasurements MeasureSkeleton(const Skeleton& skeleton) {
  const EvalJointSet set = MakeEvalJointSet(skeleton);
  JointTransforms world_from_joint;
  ComputeJointTransforms(skeleton, skeleton.RestFrame(), &world_from_joint);
  const std::array<Eigen::Vector3d, kNumEvalJoints> p = EvalJointPositions(set, world_from_joint);
  using J = EvalJoint;
  const auto at = [&](J joint) { return p[static_cast<int>(joint)]; };
  const auto distance = [&](J a, J b) { return (at(a) - at(b)).norm(); };
  const auto mean = [&](J a, J b, J c, J d) { return 0.5 * (distance(a, b) + distance(c, d)); };
  SkeletonMeasurements m;
  m.stature_m = (at(J::kHead) - 0.5 * (at(J::kLeftAnkle) + at(J::kRightAnkle))).norm();
  const auto set_length = [&](BodySegment s, double length) { m.length_m[static_cast<int>(s)] = length; };
  set_length(BodySegment::kTorso, distance(J::kPelvis, J::kThorax));
  set_length(BodySegment::kNeckHead, distance(J::kThorax, J::kHead));
  set_length(BodySegment::kShoulderWidth, distance(J::kLeftShoulder, J::kRightShoulder));
  set_length(BodySegment::kHipWidth, distance(J::kLeftHip, J::kRightHip));
  set_length(BodySegment::kUpperArm,
             mean(J::kLeftShoulder, J::kLeftElbow, J::kRightShoulder, J::kRightElbow));
  set_length(BodySegment::kForearm,
             mean(J::kLeftElbow, J::kLeftWrist, J::kRightElbow, J::kRightWrist));
  set_length(BodySegment::kThigh, mean(J::kLeftHip, J::kLeftKnee, J::kRightHip, J::kRightKnee));
  set_length(BodySegment::kShin, mean(J::kLeftKnee, J::kLeftAnkle, J::kRightKnee, J::kRightAnkle));
  return m;
}

std::string BodyProportions::Check() const {
  if (!(std::isfinite(overall) && overall > 0))
    return fmt::format("the overall scale must be finite and > 0 (got {})", overall);
  for (int s = 0; s < kNumBodySegments; ++s)
    if (!(std::isfinite(segment[s]) && segment[s] > 0))
      return fmt::format("the {} scale must be finite and > 0 (got {})",
                         BodySegmentName(static_cast<BodySegment>(s)), segment[s]);
  return {};
}

Skeleton ScaleSkeleton(const Skeleton& skeleton, const BodyProportions& proportions) {
  if (const std::string why = proportions.Check(); !why.empty())
    MARKERLESS_THROW(InvalidInputError, "body proportions: {}", why);
  // The segments' end joints are the evaluation joints' (each point is its joint's origin, the
  // head's the middle of its bone). InvalidInputError naming a missing one.
  const EvalJointSet eval = MakeEvalJointSet(skeleton);
  const auto joint = [&](EvalJoint j) { return eval.joint[static_cast<int>(j)]; };
  const auto factor = [&](BodySegment s) { return proportions.segment[static_cast<int>(s)]; };
  using J = EvalJoint;
  const int root = joint(J::kPelvis), thorax = joint(J::kThorax), head = joint(J::kHead);
  // offset_scale[j] multiplies joint j's offset; the end sites follow `overall` except the head's.
  std::vector<double> offset_scale(skeleton.NumJoints(), 1.0);
  const auto scale_path = [&](int ancestor, int descendant, double f) {
    for (const int j : PathBelow(skeleton, ancestor, descendant)) offset_scale[j] *= f;
  };
  scale_path(root, thorax, factor(BodySegment::kTorso));
  scale_path(thorax, head, factor(BodySegment::kNeckHead));
  for (const int child : skeleton.Children(head)) offset_scale[child] *= factor(BodySegment::kNeckHead);
  const int hips = LowestCommonAncestor(skeleton, joint(J::kLeftHip), joint(J::kRightHip));
  const int shoulders =
      LowestCommonAncestor(skeleton, joint(J::kLeftShoulder), joint(J::kRightShoulder));
  struct Side {
    J hip, knee, ankle, shoulder, elbow, wrist;
  };
  for (const Side& side : {Side{J::kLeftHip, J::kLeftKnee, J::kLeftAnkle, J::kLeftShoulder,
                                J::kLeftElbow, J::kLeftWrist},
                           Side{J::kRightHip, J::kRightKnee, J::kRightAnkle, J::kRightShoulder,
                                J::kRightElbow, J::kRightWrist}}) {
    scale_path(hips, joint(side.hip), factor(BodySegment::kHipWidth));
    scale_path(joint(side.hip), joint(side.knee), factor(BodySegment::kThigh));
    scale_path(joint(side.knee), joint(side.ankle), factor(BodySegment::kShin));
    scale_path(shoulders, joint(side.shoulder), factor(BodySegment::kShoulderWidth));
    scale_path(joint(side.shoulder), joint(side.elbow), factor(BodySegment::kUpperArm));
    scale_path(joint(side.elbow), joint(side.wrist), factor(BodySegment::kForearm));
  }
  Skeleton scaled = skeleton;
  for (int j = 0; j < scaled.NumJoints(); ++j) {
    Joint& joint = scaled.mutable_joint(j);
    joint.offset_in_parent *= proportions.overall * offset_scale[j];
    if (joint.end_site) {
      const double end_scale = j == head ? factor(BodySegment::kNeckHead) : 1.0;
      *joint.end_site *= proportions.overall * end_scale;
    }
  }
  return scaled;
}

BodyModel ScaleBody(const BodyModel& template_body, const BodyProportions& proportions,
                    double girth) {
  if (!(std::isfinite(girth) && girth > 0))
    MARKERLESS_THROW(InvalidInputError, "body proportions: the girth must be finite and > 0 (got {})",
                     girth);
  SkinBindingOptions binding;
  binding.girth_scale = girth * proportions.overall;
  binding.stretch_leaves = true;
  binding.smoothing_radius_m = 0.0;
  binding.smooth_skin_weights = false;
  BodyModel body = BindSkinToSkeleton(template_body, ScaleSkeleton(template_body.skeleton, proportions),
                                      binding);
  body.name = template_body.name;
  body.layout = template_body.layout;
  body.skin.weights = template_body.skin.weights;
  return body;
}

}  // namespace markerless
