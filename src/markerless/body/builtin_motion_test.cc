#include "markerless/body/builtin_motion.h"

#include <gtest/gtest.h>

#include "markerless/body/humanoid.h"
#include "markerless/body/kinematics.h"
#include "markerless/util/error.h"

namespace markerless {
namespace {

double LowestPoint(const Skeleton& skeleton, const Eigen::VectorXd& frame) {
  JointTransforms transforms;
  ComputeJointTransforms(skeleton, frame, &transforms);
  double lowest = 1e9;
  for (int j = 0; j < skeleton.NumJoints(); ++j)
    lowest = std::min(lowest, EndSitePosition(skeleton, transforms, j).y());
  return lowest;
}

TEST(WalkMotion, StaysWithinLimitsAndOnTheFloor) {
  const Skeleton skeleton = MakeSampleHumanoid();
  const Motion motion = MakeWalkMotion(skeleton);
  ASSERT_EQ(motion.NumFrames(), 120);
  EXPECT_NEAR(motion.frame_time, 1.0 / 60.0, 1e-12);
  for (int f = 0; f < motion.NumFrames(); ++f) {
    const Eigen::VectorXd frame = motion.Frame(f);
    EXPECT_NO_THROW(skeleton.CheckFrame(frame)) << "frame " << f;
    // The lowest point of the body (a toe) touches the floor: within 6 cm of y = 0, never deeper.
    const double lowest = LowestPoint(skeleton, frame);
    EXPECT_GT(lowest, -0.06) << "frame " << f;
    EXPECT_LT(lowest, 0.06) << "frame " << f;
  }
}

TEST(WalkMotion, WalksForwardAndSwingsLegsInAntiphase) {
  const Skeleton skeleton = MakeSampleHumanoid();
  const Motion motion = MakeWalkMotion(skeleton, {.duration_s = 2.2, .speed_mps = 1.0});
  const auto first = ComputeJointPositions(skeleton, motion.Frame(0));
  const auto last = ComputeJointPositions(skeleton, motion.Frame(motion.NumFrames() - 1));
  const int root = skeleton.JointIndex("root");
  EXPECT_NEAR(last[root].z() - first[root].z(), 2.2, 0.05);
  // A quarter cycle in, the left foot is ahead of the right (or vice versa), by a step length.
  const int quarter = static_cast<int>(1.1 / 4 * 60);
  const auto positions = ComputeJointPositions(skeleton, motion.Frame(quarter));
  const double ankle_gap = positions[skeleton.JointIndex("lfoot")].z() -
                           positions[skeleton.JointIndex("rfoot")].z();
  EXPECT_GT(std::abs(ankle_gap), 0.3);
}

TEST(WalkMotion, CirclePathStaysOnCircle) {
  const Skeleton skeleton = MakeSampleHumanoid();
  WalkMotionOptions options;
  options.path_radius_m = 1.2;
  options.duration_s = 4.0;
  const Motion motion = MakeWalkMotion(skeleton, options);
  const int root = skeleton.JointIndex("root");
  for (int f = 0; f < motion.NumFrames(); f += 10) {
    const auto positions = ComputeJointPositions(skeleton, motion.Frame(f));
    EXPECT_NEAR(std::hypot(positions[root].x(), positions[root].z()), 1.2, 1e-9);
    // Facing along the path while turning left: the left hip points towards the centre.
    const Eigen::Vector3d left = positions[skeleton.JointIndex("lfemur")] - positions[root];
    const Eigen::Vector3d outward(positions[root].x(), 0, positions[root].z());
    EXPECT_LT(left.dot(outward.normalized()), -0.06) << "frame " << f;
  }
}

TEST(WalkMotion, RejectsBadOptionsAndSkeletons) {
  const Skeleton skeleton = MakeSampleHumanoid();
  WalkMotionOptions options;
  options.frame_rate_hz = std::nan("");
  EXPECT_THROW(MakeWalkMotion(skeleton, options), InvalidInputError);
  Skeleton tiny;
  Joint root;
  root.name = "root";
  tiny.AddJoint(root);
  EXPECT_THROW(MakeWalkMotion(tiny), InvalidInputError);
}

}  // namespace
}  // namespace markerless
