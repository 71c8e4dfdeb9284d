#include "markerless/body/skeleton_convert.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "markerless/body/humanoid.h"
#include "markerless/body/kinematics.h"
#include "markerless/util/error.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

constexpr double kPi = std::numbers::pi;

EulerOrder RandomOrder(RandomStream* random) {
  static const char* kOrders[] = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"};
  return *EulerOrder::FromString(kOrders[random->Index(6)]);
}

// A random tree of joints: random parents, offsets (some zero, some shared by siblings), rest
// rotations (if asked), rotation orders, 0-3 rotation channels in random file order, translation
// channels on some joints, end sites on leaves and on some inner joints.
Skeleton RandomSkeleton(RandomStream* random, int num_joints, bool rest_rotations) {
  Skeleton skeleton;
  std::vector<Eigen::Vector3d> first_child_offset(num_joints, Eigen::Vector3d::Constant(NAN));
  for (int j = 0; j < num_joints; ++j) {
    Joint joint;
    joint.name = "j";
    joint.name += std::to_string(j);
    joint.parent = j == 0 ? -1 : static_cast<int>(random->Index(j));
    if (j > 0) {
      const double kind = random->Uniform();
      if (kind < 0.15) {
        joint.offset_in_parent.setZero();
      } else if (kind < 0.35 && !std::isnan(first_child_offset[joint.parent][0])) {
        joint.offset_in_parent = first_child_offset[joint.parent];
      } else {
        for (int k = 0; k < 3; ++k) joint.offset_in_parent[k] = random->Uniform(-0.3, 0.3);
      }
      if (std::isnan(first_child_offset[joint.parent][0]))
        first_child_offset[joint.parent] = joint.offset_in_parent;
    } else {
      joint.offset_in_parent = {0.1, 0.9, -0.2};
    }
    if (rest_rotations && random->Uniform() < 0.8) {
      const Eigen::Vector3d v(random->Normal(), random->Normal(), random->Normal());
      joint.parent_from_joint_rest = ExpRotation(v.normalized() * random->Uniform(0.0, kPi));
    }
    joint.rotation_order = RandomOrder(random);
    std::vector<DofType> rotations = {DofType::kRx, DofType::kRy, DofType::kRz};
    for (int k = 2; k > 0; --k) std::swap(rotations[k], rotations[random->Index(k + 1)]);
    const int num_rotations = j == 0 ? 3 : static_cast<int>(random->Index(4));
    if (j == 0 || random->Uniform() < 0.2) {
      joint.channels = {DofType::kTx, DofType::kTy, DofType::kTz};
      if (j > 0 && random->Uniform() < 0.5) joint.channels = {DofType::kTz, DofType::kTx};
    }
    for (int k = 0; k < num_rotations; ++k) joint.channels.push_back(rotations[k]);
    if (random->Uniform() < 0.3)
      joint.end_site = Eigen::Vector3d(random->Uniform(-0.2, 0.2), random->Uniform(-0.2, 0.2),
                                       random->Uniform(-0.2, 0.2));
    skeleton.AddJoint(std::move(joint));
  }
  for (int j = 0; j < num_joints; ++j)
    if (skeleton.Children(j).empty() && !skeleton.joint(j).end_site)
      skeleton.mutable_joint(j).end_site = Eigen::Vector3d(0.0, -0.1, 0.05);
  return skeleton;
}

Motion RandomMotion(const Skeleton& skeleton, int num_frames, RandomStream* random) {
  Motion motion;
  motion.frame_time = 1.0 / 60.0;
  motion.frames.resize(num_frames, skeleton.NumChannels());
  for (int f = 0; f < num_frames; ++f)
    for (int j = 0; j < skeleton.NumJoints(); ++j)
      for (std::size_t c = 0; c < skeleton.joint(j).channels.size(); ++c)
        motion.frames(f, skeleton.ChannelOffset(j) + c) =
            IsRotation(skeleton.joint(j).channels[c]) ? random->Uniform(-kPi, kPi)
                                                      : random->Uniform(-0.5, 0.5);
  return motion;
}

TEST(ToIdentityRest, KeepsWorldPositionsAndRestoresFrames) {
  for (int trial = 0; trial < 8; ++trial) {
    RandomStream random(11, trial);
    const Skeleton skeleton = RandomSkeleton(&random, 20, /*rest_rotations=*/true);
    const Motion motion = RandomMotion(skeleton, 40, &random);
    for (EulerOrder order : {EulerOrder::ZYX(), EulerOrder::XYZ(), *EulerOrder::FromString("YXZ")}) {
      const SkeletonMotion converted = ToIdentityRest(skeleton, motion, order);
      const Skeleton& s = converted.skeleton;
      ASSERT_EQ(s.NumJoints(), skeleton.NumJoints());
      EXPECT_TRUE(HasIdentityRest(s));
      EXPECT_EQ(converted.motion.frame_time, motion.frame_time);
      EXPECT_LT(MaxJointPositionDifference(skeleton, motion, s, converted.motion), 1e-12);

      // Stronger: world_from_joint'(q') = world_from_joint(q) * G_j^-1, i.e. the new frames are
      // the old ones turned back by their rest orientation.
      JointTransforms before, after, rest;
      ComputeJointTransforms(skeleton, skeleton.RestFrame(), &rest);
      for (int f = 0; f < motion.NumFrames(); f += 7) {
        ComputeJointTransforms(skeleton, motion.Frame(f), &before);
        ComputeJointTransforms(s, converted.motion.Frame(f), &after);
        for (int j = 0; j < s.NumJoints(); ++j) {
          const Eigen::Matrix3d expected = before[j].linear() * rest[j].linear().transpose();
          ASSERT_LT((after[j].linear() - expected).cwiseAbs().maxCoeff(), 1e-12);
        }
      }
      for (int j = 0; j < s.NumJoints(); ++j) {
        const Joint& in = skeleton.joint(j);
        const Joint& out = s.joint(j);
        int rotations_in = 0, rotations_out = 0;
        for (DofType t : in.channels) rotations_in += IsRotation(t);
        for (DofType t : out.channels) rotations_out += IsRotation(t);
        EXPECT_EQ(rotations_out, rotations_in > 0 ? 3 : 0) << in.name;
        EXPECT_EQ(out.rotation_order, order);
      }
    }
  }
}

TEST(ToIdentityRest, IdentityRestSkeletonInSameOrderIsUnchanged) {
  RandomStream random(5);
  const Skeleton skeleton = MakeSampleHumanoid();
  ASSERT_TRUE(HasIdentityRest(skeleton));
  Motion motion = RandomMotion(skeleton, 10, &random);
  const SkeletonMotion converted = ToIdentityRest(skeleton, motion, EulerOrder::ZYX());
  EXPECT_LT(MaxJointPositionDifference(skeleton, motion, converted.skeleton, converted.motion), 1e-12);
  // Joints with three ZYX rotation channels keep exactly their values and limits.
  for (int j = 0; j < skeleton.NumJoints(); ++j) {
    const Joint& joint = skeleton.joint(j);
    const Joint& out = converted.skeleton.joint(j);
    for (std::size_t c = 0; c < joint.channels.size(); ++c) {
      const std::optional<int> k = converted.skeleton.FindChannel(j, joint.channels[c]);
      ASSERT_TRUE(k.has_value()) << joint.name;
      const int local = *k - converted.skeleton.ChannelOffset(j);
      EXPECT_EQ(out.limits[local], joint.limits[c]) << joint.name;
      for (int f = 0; f < motion.NumFrames(); ++f)
        EXPECT_EQ(converted.motion.frames(f, *k), motion.frames(f, skeleton.ChannelOffset(j) + c));
    }
  }
}

TEST(ToIdentityRest, KeepsLimitsWhereTheyStillApplyAndAddedAxesAreLocked) {
  Skeleton skeleton;
  Joint root;
  root.name = "root";
  root.channels = {DofType::kTx, DofType::kTy, DofType::kTz, DofType::kRz, DofType::kRy, DofType::kRx};
  skeleton.AddJoint(root);
  Joint knee;  // one channel, identity rest, order XYZ: carries over in any order
  knee.name = "knee";
  knee.parent = 0;
  knee.offset_in_parent = {0, -0.4, 0};
  knee.rotation_order = EulerOrder::XYZ();
  knee.channels = {DofType::kRx};
  knee.limits = {{-0.1, 2.5}};
  skeleton.AddJoint(knee);
  Joint turned = knee;  // with a rest rotation: re-expressed, limits dropped
  turned.name = "turned";
  turned.parent_from_joint_rest = AxisRotation(Axis::kZ, 0.3);
  skeleton.AddJoint(turned);

  Motion motion;
  motion.frames.resize(1, skeleton.NumChannels());
  motion.frames << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 1.0, 1.5;
  const SkeletonMotion converted = ToIdentityRest(skeleton, motion, EulerOrder::ZYX());
  const Skeleton& s = converted.skeleton;
  const Joint& new_knee = s.joint(1);
  ASSERT_EQ(new_knee.channels.size(), 3u);
  for (std::size_t c = 0; c < 3; ++c) {
    const ChannelLimits expected =
        new_knee.channels[c] == DofType::kRx ? ChannelLimits{-0.1, 2.5} : ChannelLimits{0.0, 0.0};
    EXPECT_EQ(new_knee.limits[c], expected) << DofTypeName(new_knee.channels[c]);
  }
  for (const ChannelLimits& limits : s.joint(2).limits) EXPECT_FALSE(limits.IsBounded());
  EXPECT_NO_THROW(s.CheckFrame(converted.motion.Frame(0)));
  EXPECT_EQ(converted.motion.frames(0, *s.FindChannel(1, DofType::kRx)), 1.0);
  EXPECT_LT(MaxJointPositionDifference(skeleton, motion, s, converted.motion), 1e-12);
}

TEST(ToIdentityRest, AnglesStayContinuousAcrossPi) {
  // One joint with a rest rotation turning steadily through several full turns: the re-expressed
  // Euler angles must not jump between frames.
  Skeleton skeleton;
  Joint root;
  root.name = "root";
  root.channels = {DofType::kRx, DofType::kRy};
  root.rotation_order = EulerOrder::XYZ();
  skeleton.AddJoint(root);
  Joint child;
  child.name = "child";
  child.parent = 0;
  child.offset_in_parent = {0.2, 0.1, 0.0};
  child.parent_from_joint_rest = RotationFromEuler({0.4, -0.7, 1.1}, EulerOrder::XYZ());
  child.channels = {DofType::kRz, DofType::kRx};
  child.end_site = Eigen::Vector3d(0.0, 0.3, 0.0);
  skeleton.AddJoint(child);
  Motion motion;
  const int num_frames = 400;
  motion.frames.resize(num_frames, skeleton.NumChannels());
  for (int f = 0; f < num_frames; ++f) {
    const double t = f / static_cast<double>(num_frames);
    motion.frames.row(f) << 6 * kPi * t, 0.5 * std::sin(9 * t), 8 * kPi * t, 0.9 * std::cos(5 * t);
  }
  const SkeletonMotion converted = ToIdentityRest(skeleton, motion, EulerOrder::ZYX());
  EXPECT_LT(MaxJointPositionDifference(skeleton, motion, converted.skeleton, converted.motion), 1e-12);
  double largest_step = 0.0;
  for (int f = 1; f < num_frames; ++f)
    largest_step = std::max(largest_step, (converted.motion.frames.row(f) -
                                           converted.motion.frames.row(f - 1))
                                              .cwiseAbs()
                                              .maxCoeff());
  EXPECT_LT(largest_step, 0.5);  // input steps are <= 8 pi / 400 = 0.063 rad
}

TEST(ToIdentityRest, RejectsMotionOfWrongWidth) {
  const Skeleton skeleton = MakeSampleHumanoid();
  Motion motion;
  motion.frames.resize(2, skeleton.NumChannels() + 1);
  EXPECT_THROW(ToIdentityRest(skeleton, motion), InvalidInputError);
  EXPECT_THROW(ToAsfCompatible(skeleton, motion), InvalidInputError);
}

// What ASF can hold (io/asf_amc.h IsAsfCompatible): every joint's children share one offset, the
// root's children start at the root, neither the root nor a joint with children has an end site.
void ExpectAsfShape(const Skeleton& skeleton) {
  EXPECT_FALSE(skeleton.joint(0).end_site.has_value());
  for (int j = 0; j < skeleton.NumJoints(); ++j) {
    const std::vector<int> children = skeleton.Children(j);
    if (!children.empty()) {
      EXPECT_FALSE(skeleton.joint(j).end_site.has_value()) << skeleton.joint(j).name;
    }
    for (int c : children) {
      const Eigen::Vector3d& tip = skeleton.joint(children[0]).offset_in_parent;
      EXPECT_LT((skeleton.joint(c).offset_in_parent - tip).norm(), 1e-9)
          << skeleton.joint(c).name << " under " << skeleton.joint(j).name;
      if (j == 0) {
        EXPECT_LT(skeleton.joint(c).offset_in_parent.norm(), 1e-9);
      }
    }
  }
}

TEST(ToAsfCompatible, KeepsWorldPositionsAndFrames) {
  for (int trial = 0; trial < 8; ++trial) {
    RandomStream random(21, trial);
    const Skeleton skeleton = RandomSkeleton(&random, 25, /*rest_rotations=*/trial % 2 == 0);
    const Motion motion = RandomMotion(skeleton, 20, &random);
    const SkeletonMotion converted = ToAsfCompatible(skeleton, motion);
    const Skeleton& s = converted.skeleton;
    EXPECT_GT(s.NumJoints(), skeleton.NumJoints());  // random offsets need connectors
    ExpectAsfShape(s);
    EXPECT_EQ(s.NumChannels(), skeleton.NumChannels());
    EXPECT_EQ(converted.motion.frames, motion.frames);
    EXPECT_LT(MaxJointPositionDifference(skeleton, motion, s, converted.motion), 1e-12);
    // Original joints keep their relative order (so the frame layout is the same) and their
    // channels; connectors have none and are named after the joints they join.
    int previous = -1;
    for (const Joint& joint : skeleton.joints()) {
      const int k = s.JointIndex(joint.name);
      EXPECT_GT(k, previous);
      previous = k;
      EXPECT_EQ(s.joint(k).channels, joint.channels);
    }
    for (const Joint& joint : s.joints()) {
      if (skeleton.FindJoint(joint.name)) continue;
      EXPECT_TRUE(joint.channels.empty());
      EXPECT_NE(joint.name.find("_to_"), std::string::npos) << joint.name;
    }
    // Converting again changes nothing.
    const SkeletonMotion again = ToAsfCompatible(s, converted.motion);
    EXPECT_EQ(again.skeleton.NumJoints(), s.NumJoints());
  }
}

TEST(ToAsfCompatible, NamesConnectorsAfterParentAndChild) {
  Skeleton skeleton;
  Joint root;
  root.name = "hips";
  root.channels = {DofType::kTx, DofType::kTy, DofType::kTz, DofType::kRz, DofType::kRy, DofType::kRx};
  skeleton.AddJoint(root);
  for (const char* name : {"left", "right"}) {
    Joint leg;
    leg.name = name;
    leg.parent = 0;
    leg.offset_in_parent = {name[0] == 'l' ? 0.1 : -0.1, -0.05, 0.0};
    leg.channels = {DofType::kRx};
    leg.end_site = Eigen::Vector3d(0, -0.4, 0);
    skeleton.AddJoint(leg);
  }
  Motion motion;
  motion.frames = FrameMatrix::Zero(1, skeleton.NumChannels());
  const SkeletonMotion converted = ToAsfCompatible(skeleton, motion);
  ASSERT_EQ(converted.skeleton.NumJoints(), 5);
  EXPECT_EQ(converted.skeleton.joint(1).name, "hips_to_left");
  EXPECT_EQ(converted.skeleton.joint(3).name, "hips_to_right");
  EXPECT_EQ(converted.skeleton.joint(2).parent, 1);
  ExpectAsfShape(converted.skeleton);
}

TEST(ToAsfCompatible, SampleHumanoidKeepsPositions) {
  RandomStream random(8);
  const Skeleton skeleton = MakeSampleHumanoid();
  const Motion motion = RandomMotion(skeleton, 5, &random);
  const SkeletonMotion converted = ToAsfCompatible(skeleton, motion);
  ExpectAsfShape(converted.skeleton);
  EXPECT_LT(MaxJointPositionDifference(skeleton, motion, converted.skeleton, converted.motion), 1e-12);
}

}  // namespace
}  // namespace markerless
