#include "markerless/track/state_corruption.h"

#include <Eigen/Geometry>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <numbers>

#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/tracking_layout.h"
#include "markerless/util/error.h"

namespace markerless {
namespace {

struct Posed {
  Skeleton skeleton = MakeSampleHumanoid();
  DofLayout layout = MakeTrackingLayout(skeleton);
  Eigen::VectorXd state = layout.SelectState(MakeWalkMotion(skeleton).Frame(12));
  JointTransforms Transforms(const Eigen::VectorXd& x) const {
    JointTransforms transforms;
    ComputeJointTransforms(skeleton, layout.FrameFromState(x), &transforms);
    return transforms;
  }
  int Joint(const char* canonical) const { return *FindJointByCanonicalName(skeleton, canonical); }
};

TEST(CorruptState, HeadingTurnsTheWholeBodyByHalfATurnAboutUp) {
  const Posed p;
  const Eigen::Vector3d up(0, 1, 0);  // the sample humanoid's world
  const Eigen::VectorXd wrong = CorruptState(p.skeleton, p.layout, p.state, StateCorruption::kHeading, up);
  p.layout.CheckState(wrong);
  const JointTransforms before = p.Transforms(p.state), after = p.Transforms(wrong);
  const Eigen::Vector3d root = before[0].translation();
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(std::numbers::pi, up).toRotationMatrix();
  for (int j = 0; j < p.skeleton.NumJoints(); ++j) {
    const Eigen::Vector3d expected = root + turn * (before[j].translation() - root);
    EXPECT_LT((after[j].translation() - expected).norm(), 1e-9) << p.skeleton.joint(j).name;
  }
  // The hips swapped sides: a real corruption, not a no-op.
  EXPECT_GT((after[p.Joint("l_hip")].translation() - before[p.Joint("l_hip")].translation()).norm(),
            0.1);
}

TEST(CorruptState, ALimbMovesItsEndAndNothingElse) {
  const Posed p;
  for (const auto& [corruption, end, other] :
       {std::tuple{StateCorruption::kLeftArm, "l_wrist", "r_wrist"},
        std::tuple{StateCorruption::kRightArm, "r_wrist", "l_wrist"},
        std::tuple{StateCorruption::kLeftLeg, "l_ankle", "r_ankle"},
        std::tuple{StateCorruption::kRightLeg, "r_ankle", "l_ankle"}}) {
    const Eigen::VectorXd wrong =
        CorruptState(p.skeleton, p.layout, p.state, corruption, Eigen::Vector3d::UnitY());
    p.layout.CheckState(wrong);
    const JointTransforms before = p.Transforms(p.state), after = p.Transforms(wrong);
    const char* name = StateCorruptionName(corruption);
    EXPECT_GT((after[p.Joint(end)].translation() - before[p.Joint(end)].translation()).norm(), 0.2)
        << name;
    EXPECT_LT((after[p.Joint(other)].translation() - before[p.Joint(other)].translation()).norm(),
              1e-12)
        << name;
    EXPECT_LT((after[p.Joint("skullbase")].translation() -
               before[p.Joint("skullbase")].translation())
                  .norm(),
              1e-12)
        << name;
  }
}

TEST(CorruptState, NamesRoundTripAndBadInputIsAnError) {
  for (const StateCorruption c : {StateCorruption::kHeading, StateCorruption::kLeftArm,
                                  StateCorruption::kRightArm, StateCorruption::kLeftLeg,
                                  StateCorruption::kRightLeg})
    EXPECT_EQ(StateCorruptionFromName(StateCorruptionName(c)), c);
  try {
    StateCorruptionFromName("torso");
    ADD_FAILURE() << "no error";
  } catch (const InvalidInputError& error) {
    EXPECT_THAT(error.what(), ::testing::HasSubstr("'torso'"));
    EXPECT_THAT(error.what(), ::testing::HasSubstr("left_arm"));
  }
  const Posed p;
  EXPECT_THROW(CorruptState(p.skeleton, p.layout, p.state, StateCorruption::kHeading,
                            Eigen::Vector3d::Zero()),
               InvalidInputError);
}

}  // namespace
}  // namespace markerless
