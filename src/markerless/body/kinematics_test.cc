#include "markerless/body/kinematics.h"

#include <gtest/gtest.h>

#include "markerless/body/humanoid.h"
#include "markerless/util/error.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

// The 4x4 matrix of one joint built from scratch: T(offset + t) * rest * Ra * Rb * Rc.
Eigen::Matrix4d NaiveLocalMatrix(const Joint& joint, const double* values) {
  Eigen::Matrix4d translation = Eigen::Matrix4d::Identity();
  Eigen::Matrix4d rest = Eigen::Matrix4d::Identity();
  rest.topLeftCorner<3, 3>() = joint.parent_from_joint_rest;
  Eigen::Matrix4d rotation = Eigen::Matrix4d::Identity();
  translation.topRightCorner<3, 1>() = joint.offset_in_parent;
  for (Axis axis : joint.rotation_order.axes) {
    for (std::size_t c = 0; c < joint.channels.size(); ++c) {
      const DofType type = joint.channels[c];
      if (DofAxis(type) != axis) continue;
      if (IsRotation(type)) {
        Eigen::Matrix4d factor = Eigen::Matrix4d::Identity();
        factor.topLeftCorner<3, 3>() = AxisRotation(axis, values[c]);
        rotation = rotation * factor;
      } else {
        translation(static_cast<int>(axis), 3) += values[c];
      }
    }
  }
  return translation * rest * rotation;
}

TEST(ForwardKinematics, EqualsNaiveProductOfBoneMatrices) {
  Skeleton skeleton = MakeSampleHumanoid();
  // Give some joints non-trivial rest orientations and orders, as ASF skeletons have.
  skeleton.mutable_joint(skeleton.JointIndex("lfemur")).parent_from_joint_rest =
      RotationFromEuler({0.1, 0.2, 0.35}, EulerOrder::XYZ());
  skeleton.mutable_joint(skeleton.JointIndex("rhumerus")).rotation_order = EulerOrder::XYZ();
  RandomStream random(3);
  JointTransforms transforms;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd frame = RandomFrameWithinLimits(skeleton, &random);
    ComputeJointTransforms(skeleton, frame, &transforms);
    for (int j = 0; j < skeleton.NumJoints(); ++j) {
      // Walk up the chain and multiply the local matrices from the root down.
      std::vector<int> chain;
      for (int k = j; k >= 0; k = skeleton.joint(k).parent) chain.push_back(k);
      Eigen::Matrix4d world = Eigen::Matrix4d::Identity();
      for (auto it = chain.rbegin(); it != chain.rend(); ++it)
        world = world *
                NaiveLocalMatrix(skeleton.joint(*it), frame.data() + skeleton.ChannelOffset(*it));
      ASSERT_TRUE(transforms[j].matrix().isApprox(world, 1e-12)) << skeleton.joint(j).name;
    }
  }
}

TEST(ForwardKinematics, RestPoseIsTPoseOfRightHeight) {
  const Skeleton skeleton = MakeSampleHumanoid(1.75);
  JointTransforms transforms;
  ComputeJointTransforms(skeleton, skeleton.RestFrame(), &transforms);
  const double head_top = EndSitePosition(skeleton, transforms, skeleton.JointIndex("head")).y();
  const double toe = EndSitePosition(skeleton, transforms, skeleton.JointIndex("ltoes")).y();
  EXPECT_NEAR(head_top - toe, 1.75, 0.02);
  const Eigen::Vector3d left_hand =
      EndSitePosition(skeleton, transforms, skeleton.JointIndex("lhand"));
  EXPECT_GT(left_hand.x(), 0.7);  // arms out along +X for the left side
}

TEST(ForwardKinematics, ElbowFlexionBendsForearmForward) {
  const Skeleton skeleton = MakeSampleHumanoid();
  Eigen::VectorXd frame = skeleton.RestFrame();
  for (const char* elbow : {"lradius", "rradius"}) {
    const int joint = skeleton.JointIndex(elbow);
    const ChannelLimits limits = skeleton.joint(joint).limits[0];
    // The limit of larger magnitude is flexion.
    frame[*skeleton.FindChannel(joint, DofType::kRy)] =
        std::abs(limits.lower) > std::abs(limits.upper) ? -1.5 : 1.5;
  }
  JointTransforms transforms;
  ComputeJointTransforms(skeleton, frame, &transforms);
  for (const char* wrist : {"lwrist", "rwrist"}) {
    const int joint = skeleton.JointIndex(wrist);
    const Eigen::Vector3d elbow = transforms[skeleton.joint(joint).parent].translation();
    EXPECT_GT(transforms[joint].translation().z() - elbow.z(), 0.2) << wrist;
  }
}

TEST(Skeleton, RejectsBadStructureAndFrames) {
  Skeleton skeleton;
  Joint root;
  root.name = "root";
  root.channels = {DofType::kRx};
  skeleton.AddJoint(root);
  Joint orphan;
  orphan.name = "orphan";
  orphan.parent = 5;
  EXPECT_THROW(skeleton.AddJoint(orphan), InvalidInputError);
  Joint duplicate;
  duplicate.name = "root";
  duplicate.parent = 0;
  EXPECT_THROW(skeleton.AddJoint(duplicate), InvalidInputError);
  Eigen::VectorXd frame(1);
  frame << std::nan("");
  EXPECT_THROW(skeleton.CheckFrame(frame), InvalidInputError);
  EXPECT_THROW(skeleton.CheckFrame(Eigen::VectorXd(3)), InvalidInputError);
}

}  // namespace
}  // namespace markerless

namespace markerless {
namespace {

TEST(MaxJointPositionDifference, ZeroForItselfAndSeesAMovedJointOrEndSite) {
  const Skeleton skeleton = MakeSampleHumanoid();
  RandomStream random(4);
  Motion motion;
  motion.frames.resize(3, skeleton.NumChannels());
  for (int f = 0; f < 3; ++f)
    motion.frames.row(f) = RandomFrameWithinLimits(skeleton, &random).transpose();
  EXPECT_EQ(MaxJointPositionDifference(skeleton, motion, skeleton, motion), 0.0);
  Skeleton moved;
  for (Joint joint : skeleton.joints()) {
    if (joint.name == "lhand") *joint.end_site += Eigen::Vector3d(0, 0.01, 0);
    moved.AddJoint(joint);
  }
  EXPECT_NEAR(MaxJointPositionDifference(skeleton, motion, moved, motion), 0.01, 1e-12);
  Skeleton renamed;
  for (Joint joint : skeleton.joints()) {
    if (joint.name == "head") joint.name = "skull";
    renamed.AddJoint(joint);
  }
  EXPECT_THROW(MaxJointPositionDifference(skeleton, motion, renamed, motion), InvalidInputError);
}

}  // namespace
}  // namespace markerless
