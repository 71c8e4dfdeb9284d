#include "markerless/body/body_proportions.h"

#include <fmt/format.h>

#include <cmath>
#include <optional>
#include <vector>

#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skin_binding.h"
#include "markerless/util/error.h"

namespace markerless {

namespace {

constexpr int kLeft = 0, kRight = 1;

// Joint index of a canonical joint; InvalidInputError naming it when absent.
int RequireJoint(const Skeleton& skeleton, const char* canonical) {
  const std::optional<int> joint = FindJointByCanonicalName(skeleton, canonical);
  if (!joint)
    MARKERLESS_THROW(InvalidInputError,
                     "the skeleton has no joint for '{}' (H-Anim name), which its proportions need",
                     canonical);
  return *joint;
}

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

int ThoraxJoint(const Skeleton& skeleton) {
  if (const std::optional<int> j = FindJointByCanonicalName(skeleton, "vc7")) return *j;
  return RequireJoint(skeleton, "vc4");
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
  MakeEvalJointSet(skeleton);  // names the missing evaluation joint, if any
  const auto factor = [&](BodySegment s) { return proportions.segment[static_cast<int>(s)]; };
  const int root = RequireJoint(skeleton, "humanoid_root");
  const int thorax = ThoraxJoint(skeleton);
  const int head = RequireJoint(skeleton, "skullbase");
  const std::array<const char*, 2> hip = {"l_hip", "r_hip"}, knee = {"l_knee", "r_knee"},
                                   ankle = {"l_ankle", "r_ankle"},
                                   shoulder = {"l_shoulder", "r_shoulder"},
                                   elbow = {"l_elbow", "r_elbow"}, wrist = {"l_wrist", "r_wrist"};
  // offset_scale[j] multiplies joint j's offset; the end sites follow `overall` except the head's.
  std::vector<double> offset_scale(skeleton.NumJoints(), 1.0);
  const auto scale_path = [&](int ancestor, int descendant, double f) {
    for (const int j : PathBelow(skeleton, ancestor, descendant)) offset_scale[j] *= f;
  };
  scale_path(root, thorax, factor(BodySegment::kTorso));
  scale_path(thorax, head, factor(BodySegment::kNeckHead));
  for (const int child : skeleton.Children(head)) offset_scale[child] *= factor(BodySegment::kNeckHead);
  const int hips = LowestCommonAncestor(skeleton, RequireJoint(skeleton, hip[kLeft]),
                                        RequireJoint(skeleton, hip[kRight]));
  const int shoulders = LowestCommonAncestor(skeleton, RequireJoint(skeleton, shoulder[kLeft]),
                                             RequireJoint(skeleton, shoulder[kRight]));
  for (const int side : {kLeft, kRight}) {
    const int h = RequireJoint(skeleton, hip[side]), k = RequireJoint(skeleton, knee[side]);
    const int a = RequireJoint(skeleton, ankle[side]);
    const int s = RequireJoint(skeleton, shoulder[side]), e = RequireJoint(skeleton, elbow[side]);
    const int w = RequireJoint(skeleton, wrist[side]);
    scale_path(hips, h, factor(BodySegment::kHipWidth));
    scale_path(h, k, factor(BodySegment::kThigh));
    scale_path(k, a, factor(BodySegment::kShin));
    scale_path(shoulders, s, factor(BodySegment::kShoulderWidth));
    scale_path(s, e, factor(BodySegment::kUpperArm));
    scale_path(e, w, factor(BodySegment::kForearm));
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
