// The tracking layout and the frame -> state fit on real CMU motion capture (ASF/AMC and BVH) and
// on the MakeHuman cmu_mb rig.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skeleton_convert.h"
#include "markerless/body/tracking_layout.h"
#include "markerless/geometry/rotation.h"
#include "markerless/io/asf_amc.h"
#include "markerless/io/bvh.h"
#include "markerless/io/makehuman.h"
#include "markerless/util/random.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

std::vector<std::string> DofNames(const DofLayout& layout) {
  std::vector<std::string> names;
  for (const StateDof& dof : layout.dofs) names.push_back(dof.name);
  return names;
}

struct FitStats {
  double mean_mm = 0.0;  // mean over frames of the frame's mean 15-joint error
  double max_mm = 0.0;   // max over frames of the frame's mean 15-joint error
  double worst_joint_mm = 0.0;  // max over frames and joints
};

// Converts every frame to the state and back; the errors of the refined fit (and of the plain
// copy) against the frame's own evaluation joints.
void MeasureFit(const Skeleton& skeleton, const Motion& motion, const std::string& label,
                const TrackingLayoutOptions& options, FitStats* copied, FitStats* refined) {
  const DofLayout layout = MakeTrackingLayout(skeleton, options);
  ASSERT_EQ(layout.Size(), options.spine ? 28 : 25);
  const EvalJointSet eval = MakeEvalJointSet(skeleton);
  ASSERT_GT(motion.NumFrames(), 100);
  int refined_worse = 0;
  for (int f = 0; f < motion.NumFrames(); ++f) {
    const Eigen::VectorXd frame = motion.Frame(f);
    StateFitSummary plain, fit;
    FitStateToFrame(skeleton, layout, eval, frame, {.refine = false}, &plain);
    const Eigen::VectorXd state = FitStateToFrame(skeleton, layout, eval, frame, {}, &fit);
    EXPECT_NO_THROW(layout.CheckState(state)) << label << " frame " << f;
    if (fit.final_rms_error_m > plain.final_rms_error_m + 1e-12) ++refined_worse;
    copied->mean_mm += plain.final_mean_error_m * 1e3;
    copied->max_mm = std::max(copied->max_mm, plain.final_mean_error_m * 1e3);
    copied->worst_joint_mm = std::max(copied->worst_joint_mm, plain.final_max_error_m * 1e3);
    refined->mean_mm += fit.final_mean_error_m * 1e3;
    refined->max_mm = std::max(refined->max_mm, fit.final_mean_error_m * 1e3);
    refined->worst_joint_mm = std::max(refined->worst_joint_mm, fit.final_max_error_m * 1e3);
  }
  copied->mean_mm /= motion.NumFrames();
  refined->mean_mm /= motion.NumFrames();
  EXPECT_EQ(refined_worse, 0) << label << ": the refined fit is never worse than the copy";
  std::printf(
      "%-22s %4d frames  copy: mean %6.2f mm, max %6.2f mm (worst joint %6.1f)   "
      "refined: mean %5.2f mm, max %5.2f mm (worst joint %5.1f)\n",
      label.c_str(), motion.NumFrames(), copied->mean_mm, copied->max_mm, copied->worst_joint_mm,
      refined->mean_mm, refined->max_mm, refined->worst_joint_mm);
}

TEST(TrackingLayoutCmu, AsfAmcFramesConvertToTheStateAndBack) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  struct Case {
    const char* asf;
    const char* amc;
  };
  const Case cases[] = {{"cmu_asf_amc/07-walk.asf", "cmu_asf_amc/07_05-walk.amc"},
                        {"cmu_asf_amc/16.asf", "cmu_asf_amc/16_24.amc"},
                        {"cmu_asf_amc/16.asf", "cmu_asf_amc/16_25.amc"}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.amc);
    const AsfData asf = ReadAsf(testing::SharedDataFile(c.asf));
    ASSERT_EQ(DetectJointNaming(asf.skeleton), JointNaming::kCmuAsf);
    EXPECT_THAT(DofNames(MakeTrackingLayout(asf.skeleton)),
                ::testing::ElementsAre(
                    "root.Tx", "root.Ty", "root.Tz", "root.Rx", "root.Ry", "root.Rz",
                    "lowerneck.Rx", "lowerneck.Ry", "lowerneck.Rz", "lhumerus.Rx", "lhumerus.Ry",
                    "lhumerus.Rz", "lradius.Rx", "rhumerus.Rx", "rhumerus.Ry", "rhumerus.Rz",
                    "rradius.Rx", "lfemur.Rx", "lfemur.Ry", "lfemur.Rz", "ltibia.Rx",
                    "rfemur.Rx", "rfemur.Ry", "rfemur.Rz", "rtibia.Rx"));
    const Motion motion = ReadAmc(testing::SharedDataFile(c.amc), asf);
    const std::string name = c.amc + std::string("cmu_asf_amc/").size();
    // The 25 DOF hold the torso rigid from pelvis to neck (the AMC bends three spine joints and
    // the clavicles) and keep the ASF limits, which the AMC exceeds (lhumerus rz by up to 13
    // degrees, lfemur rx by 8): measured refined means 8.4, 6.7, 5.9 mm (copy: 28-31 mm).
    FitStats copied, refined;
    MeasureFit(asf.skeleton, motion, name, {}, &copied, &refined);
    EXPECT_LT(refined.mean_mm, 12.0);
    EXPECT_LT(refined.max_mm, 30.0);
    EXPECT_LT(refined.mean_mm, 0.4 * copied.mean_mm);
    // Freeing the mid-spine joint: measured refined means 3.0, 2.4, 2.3 mm.
    FitStats spine_copied, spine_refined;
    MeasureFit(asf.skeleton, motion, name + " +spine", {.spine = true}, &spine_copied,
               &spine_refined);
    EXPECT_LT(spine_refined.mean_mm, 5.0);
    EXPECT_LT(spine_refined.mean_mm, 0.7 * refined.mean_mm);
    // The 25 DOF with the subject's mean posture for the channels they do not hold (the base
    // frame a tracker uses once it knows the subject) instead of the rest pose: measured refined
    // means 5.3, 4.3, 3.6 mm.
    TrackingLayoutOptions mean_posture;
    mean_posture.base_frame = motion.frames.colwise().mean().transpose();
    FitStats posture_copied, posture_refined;
    MeasureFit(asf.skeleton, motion, name + " mean posture", mean_posture, &posture_copied,
               &posture_refined);
    EXPECT_LT(posture_refined.mean_mm, refined.mean_mm);
  }
}

TEST(TrackingLayoutCmu, BvhFramesConvertToTheStateAndBack) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  for (const char* file : {"cmu_bvh/131_01.bvh", "cmu_bvh/131_03.bvh"}) {
    SCOPED_TRACE(file);
    const BvhData bvh = ReadBvh(testing::SharedDataFile(file));
    ASSERT_EQ(DetectJointNaming(bvh.skeleton), JointNaming::kCmuBvh);
    EXPECT_EQ(CanonicalJointName(bvh.skeleton, bvh.skeleton.JointIndex("LeftShoulder")),
              "l_shoulder");
    const DofLayout layout = MakeTrackingLayout(bvh.skeleton);
    std::printf("%s layout: %s\n", file, fmt::format("{}", fmt::join(DofNames(layout), " ")).c_str());
    // Measured refined means: 8.5 (131_01) and 6.5 mm (131_03); copy: 50 and 44 mm.
    FitStats copied, refined;
    const std::string name = file + std::string("cmu_bvh/").size();
    MeasureFit(bvh.skeleton, bvh.motion, name, {}, &copied, &refined);
    EXPECT_LT(refined.mean_mm, 13.0);
    EXPECT_LT(refined.mean_mm, 0.3 * copied.mean_mm);
    FitStats spine_copied, spine_refined;
    MeasureFit(bvh.skeleton, bvh.motion, name + " +spine", {.spine = true}, &spine_copied,
               &spine_refined);
    EXPECT_LT(spine_refined.mean_mm, refined.mean_mm);
  }
}

// Largest distance [m] between the joint positions of two skeletons' motions, over all frames.
double MaxJointDistance(const Skeleton& a, const Motion& motion_a, const Skeleton& b,
                        const Motion& motion_b) {
  double worst = 0.0;
  JointTransforms ta, tb;
  for (int f = 0; f < motion_a.NumFrames(); ++f) {
    ComputeJointTransforms(a, motion_a.Frame(f), &ta);
    ComputeJointTransforms(b, motion_b.Frame(f), &tb);
    for (int j = 0; j < a.NumJoints(); ++j)
      worst = std::max(worst, (ta[j].translation() - tb[j].translation()).norm());
  }
  return worst;
}

// Issue 13 item 5: on identity-rest skeletons the elbow and knee hinges get a rest rotation so
// that one channel turns about the anatomical axis; every joint stays where it was.
TEST(TrackingLayoutCmu, AlignedHingesKeepTheJointsOfCmuBvh) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  for (const char* file : {"cmu_bvh/131_01.bvh", "cmu_varied/13_29-jumping_jacks.bvh"}) {
    SCOPED_TRACE(file);
    BvhData bvh = ReadBvh(testing::SharedDataFile(file));
    if (std::string(file).find("13_29") != std::string::npos) {  // frame 0 is a T-pose, not motion
      bvh.motion.frames = bvh.motion.frames.bottomRows(bvh.motion.NumFrames() - 1).eval();
    }
    std::vector<std::string> report;
    const SkeletonMotion aligned = AlignHingesForTracking(bvh.skeleton, bvh.motion, &report);
    std::printf("%s: aligned %s\n", file, fmt::format("{}", fmt::join(report, "; ")).c_str());
    EXPECT_FALSE(report.empty());
    EXPECT_LT(MaxJointDistance(bvh.skeleton, bvh.motion, aligned.skeleton, aligned.motion), 1e-9);
    // The hinge channel the layout picks is now exactly on the anatomical axis.
    const std::vector<HingeAxis> hinges = AnatomicalHingeAxes(aligned.skeleton);
    JointTransforms rest;
    ComputeJointTransforms(aligned.skeleton, aligned.skeleton.RestFrame(), &rest);
    const DofLayout layout = MakeTrackingLayout(aligned.skeleton);
    for (const HingeAxis& hinge : hinges) {
      const auto dof = std::find_if(layout.dofs.begin(), layout.dofs.end(),
                                    [&](const StateDof& d) { return d.joint == hinge.joint; });
      ASSERT_NE(dof, layout.dofs.end());
      const Joint& joint = aligned.skeleton.joint(hinge.joint);
      const int channel = dof->frame_index - aligned.skeleton.ChannelOffset(hinge.joint);
      const Eigen::Vector3d axis =
          rest[hinge.joint].linear().col(static_cast<int>(DofAxis(joint.channels[channel])));
      EXPECT_NEAR(std::abs(axis.dot(hinge.axis_in_world)), 1.0, 1e-9) << joint.name;
    }
    FitStats copied, refined, aligned_copied, aligned_refined;
    const std::string name = std::string(file).substr(std::string(file).find('/') + 1);
    MeasureFit(bvh.skeleton, bvh.motion, name, {.spine = true}, &copied, &refined);
    MeasureFit(aligned.skeleton, aligned.motion, name + " aligned", {.spine = true},
               &aligned_copied, &aligned_refined);
    // These T-pose skeletons' hinges are within 0.4 deg (131_01: knees) and 3.4 deg (13_29:
    // forearms) of a channel already; measured refined means 2.70 -> 2.71 mm and 1.72 -> 1.72 mm.
    EXPECT_LT(aligned_refined.mean_mm, refined.mean_mm + 0.5);
  }
}

// MakeHuman's cmu_mb rig: identity rest with the arms in an A-pose, so no channel of the elbow is
// its hinge. A motion that flexes the elbows about their anatomical axes (and turns the shoulders)
// is one channel per elbow once aligned, and the 25 DOF hold it exactly.
TEST(TrackingLayoutCmu, AlignedHingesHoldAnAPoseElbowExactly) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  MakeHumanBodyOptions options;
  options.data_dir = testing::SharedDataFile("makehuman");
  options.rig = "cmu_mb";
  options.proxy = "proxy741";
  const Skeleton skeleton = LoadMakeHumanBody(options).skeleton;
  ASSERT_TRUE(HasIdentityRest(skeleton, 1e-9));
  const std::vector<HingeAxis> hinges = AnatomicalHingeAxes(skeleton);
  Motion motion;
  motion.frames = FrameMatrix::Zero(150, skeleton.NumChannels());
  RandomStream random(3);
  for (int f = 0; f < motion.NumFrames(); ++f) {
    Eigen::VectorXd frame = Eigen::VectorXd::Zero(skeleton.NumChannels());
    for (int side = 0; side < 2; ++side) {
      const int shoulder =
          FindJointByCanonicalName(skeleton, side ? "r_shoulder" : "l_shoulder").value();
      const Joint& s = skeleton.joint(shoulder);
      for (std::size_t c = 0; c < s.channels.size(); ++c)
        if (IsRotation(s.channels[c]))
          frame[skeleton.ChannelOffset(shoulder) + c] = random.Uniform(-0.4, 0.4);
      // Identity rest: the joint frame is the world's, so the world axis is the local one.
      const HingeAxis& hinge = hinges[side];
      const Joint& elbow = skeleton.joint(hinge.joint);
      const double flexion = 2.2 * (0.5 + 0.5 * std::sin(0.07 * f + side));
      const Eigen::Vector3d angles = EulerFromRotation(
          Eigen::AngleAxisd(flexion, hinge.axis_in_world).toRotationMatrix(), elbow.rotation_order);
      for (std::size_t c = 0; c < elbow.channels.size(); ++c)
        for (int k = 0; k < 3; ++k)
          if (IsRotation(elbow.channels[c]) &&
              elbow.rotation_order.axes[k] == DofAxis(elbow.channels[c]))
            frame[skeleton.ChannelOffset(hinge.joint) + c] = angles[k];
    }
    motion.frames.row(f) = frame.transpose();
  }
  std::vector<std::string> report;
  const SkeletonMotion aligned = AlignHingesForTracking(skeleton, motion, &report);
  std::printf("cmu_mb: aligned %s\n", fmt::format("{}", fmt::join(report, "; ")).c_str());
  EXPECT_EQ(report.size(), 2u);  // the elbows; the knees' channel X is the left axis already
  EXPECT_LT(MaxJointDistance(skeleton, motion, aligned.skeleton, aligned.motion), 1e-9);
  FitStats copied, refined, aligned_copied, aligned_refined;
  MeasureFit(skeleton, motion, "cmu_mb A-pose elbows", {}, &copied, &refined);
  MeasureFit(aligned.skeleton, aligned.motion, "cmu_mb aligned", {}, &aligned_copied,
             &aligned_refined);
  EXPECT_LT(aligned_copied.worst_joint_mm, 1e-3);  // the channels hold the motion exactly
  EXPECT_GT(copied.worst_joint_mm, 20.0);          // the oblique axis cannot
  EXPECT_LT(aligned_refined.mean_mm, 1e-3);
}

TEST(TrackingLayoutCmu, MakeHumanRigHasTheLayout) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  MakeHumanBodyOptions options;
  options.data_dir = testing::SharedDataFile("makehuman");
  options.rig = "cmu_mb";
  options.proxy = "proxy741";
  const BodyModel body = LoadMakeHumanBody(options);
  const Skeleton& skeleton = body.skeleton;
  ASSERT_EQ(DetectJointNaming(skeleton), JointNaming::kMakeHumanCmu);
  EXPECT_EQ(CanonicalJointName(skeleton, skeleton.JointIndex("LeftShoulder")),
            "l_sternoclavicular");
  EXPECT_EQ(FindJointByCanonicalName(skeleton, "l_shoulder"), skeleton.JointIndex("LeftArm"));
  const DofLayout layout = MakeTrackingLayout(skeleton);
  EXPECT_EQ(layout.Size(), 25);
  std::printf("makehuman cmu_mb layout: %s\n",
              fmt::format("{}", fmt::join(DofNames(layout), " ")).c_str());
  // Every non-root DOF gets finite (default) limits, the hinges one channel each.
  for (const StateDof& dof : layout.dofs) {
    if (skeleton.joint(dof.joint).parent >= 0) {
      EXPECT_TRUE(dof.limits.IsBounded()) << dof.name;
    }
  }
  // A-pose: the eval joints are where a body's are (head above thorax above pelvis, left = +X).
  JointTransforms transforms;
  ComputeJointTransforms(skeleton, skeleton.RestFrame(), &transforms);
  const auto points = EvalJointPositions(MakeEvalJointSet(skeleton), transforms);
  auto at = [&](EvalJoint joint) { return points[static_cast<int>(joint)]; };
  EXPECT_GT(at(EvalJoint::kHead).y(), at(EvalJoint::kThorax).y());
  EXPECT_GT(at(EvalJoint::kThorax).y(), at(EvalJoint::kPelvis).y() + 0.3);
  EXPECT_GT(at(EvalJoint::kLeftShoulder).x(), 0.1);
  EXPECT_GT(at(EvalJoint::kLeftShoulder).y(), at(EvalJoint::kLeftElbow).y());
  EXPECT_GT(at(EvalJoint::kLeftKnee).y(), at(EvalJoint::kLeftAnkle).y() + 0.3);
}

}  // namespace
}  // namespace markerless
