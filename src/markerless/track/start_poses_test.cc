#include "markerless/track/start_poses.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <string>
#include <vector>

#include "markerless/body/dof_layout.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skeleton.h"
#include "markerless/body/tracking_layout.h"
#include "markerless/util/error.h"

namespace markerless {
namespace {

struct Humanoid {
  Humanoid()
      : skeleton(MakeSampleHumanoid()),
        layout(MakeTrackingLayout(skeleton)),
        eval(MakeEvalJointSet(skeleton)),
        rest(layout.SelectState(layout.base_frame)) {}
  std::array<Eigen::Vector3d, kNumEvalJoints> Joints(const Eigen::VectorXd& state) const {
    JointTransforms transforms;
    ComputeJointTransforms(skeleton, layout.FrameFromState(state), &transforms);
    return EvalJointPositions(eval, transforms);
  }
  Skeleton skeleton;
  DofLayout layout;
  EvalJointSet eval;
  Eigen::VectorXd rest;
};

Eigen::Vector3d At(const std::array<Eigen::Vector3d, kNumEvalJoints>& p, EvalJoint joint) {
  return p[static_cast<int>(joint)];
}

TEST(StartPoses, LibraryPosesPlaceTheLimbsWhereTheirNamesSay) {
  const Humanoid h;
  const std::vector<StartPose> poses = MakeStartPoses(h.skeleton, h.layout, h.rest);
  ASSERT_GE(poses.size(), 8u);
  EXPECT_EQ(poses.front().name, "stand");
  for (const StartPose& pose : poses) {
    EXPECT_NO_THROW(h.layout.CheckState(pose.state)) << pose.name;
    EXPECT_LT(pose.fit_error_m, 0.03) << pose.name;
  }
  const auto find = [&](const std::string& name) {
    for (const StartPose& pose : poses)
      if (pose.name == name) return h.Joints(pose.state);
    ADD_FAILURE() << "no pose " << name;
    return h.Joints(h.rest);
  };
  // The sample humanoid stands along +Y.
  const auto stand = find("stand");
  for (EvalJoint wrist : {EvalJoint::kLeftWrist, EvalJoint::kRightWrist})
    EXPECT_LT(At(stand, wrist).y(), At(stand, EvalJoint::kPelvis).y() + 0.1);
  const auto up = find("arms_up_wide_stance");
  for (EvalJoint wrist : {EvalJoint::kLeftWrist, EvalJoint::kRightWrist})
    EXPECT_GT(At(up, wrist).y(), At(up, EvalJoint::kHead).y());
  const auto out = find("arms_out");
  EXPECT_NEAR(At(out, EvalJoint::kLeftWrist).y(), At(out, EvalJoint::kLeftShoulder).y(), 0.05);
  // A stride puts one ankle in front of the other along the body's forward direction.
  const auto stride = find("stride_left");
  const Eigen::Vector3d left = At(stride, EvalJoint::kLeftHip) - At(stride, EvalJoint::kRightHip);
  const Eigen::Vector3d forward = left.cross(Eigen::Vector3d::UnitY()).normalized();
  EXPECT_GT(forward.dot(At(stride, EvalJoint::kLeftAnkle) - At(stride, EvalJoint::kRightAnkle)),
            0.3);
}

TEST(StartPoses, LimbConfigurationsMoveOnlyThatLimbAndCoverItsReach) {
  const Humanoid h;
  for (int limb = 0; limb < 4; ++limb) {
    const std::vector<Eigen::VectorXd> states =
        MakeLimbConfigurations(h.skeleton, h.layout, h.rest, limb);
    ASSERT_GT(states.size(), 400u) << limb;
    const EvalJoint middle = std::array{EvalJoint::kLeftElbow, EvalJoint::kRightElbow,
                                        EvalJoint::kLeftKnee, EvalJoint::kRightKnee}[limb];
    const EvalJoint base = std::array{EvalJoint::kLeftShoulder, EvalJoint::kRightShoulder,
                                      EvalJoint::kLeftHip, EvalJoint::kRightHip}[limb];
    const auto rest = h.Joints(h.rest);
    // Upper-segment directions reached: at least 12 clearly different ones (the 26 grid
    // directions less what the joint limits forbid).
    std::vector<Eigen::Vector3d> reached;
    for (const Eigen::VectorXd& state : states) {
      const auto p = h.Joints(state);
      // Other limbs and the torso stay.
      for (EvalJoint fixed : {EvalJoint::kPelvis, EvalJoint::kThorax, EvalJoint::kHead, base})
        EXPECT_LT((At(p, fixed) - At(rest, fixed)).norm(), 1e-9);
      const Eigen::Vector3d d = (At(p, middle) - At(p, base)).normalized();
      bool seen = false;
      for (const Eigen::Vector3d& r : reached) seen |= r.dot(d) > 0.9;
      if (!seen) reached.push_back(d);
    }
    EXPECT_GE(reached.size(), 12u) << limb;
  }
  EXPECT_THROW(MakeLimbConfigurations(h.skeleton, h.layout, h.rest, 4), InvalidInputError);
}

TEST(StartPoses, SwappingTheLegsOfAStrideGivesTheOtherStride) {
  const Humanoid h;
  const std::vector<StartPose> poses = MakeStartPoses(h.skeleton, h.layout, h.rest);
  const auto named = [&](const std::string& name) {
    for (const StartPose& pose : poses)
      if (pose.name == name) return pose.state;
    ADD_FAILURE() << "no pose " << name;
    return h.rest;
  };
  const auto swapped = h.Joints(SwapLimbPair(h.skeleton, h.layout, named("stride_left"), 0));
  const auto other = h.Joints(named("stride_right"));
  const auto left = h.Joints(named("stride_left"));
  double worst = 0;
  for (EvalJoint joint : {EvalJoint::kLeftKnee, EvalJoint::kLeftAnkle, EvalJoint::kRightKnee,
                          EvalJoint::kRightAnkle})
    worst = std::max(worst, (At(swapped, joint) - At(other, joint)).norm());
  std::printf("legs swapped: worst knee/ankle %.1f mm from the other stride (strides %.0f mm apart)\n",
              1e3 * worst, 1e3 * (At(left, EvalJoint::kLeftAnkle) - At(other, EvalJoint::kLeftAnkle)).norm());
  EXPECT_LT(worst, 0.03);
  // The arms stay.
  EXPECT_LT((At(swapped, EvalJoint::kLeftWrist) - At(left, EvalJoint::kLeftWrist)).norm(), 1e-9);
  EXPECT_THROW(SwapLimbPair(h.skeleton, h.layout, h.rest, 2), InvalidInputError);
}

TEST(StartPoses, NonHumanoidSkeletonIsAClearError) {
  Skeleton chain;
  Joint root;
  root.name = "root";
  root.channels = {DofType::kTx, DofType::kTy, DofType::kTz, DofType::kRx, DofType::kRy,
                   DofType::kRz};
  chain.AddJoint(root);
  Joint link;
  link.name = "link";
  link.parent = 0;
  link.offset_in_parent = Eigen::Vector3d(0, 0.5, 0);
  link.channels = {DofType::kRx};
  chain.AddJoint(link);
  const DofLayout layout = AllChannelsLayout(chain);
  EXPECT_THROW(MakeStartPoses(chain, layout, layout.SelectState(layout.base_frame)),
               InvalidInputError);
}

}  // namespace
}  // namespace markerless
