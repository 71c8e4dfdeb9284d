#include "markerless/track/start_poses.h"

#include <array>
#include <utility>
#include <cmath>
#include <numbers>

#include "markerless/body/kinematics.h"
#include "markerless/body/tracking_layout.h"
#include "markerless/util/require.h"

namespace markerless {

namespace {

// Direction weights (forward, left, up). Written for a left limb (lateral weight > 0: outwards);
// a right limb's weights are Mirror'ed (lateral weight negated).
using Weights = Eigen::Vector3d;

struct LimbSpec {
  Weights upper, lower;
};

struct PoseSpec {
  const char* name;
  LimbSpec left_arm, right_arm, left_leg, right_leg;  // right limbs: left weights as written
};

LimbSpec Mirror(const LimbSpec& limb) {
  LimbSpec m = limb;
  m.upper.y() = -m.upper.y();
  m.lower.y() = -m.lower.y();
  return m;
}

// A symmetric pose: the right limbs mirror the left ones.
PoseSpec Symmetric(const char* name, const LimbSpec& arm, const LimbSpec& leg) {
  return {name, arm, Mirror(arm), leg, Mirror(leg)};
}

// The library (file comment). Left limbs' lateral weights are positive outwards.
std::vector<PoseSpec> Library() {
  const LimbSpec arm_down{{0, 0.12, -1}, {0.25, 0.05, -1}};
  const LimbSpec leg_down{{0, 0.06, -1}, {0, 0.03, -1}};
  const LimbSpec arm_forward_swing{{0.4, 0.1, -1}, {0.8, 0.0, -1}};
  const LimbSpec arm_back_swing{{-0.4, 0.1, -1}, {-0.1, 0.05, -1}};
  const LimbSpec leg_forward{{0.45, 0.03, -1}, {0.1, 0.03, -1}};
  const LimbSpec leg_back{{-0.35, 0.03, -1}, {-0.9, 0.03, -1}};
  std::vector<PoseSpec> poses = {
      Symmetric("stand", arm_down, leg_down),
      {"stride_left", arm_back_swing, Mirror(arm_forward_swing), leg_forward, Mirror(leg_back)},
      {"stride_right", arm_forward_swing, Mirror(arm_back_swing), leg_back, Mirror(leg_forward)},
      Symmetric("arms_out", {{0, 1, 0}, {0, 1, 0}}, leg_down),
      Symmetric("arms_up_wide_stance", {{0, 0.35, 1}, {0, 0.2, 1}}, {{0, 0.35, -1}, {0, 0.3, -1}}),
      Symmetric("guard", {{0.3, 0.2, -1}, {0.8, -0.35, 0.6}}, {{0, 0.15, -1}, {0, 0.1, -1}}),
      Symmetric("reach_down", {{0.6, -0.15, -1}, {0.4, -0.3, -1}}, leg_down),
      Symmetric("crouch", {{0.5, 0.1, -1}, {1, 0, -0.3}}, {{1, 0.15, -0.5}, {-0.4, 0.05, -1}}),
      {"kick_left", arm_back_swing, Mirror(arm_forward_swing), {{1, 0, -0.5}, {1, 0, -0.2}},
       Mirror(leg_down)},
      {"kick_right", arm_forward_swing, Mirror(arm_back_swing), leg_down,
       Mirror(LimbSpec{{1, 0, -0.5}, {1, 0, -0.2}})},
      Symmetric("arms_diagonal_wide_stance", {{0, 1, -0.6}, {0, 1, -0.4}},
                {{0, 0.3, -1}, {0, 0.25, -1}}),
  };
  return poses;
}

struct BodyFrame {
  EvalJointSet eval_set;
  std::array<Eigen::Vector3d, kNumEvalJoints> p;  // evaluation joints at the reference
  Eigen::Vector3d forward, left, up;
  Eigen::Vector3d Direction(const Weights& w) const {
    return (w.x() * forward + w.y() * left + w.z() * up).normalized();
  }
};

struct Limb {
  EvalJoint base, middle, end;
};
constexpr std::array<Limb, 4> kLimbs = {
    Limb{EvalJoint::kLeftShoulder, EvalJoint::kLeftElbow, EvalJoint::kLeftWrist},
    Limb{EvalJoint::kRightShoulder, EvalJoint::kRightElbow, EvalJoint::kRightWrist},
    Limb{EvalJoint::kLeftHip, EvalJoint::kLeftKnee, EvalJoint::kLeftAnkle},
    Limb{EvalJoint::kRightHip, EvalJoint::kRightKnee, EvalJoint::kRightAnkle}};

BodyFrame MakeBodyFrame(const Skeleton& skeleton, const DofLayout& layout,
                        const Eigen::VectorXd& reference) {
  BodyFrame frame;
  frame.eval_set = MakeEvalJointSet(skeleton);
  JointTransforms world_from_joint;
  ComputeJointTransforms(skeleton, layout.FrameFromState(reference), &world_from_joint);
  frame.p = EvalJointPositions(frame.eval_set, world_from_joint);
  const auto at = [&](EvalJoint joint) { return frame.p[static_cast<int>(joint)]; };
  const Eigen::Vector3d spine = at(EvalJoint::kThorax) - at(EvalJoint::kPelvis);
  const Eigen::Vector3d hips = at(EvalJoint::kLeftHip) - at(EvalJoint::kRightHip);
  MARKERLESS_REQUIRE(spine.norm() > 1e-3 && hips.norm() > 1e-3,
                     "the skeleton's pelvis and thorax, or its hips, coincide: it is not humanoid "
                     "enough for the first-pose search");
  frame.up = spine.normalized();
  const Eigen::Vector3d lateral = hips - hips.dot(frame.up) * frame.up;
  MARKERLESS_REQUIRE(lateral.norm() > 1e-3,
                     "the skeleton's hips lie along its spine: it is not humanoid enough for the "
                     "first-pose search");
  frame.left = lateral.normalized();
  frame.forward = frame.left.cross(frame.up);
  return frame;
}

// Sets free[d] for the limb's DOFs: those of the joints from the end joint's parent up to the
// base joint (e.g. elbow and shoulder; a clavicle above the shoulder stays).
void FreeLimbDofs(const Skeleton& skeleton, const DofLayout& layout, const EvalJointSet& eval_set,
                  const Limb& limb, std::vector<char>* free) {
  const int base_joint = eval_set.joint[static_cast<int>(limb.base)];
  const int end_joint = eval_set.joint[static_cast<int>(limb.end)];
  for (int j = skeleton.joint(end_joint).parent; j >= 0; j = skeleton.joint(j).parent) {
    for (int d = 0; d < layout.Size(); ++d)
      if (layout.dofs[d].joint == j) (*free)[d] = 1;
    if (j == base_joint) break;
  }
}

// Targets with limb k's middle and end joints moved along directions a, b (unit, world).
void PlaceLimb(const BodyFrame& frame, int k, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
               std::array<Eigen::Vector3d, kNumEvalJoints>* target) {
  const Limb& limb = kLimbs[k];
  const auto at = [&](EvalJoint joint) { return frame.p[static_cast<int>(joint)]; };
  const double upper = (at(limb.middle) - at(limb.base)).norm();
  const double lower = (at(limb.end) - at(limb.middle)).norm();
  const Eigen::Vector3d middle = at(limb.base) + upper * a;
  (*target)[static_cast<int>(limb.middle)] = middle;
  (*target)[static_cast<int>(limb.end)] = middle + lower * b;
}

}  // namespace

std::vector<Eigen::VectorXd> MakeLimbConfigurations(const Skeleton& skeleton,
                                                    const DofLayout& layout,
                                                    const Eigen::VectorXd& reference, int limb) {
  MARKERLESS_REQUIRE(limb >= 0 && limb < 4, "limb {} is not 0..3", limb);
  const BodyFrame frame = MakeBodyFrame(skeleton, layout, reference);
  std::vector<Eigen::Vector3d> directions;
  for (int f = -1; f <= 1; ++f)
    for (int l = -1; l <= 1; ++l)
      for (int u = -1; u <= 1; ++u)
        if (f != 0 || l != 0 || u != 0) directions.push_back(frame.Direction(Weights(f, l, u)));
  const double min_cos = std::cos(150.0 * std::numbers::pi / 180.0);
  // Only the limb's DOFs move.
  StateFitOptions fit{.max_iterations = 20};
  fit.free_dofs.assign(layout.Size(), 0);
  FreeLimbDofs(skeleton, layout, frame.eval_set, kLimbs[limb], &fit.free_dofs);
  std::vector<Eigen::VectorXd> states;
  for (const Eigen::Vector3d& a : directions)
    for (const Eigen::Vector3d& b : directions) {
      if (a.dot(b) < min_cos) continue;
      std::array<Eigen::Vector3d, kNumEvalJoints> target = frame.p;
      PlaceLimb(frame, limb, a, b, &target);
      states.push_back(
          FitStateToPositions(skeleton, layout, frame.eval_set, target, reference, fit));
    }
  return states;
}

Eigen::VectorXd SwapLimbPair(const Skeleton& skeleton, const DofLayout& layout,
                             const Eigen::VectorXd& state, int pair) {
  MARKERLESS_REQUIRE(pair == 0 || pair == 1, "limb pair {} is not 0 (legs) or 1 (arms)", pair);
  const BodyFrame frame = MakeBodyFrame(skeleton, layout, state);
  const Eigen::Vector3d pelvis = frame.p[static_cast<int>(EvalJoint::kPelvis)];
  const auto reflect = [&](const Eigen::Vector3d& x) {
    return x - 2.0 * (x - pelvis).dot(frame.left) * frame.left;
  };
  const Limb& left = kLimbs[pair == 0 ? 2 : 0];
  const Limb& right = kLimbs[pair == 0 ? 3 : 1];
  std::array<Eigen::Vector3d, kNumEvalJoints> target = frame.p;
  for (const auto& [a, b] : {std::pair{left.middle, right.middle}, std::pair{left.end, right.end}}) {
    target[static_cast<int>(a)] = reflect(frame.p[static_cast<int>(b)]);
    target[static_cast<int>(b)] = reflect(frame.p[static_cast<int>(a)]);
  }
  StateFitOptions fit{.max_iterations = 30};
  fit.free_dofs.assign(layout.Size(), 0);
  for (const Limb& limb : {left, right})
    FreeLimbDofs(skeleton, layout, frame.eval_set, limb, &fit.free_dofs);
  return FitStateToPositions(skeleton, layout, frame.eval_set, target, state, fit);
}

std::vector<StartPose> MakeStartPoses(const Skeleton& skeleton, const DofLayout& layout,
                                      const Eigen::VectorXd& reference) {
  const BodyFrame frame = MakeBodyFrame(skeleton, layout, reference);
  std::vector<StartPose> poses;
  for (const PoseSpec& spec : Library()) {
    const std::array<const LimbSpec*, 4> specs = {&spec.left_arm, &spec.right_arm, &spec.left_leg,
                                                  &spec.right_leg};
    std::array<Eigen::Vector3d, kNumEvalJoints> target = frame.p;
    for (int k = 0; k < 4; ++k)
      PlaceLimb(frame, k, frame.Direction(specs[k]->upper), frame.Direction(specs[k]->lower),
                &target);
    StartPose pose;
    pose.name = spec.name;
    StateFitSummary summary;
    pose.state = FitStateToPositions(skeleton, layout, frame.eval_set, target, reference,
                                     StateFitOptions{.max_iterations = 60}, &summary);
    pose.fit_error_m = summary.final_mean_error_m;
    poses.push_back(std::move(pose));
  }
  return poses;
}

}  // namespace markerless
