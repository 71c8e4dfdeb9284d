#include "markerless/io/motion_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "markerless/body/humanoid.h"
#include "markerless/body/kinematics.h"
#include "markerless/io/bvh.h"
#include "markerless/util/error.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

using ::testing::HasSubstr;

TEST(ReadMotionFiles, CmuWalkKeepsPositionsThroughToIdentityRest) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  MotionSourceInfo info;
  // Either order of the two files.
  const SkeletonMotion walk = ReadMotionFiles({testing::SharedDataFile("cmu_asf_amc/07_05-walk.amc"),
                                               testing::SharedDataFile("cmu_asf_amc/07-walk.asf")},
                                              {}, &info);
  EXPECT_EQ(info.format, "asf+amc");
  ASSERT_TRUE(info.asf_units.has_value());
  EXPECT_DOUBLE_EQ(info.asf_units->length_scale, 0.45);
  EXPECT_EQ(walk.motion.NumFrames(), 517);
  EXPECT_FALSE(HasIdentityRest(walk.skeleton));  // ASF bones have axes
  for (EulerOrder order : {EulerOrder::ZYX(), EulerOrder::XYZ()}) {
    const SkeletonMotion converted = ToIdentityRest(walk.skeleton, walk.motion, order);
    EXPECT_TRUE(HasIdentityRest(converted.skeleton));
    const double error =
        MaxJointPositionDifference(walk.skeleton, walk.motion, converted.skeleton, converted.motion);
    EXPECT_LT(error, 1e-12) << order.ToString();
    RecordProperty("identity_rest_max_error_m", std::to_string(error));
  }
  const SkeletonMotion asf_like = ToAsfCompatible(walk.skeleton, walk.motion);
  EXPECT_TRUE(IsAsfCompatible(asf_like.skeleton));
  EXPECT_LT(MaxJointPositionDifference(walk.skeleton, walk.motion, asf_like.skeleton, asf_like.motion),
            1e-12);
}

TEST(MotionFiles, AmcToBvhToAmcKeepsJointPositions) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::filesystem::path dir = testing::MakeTempDir();
  const SkeletonMotion walk = ReadMotionFiles({testing::SharedDataFile("cmu_asf_amc/07-walk.asf"),
                                               testing::SharedDataFile("cmu_asf_amc/07_05-walk.amc")});
  WriteMotionFiles({dir / "walk.bvh"}, walk.skeleton, walk.motion);
  MotionSourceInfo info;
  const SkeletonMotion bvh = ReadMotionFiles({dir / "walk.bvh"}, {}, &info);
  EXPECT_DOUBLE_EQ(info.bvh_metres_per_unit, 0.01);  // written in cm, detected as cm
  const double bvh_error = MaxJointPositionDifference(walk.skeleton, walk.motion, bvh.skeleton, bvh.motion);
  EXPECT_LT(bvh_error, 1e-6);

  WriteMotionFiles({dir / "walk2.asf", dir / "walk2.amc"}, bvh.skeleton, bvh.motion);
  const SkeletonMotion back = ReadMotionFiles({dir / "walk2.asf", dir / "walk2.amc"});
  const double error = MaxJointPositionDifference(walk.skeleton, walk.motion, back.skeleton, back.motion);
  EXPECT_LT(error, 1e-4);  // < 0.1 mm
  RecordProperty("amc_bvh_amc_max_error_m", std::to_string(error));
  std::printf("AMC -> BVH: max joint position error %.3g m; AMC -> BVH -> AMC: %.3g m\n", bvh_error,
              error);
}

TEST(MotionFiles, BvhToAsfAmcToBvhKeepsJointPositions) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::filesystem::path dir = testing::MakeTempDir();
  const SkeletonMotion walk = ReadMotionFiles({testing::SharedDataFile("cmu_bvh/131_01.bvh")});
  WriteMotionFiles({dir / "131.asf", dir / "131.amc"}, walk.skeleton, walk.motion);
  const SkeletonMotion asf = ReadMotionFiles({dir / "131.asf", dir / "131.amc"});
  // CMU's BVH skeleton is ASF-shaped already (siblings share offsets): no connectors needed.
  EXPECT_TRUE(IsAsfCompatible(ToAsfCompatible(walk.skeleton, walk.motion).skeleton));
  EXPECT_EQ(asf.skeleton.NumJoints(), walk.skeleton.NumJoints());
  EXPECT_EQ(asf.skeleton.NumChannels(), 96);
  const double asf_error = MaxJointPositionDifference(walk.skeleton, walk.motion, asf.skeleton, asf.motion);
  EXPECT_LT(asf_error, 1e-6);

  WriteMotionFiles({dir / "back.bvh"}, asf.skeleton, asf.motion);
  const SkeletonMotion back = ReadMotionFiles({dir / "back.bvh"});
  const double error = MaxJointPositionDifference(walk.skeleton, walk.motion, back.skeleton, back.motion);
  EXPECT_LT(error, 1e-4);  // < 0.1 mm
  RecordProperty("bvh_asf_bvh_max_error_m", std::to_string(error));
  std::printf("BVH -> ASF/AMC: max joint position error %.3g m; BVH -> ASF/AMC -> BVH: %.3g m\n",
              asf_error, error);
  // End sites survive too: each original leaf tip is some end site of the result.
  JointTransforms ta, tb;
  ComputeJointTransforms(walk.skeleton, walk.motion.Frame(100), &ta);
  ComputeJointTransforms(back.skeleton, back.motion.Frame(100), &tb);
  for (int j = 0; j < walk.skeleton.NumJoints(); ++j) {
    if (!walk.skeleton.joint(j).end_site) continue;
    const Eigen::Vector3d tip = EndSitePosition(walk.skeleton, ta, j);
    double nearest = INFINITY;
    for (int k = 0; k < back.skeleton.NumJoints(); ++k)
      if (back.skeleton.joint(k).end_site)
        nearest = std::min(nearest, (EndSitePosition(back.skeleton, tb, k) - tip).norm());
    EXPECT_LT(nearest, 1e-4) << walk.skeleton.joint(j).name;
  }
}

TEST(ReadMotionFiles, AsfAloneIsOneRestFrame) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  MotionSourceInfo info;
  const SkeletonMotion rest =
      ReadMotionFiles({testing::SharedDataFile("cmu_asf_amc/16.asf")}, {}, &info);
  EXPECT_EQ(info.format, "asf");
  ASSERT_EQ(rest.motion.NumFrames(), 1);
  EXPECT_EQ(rest.motion.frames.cols(), rest.skeleton.NumChannels());
  EXPECT_TRUE(rest.motion.frames.isZero());
}

TEST(MotionFiles, RejectsUnknownCombinations) {
  const std::filesystem::path dir = testing::MakeTempDir();
  EXPECT_THROW(ReadMotionFiles({}), InvalidInputError);
  EXPECT_THROW(ReadMotionFiles({dir / "a.amc"}), InvalidInputError);
  EXPECT_THROW(ReadMotionFiles({dir / "a.bvh", dir / "b.amc"}), InvalidInputError);
  EXPECT_THROW(ReadMotionFiles({dir / "a.txt"}), InvalidInputError);
  EXPECT_THROW(ReadMotionFiles({dir / "absent.bvh"}), IoError);
  const Skeleton skeleton = MakeSampleHumanoid();
  Motion motion;
  motion.frames = FrameMatrix::Zero(2, skeleton.NumChannels());
  EXPECT_THROW(WriteMotionFiles({dir / "a.bvh", dir / "b.asf"}, skeleton, motion), InvalidInputError);
  EXPECT_THROW(WriteMotionFiles({dir / "a.c3d"}, skeleton, motion), InvalidInputError);
  EXPECT_TRUE(std::filesystem::is_empty(dir));
}

TEST(WriteMotionFiles, AmcAloneNeedsAnAsfCompatibleSkeletonAndWritesNothingOtherwise) {
  const std::filesystem::path dir = testing::MakeTempDir();
  // A BVH-style skeleton whose root children start away from the root: an ASF needs connectors,
  // which an AMC alone cannot carry.
  Skeleton skeleton;
  Joint root;
  root.name = "hips";
  root.channels = {DofType::kTx, DofType::kTy, DofType::kTz, DofType::kRz, DofType::kRy, DofType::kRx};
  skeleton.AddJoint(root);
  Joint leg;
  leg.name = "leg";
  leg.parent = 0;
  leg.offset_in_parent = {0.1, -0.1, 0};
  leg.channels = {DofType::kRx};
  leg.end_site = Eigen::Vector3d(0, -0.4, 0);
  skeleton.AddJoint(leg);
  Motion motion;
  motion.frames = FrameMatrix::Zero(3, skeleton.NumChannels());
  try {
    WriteMotionFiles({dir / "alone.amc"}, skeleton, motion);
    FAIL() << "expected InvalidInputError";
  } catch (const InvalidInputError& error) {
    EXPECT_THAT(error.what(), HasSubstr("alone.amc"));
  }
  // A joint name with a space cannot go into ASF at all: neither file is written.
  Skeleton spaced = skeleton;
  Joint arm = leg;
  arm.name = "left arm";
  spaced.AddJoint(arm);
  Motion spaced_motion;
  spaced_motion.frames = FrameMatrix::Zero(3, spaced.NumChannels());
  EXPECT_THROW(WriteMotionFiles({dir / "s.asf", dir / "s.amc"}, spaced, spaced_motion),
               InvalidInputError);
  EXPECT_TRUE(std::filesystem::is_empty(dir));

  // With the connector the skeleton holds, the AMC alone is fine and matches the ASF.
  WriteMotionFiles({dir / "ok.asf", dir / "ok.amc"}, skeleton, motion);
  const SkeletonMotion ok = ReadMotionFiles({dir / "ok.asf", dir / "ok.amc"});
  WriteMotionFiles({dir / "again.amc"}, ok.skeleton, ok.motion);
  const SkeletonMotion again = ReadMotionFiles({dir / "ok.asf", dir / "again.amc"});
  EXPECT_EQ(again.motion.frames, ok.motion.frames);
}

TEST(WriteMotionFiles, SampleHumanoidWithMotionRoundTripsThroughAsfAmc) {
  const std::filesystem::path dir = testing::MakeTempDir();
  const Skeleton skeleton = MakeSampleHumanoid();
  Motion motion;
  motion.frames = FrameMatrix::Zero(4, skeleton.NumChannels());
  for (int f = 0; f < 4; ++f)
    for (int c = 0; c < skeleton.NumChannels(); ++c) motion.frames(f, c) = 0.01 * (f + 1) * ((c % 7) - 3);
  WriteMotionFiles({dir / "h.asf", dir / "h.amc"}, skeleton, motion);
  const SkeletonMotion back = ReadMotionFiles({dir / "h.asf", dir / "h.amc"});
  EXPECT_LT(MaxJointPositionDifference(skeleton, motion, back.skeleton, back.motion), 1e-9);
}

}  // namespace
}  // namespace markerless
