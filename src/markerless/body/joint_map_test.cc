#include "markerless/body/joint_map.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "markerless/body/humanoid.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skeleton_convert.h"
#include "markerless/geometry/rotation.h"
#include "markerless/util/error.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

// The 31 joint names of each convention as the files list them (data SOURCE.txt files).
const std::vector<std::string> kAsfNames = {
    "root", "lhipjoint", "lfemur", "ltibia", "lfoot", "ltoes", "rhipjoint", "rfemur", "rtibia",
    "rfoot", "rtoes", "lowerback", "upperback", "thorax", "lowerneck", "upperneck", "head",
    "lclavicle", "lhumerus", "lradius", "lwrist", "lhand", "lfingers", "lthumb", "rclavicle",
    "rhumerus", "rradius", "rwrist", "rhand", "rfingers", "rthumb"};
const std::vector<std::string> kBvhNames = {
    "Hips", "LHipJoint", "LeftHip", "LeftKnee", "LeftAnkle", "LeftToe", "RHipJoint", "RightHip",
    "RightKnee", "RightAnkle", "RightToe", "lowerback", "Chest", "Chest2", "lowerneck", "Neck",
    "Head", "LeftCollar", "LeftShoulder", "LeftElbow", "LeftWrist", "lhand", "LFingers", "LThumb",
    "RightCollar", "RightShoulder", "RightElbow", "RightWrist", "rhand", "RFingers", "RThumb"};
const std::vector<std::string> kMakeHumanNames = {
    "Hips", "LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RHipJoint",
    "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase", "LowerBack", "Spine", "Spine1", "Neck",
    "Neck1", "Head", "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand", "LeftFingerBase",
    "LeftHandFinger1", "LThumb", "RightShoulder", "RightArm", "RightForeArm", "RightHand",
    "RightFingerBase", "RightHandFinger1", "RThumb"};
// The same anatomical joints, in the same order, by H-Anim name ("" = the CMU pelvis bones).
const std::vector<std::string> kCanonical = {
    "humanoid_root", "", "l_hip", "l_knee", "l_ankle", "l_metatarsal", "", "r_hip", "r_knee",
    "r_ankle", "r_metatarsal", "vl5", "vl1", "vt6", "vc7", "vc4", "skullbase",
    "l_sternoclavicular", "l_shoulder", "l_elbow", "l_wrist", "l_midcarpal_3",
    "l_metacarpophalangeal_3", "l_carpometacarpal_1", "r_sternoclavicular", "r_shoulder",
    "r_elbow", "r_wrist", "r_midcarpal_3", "r_metacarpophalangeal_3", "r_carpometacarpal_1"};

// A star skeleton (every joint a child of the first) with the given names; only names matter.
Skeleton NamedSkeleton(const std::vector<std::string>& names) {
  Skeleton skeleton;
  for (std::size_t i = 0; i < names.size(); ++i) {
    Joint joint;
    joint.name = names[i];
    joint.parent = i == 0 ? -1 : 0;
    joint.offset_in_parent = Eigen::Vector3d(0.01 * i, 0.1, 0);
    joint.end_site = Eigen::Vector3d(0, 0.1, 0);
    skeleton.AddJoint(joint);
  }
  return skeleton;
}

// A copy of `skeleton` with every joint renamed through `names` (a joint missing from it keeps
// its name).
Skeleton Renamed(const Skeleton& skeleton, const std::map<std::string, std::string>& names) {
  Skeleton renamed;
  for (const Joint& joint : skeleton.joints()) {
    Joint copy = joint;
    if (auto it = names.find(joint.name); it != names.end()) copy.name = it->second;
    renamed.AddJoint(copy);
  }
  return renamed;
}

std::map<std::string, std::string> NameMap(const std::vector<std::string>& from,
                                           const std::vector<std::string>& to) {
  std::map<std::string, std::string> map;
  for (std::size_t i = 0; i < from.size(); ++i) map[from[i]] = to[i];
  return map;
}

struct ConventionCase {
  JointNaming naming;
  const std::vector<std::string>* names;
};

TEST(JointMap, MapsEveryJointOfEachConvention) {
  std::vector<std::string> hanim_names = kCanonical;
  hanim_names[1] = "l_pelvis_bone";  // no H-Anim joint: any unknown name
  hanim_names[6] = "r_pelvis_bone";
  const ConventionCase cases[] = {{JointNaming::kCmuAsf, &kAsfNames},
                                  {JointNaming::kCmuBvh, &kBvhNames},
                                  {JointNaming::kMakeHumanCmu, &kMakeHumanNames},
                                  {JointNaming::kHAnim, &hanim_names}};
  for (const ConventionCase& c : cases) {
    SCOPED_TRACE(JointNamingName(c.naming));
    const Skeleton skeleton = NamedSkeleton(*c.names);
    ASSERT_EQ(DetectJointNaming(skeleton), c.naming);
    for (std::size_t i = 0; i < kCanonical.size(); ++i) {
      const int joint = static_cast<int>(i);
      if (kCanonical[i].empty()) {
        EXPECT_EQ(CanonicalJointName(skeleton, joint), std::nullopt) << (*c.names)[i];
        continue;
      }
      EXPECT_EQ(CanonicalJointName(skeleton, joint), kCanonical[i]) << (*c.names)[i];
      EXPECT_EQ(FindJointByCanonicalName(skeleton, kCanonical[i]), joint) << kCanonical[i];
      EXPECT_EQ(ConventionJointName(kCanonical[i], c.naming), (*c.names)[i]);
    }
  }
}

TEST(JointMap, LeftShoulderDependsOnTheConvention) {
  const Skeleton bvh = NamedSkeleton(kBvhNames);
  const Skeleton makehuman = NamedSkeleton(kMakeHumanNames);
  EXPECT_EQ(CanonicalJointName(bvh, bvh.JointIndex("LeftShoulder")), "l_shoulder");
  EXPECT_EQ(CanonicalJointName(makehuman, makehuman.JointIndex("LeftShoulder")),
            "l_sternoclavicular");
  EXPECT_EQ(FindJointByCanonicalName(bvh, "l_shoulder"), bvh.JointIndex("LeftShoulder"));
  EXPECT_EQ(FindJointByCanonicalName(makehuman, "l_shoulder"), makehuman.JointIndex("LeftArm"));
  // "Neck" is the upper neck in CMU BVH but the lower neck in MakeHuman.
  EXPECT_EQ(CanonicalJointName(bvh, bvh.JointIndex("Neck")), "vc4");
  EXPECT_EQ(CanonicalJointName(makehuman, makehuman.JointIndex("Neck")), "vc7");
}

TEST(JointMap, SampleHumanoidIsCmuAsf) {
  const Skeleton humanoid = MakeSampleHumanoid();
  EXPECT_EQ(DetectJointNaming(humanoid), JointNaming::kCmuAsf);
  EXPECT_EQ(FindJointByCanonicalName(humanoid, "humanoid_root"), humanoid.JointIndex("root"));
  EXPECT_EQ(FindJointByCanonicalName(humanoid, "l_knee"), humanoid.JointIndex("ltibia"));
  EXPECT_EQ(FindJointByCanonicalName(humanoid, "r_elbow"), humanoid.JointIndex("rradius"));
  EXPECT_EQ(FindJointByCanonicalName(humanoid, "skullbase"), humanoid.JointIndex("head"));
  // The humanoid has no fingers and no thumbs.
  EXPECT_EQ(FindJointByCanonicalName(humanoid, "l_carpometacarpal_1"), std::nullopt);
  EXPECT_EQ(FindJointByCanonicalName(humanoid, "no_such_joint"), std::nullopt);
  EXPECT_EQ(CanonicalJointName(humanoid, humanoid.JointIndex("lhipjoint")), std::nullopt);
  EXPECT_THROW(CanonicalJointName(humanoid, humanoid.NumJoints()), InvalidInputError);
}

TEST(JointMap, AcceptsHAnimAliases) {
  std::vector<std::string> names = {"HumanoidRoot", "l_hip", "l_knee", "l_talocrural", "r_hip",
                                    "r_knee", "r_talocrural", "l_shoulder", "l_elbow",
                                    "l_radiocarpal"};
  const Skeleton skeleton = NamedSkeleton(names);
  ASSERT_EQ(DetectJointNaming(skeleton), JointNaming::kHAnim);
  EXPECT_EQ(FindJointByCanonicalName(skeleton, "humanoid_root"), 0);
  EXPECT_EQ(FindJointByCanonicalName(skeleton, "l_ankle"), 3);
  EXPECT_EQ(FindJointByCanonicalName(skeleton, "l_talocrural"), 3);
  EXPECT_EQ(FindJointByCanonicalName(skeleton, "l_wrist"), 9);
  EXPECT_EQ(CanonicalJointName(skeleton, 9), "l_wrist");
}

TEST(JointMap, DetectionNeedsSixNamesAndAUniqueWinner) {
  EXPECT_EQ(DetectJointNaming(NamedSkeleton({"a", "b", "c", "d", "e", "f", "g"})), std::nullopt);
  // Names common to CMU BVH and MakeHuman only: 5 is too few, then 6 tie.
  std::vector<std::string> shared = {"Hips", "LeftShoulder", "RightShoulder", "LThumb", "RThumb"};
  EXPECT_EQ(DetectJointNaming(NamedSkeleton(shared)), std::nullopt);
  shared.push_back("Head");
  EXPECT_EQ(DetectJointNaming(NamedSkeleton(shared)), std::nullopt);
  EXPECT_EQ(FindJointByCanonicalName(NamedSkeleton(shared), "humanoid_root"), std::nullopt);
  // One BVH-only name breaks the tie.
  shared.push_back("LeftElbow");
  EXPECT_EQ(DetectJointNaming(NamedSkeleton(shared)), JointNaming::kCmuBvh);
  // Names are case-sensitive: upper-cased ASF names are no convention.
  std::vector<std::string> upper;
  for (std::string name : kAsfNames) {
    for (char& ch : name) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    upper.push_back(name);
  }
  EXPECT_EQ(DetectJointNaming(NamedSkeleton(upper)), std::nullopt);
}

TEST(EvalJoints, NamesAreHumanEvaStyle) {
  EXPECT_STREQ(EvalJointName(EvalJoint::kPelvis), "pelvis");
  EXPECT_STREQ(EvalJointName(EvalJoint::kThorax), "thorax");
  EXPECT_STREQ(EvalJointName(EvalJoint::kHead), "head");
  EXPECT_STREQ(EvalJointName(EvalJoint::kLeftShoulder), "l_shoulder");
  EXPECT_STREQ(EvalJointName(EvalJoint::kRightWrist), "r_wrist");
  EXPECT_STREQ(EvalJointName(EvalJoint::kRightAnkle), "r_ankle");
  std::set<std::string> names;
  for (int i = 0; i < kNumEvalJoints; ++i) names.insert(EvalJointName(static_cast<EvalJoint>(i)));
  EXPECT_EQ(names.size(), static_cast<std::size_t>(kNumEvalJoints));
}

TEST(EvalJoints, LocatesTheHumanoidsJoints) {
  const Skeleton humanoid = MakeSampleHumanoid();
  const EvalJointSet set = MakeEvalJointSet(humanoid);
  const std::map<EvalJoint, std::string> origin_of = {
      {EvalJoint::kPelvis, "root"},         {EvalJoint::kThorax, "lowerneck"},
      {EvalJoint::kLeftShoulder, "lhumerus"}, {EvalJoint::kLeftElbow, "lradius"},
      {EvalJoint::kLeftWrist, "lwrist"},    {EvalJoint::kRightShoulder, "rhumerus"},
      {EvalJoint::kRightElbow, "rradius"},  {EvalJoint::kRightWrist, "rwrist"},
      {EvalJoint::kLeftHip, "lfemur"},      {EvalJoint::kLeftKnee, "ltibia"},
      {EvalJoint::kLeftAnkle, "lfoot"},     {EvalJoint::kRightHip, "rfemur"},
      {EvalJoint::kRightKnee, "rtibia"},    {EvalJoint::kRightAnkle, "rfoot"}};
  RandomStream random(7);
  JointTransforms world_from_joint;
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd frame = humanoid.RestFrame();
    if (trial > 0)
      for (int c = 0; c < frame.size(); ++c) frame[c] = random.Uniform(-0.5, 0.5);
    ComputeJointTransforms(humanoid, frame, &world_from_joint);
    const auto points = EvalJointPositions(set, world_from_joint);
    for (const auto& [eval_joint, name] : origin_of) {
      const int j = humanoid.JointIndex(name);
      EXPECT_EQ(set.joint[static_cast<int>(eval_joint)], j);
      EXPECT_LT((points[static_cast<int>(eval_joint)] - world_from_joint[j].translation()).norm(),
                1e-12)
          << EvalJointName(eval_joint);
    }
    // The head point is the midpoint of the head bone: from its origin to its end site.
    const int head = humanoid.JointIndex("head");
    const Eigen::Vector3d expected = 0.5 * (world_from_joint[head].translation() +
                                            EndSitePosition(humanoid, world_from_joint, head));
    EXPECT_LT((points[static_cast<int>(EvalJoint::kHead)] - expected).norm(), 1e-12);
  }
  // At the rest pose: the head centre is above the thorax, the thorax above the pelvis, left
  // shoulder on +X.
  ComputeJointTransforms(humanoid, humanoid.RestFrame(), &world_from_joint);
  const auto rest = EvalJointPositions(set, world_from_joint);
  EXPECT_GT(rest[static_cast<int>(EvalJoint::kHead)].y(),
            rest[static_cast<int>(EvalJoint::kThorax)].y() + 0.1);
  EXPECT_GT(rest[static_cast<int>(EvalJoint::kThorax)].y(),
            rest[static_cast<int>(EvalJoint::kPelvis)].y() + 0.3);
  EXPECT_GT(rest[static_cast<int>(EvalJoint::kLeftShoulder)].x(), 0.1);
  EXPECT_LT(rest[static_cast<int>(EvalJoint::kRightShoulder)].x(), -0.1);
}

// The same body in another convention (identity rest frames, 3 channels per joint, BVH names)
// gives the same evaluation points at every frame.
TEST(EvalJoints, CorrespondAcrossConventions) {
  const Skeleton humanoid = MakeSampleHumanoid();
  Motion motion;
  motion.frames.resize(6, humanoid.NumChannels());
  RandomStream random(11);
  for (int f = 0; f < motion.NumFrames(); ++f)
    for (int c = 0; c < humanoid.NumChannels(); ++c) motion.frames(f, c) = random.Uniform(-0.6, 0.6);
  const SkeletonMotion converted = ToIdentityRest(humanoid, motion);
  std::vector<std::string> asf_names, bvh_names;
  for (std::size_t i = 0; i < kAsfNames.size(); ++i) {
    asf_names.push_back(kAsfNames[i]);
    bvh_names.push_back(kBvhNames[i]);
  }
  const Skeleton bvh = Renamed(converted.skeleton, NameMap(asf_names, bvh_names));
  ASSERT_EQ(DetectJointNaming(bvh), JointNaming::kCmuBvh);
  const EvalJointSet asf_set = MakeEvalJointSet(humanoid);
  const EvalJointSet bvh_set = MakeEvalJointSet(bvh);
  JointTransforms asf_transforms, bvh_transforms;
  for (int f = 0; f < motion.NumFrames(); ++f) {
    ComputeJointTransforms(humanoid, motion.Frame(f), &asf_transforms);
    ComputeJointTransforms(bvh, converted.motion.Frame(f), &bvh_transforms);
    const auto a = EvalJointPositions(asf_set, asf_transforms);
    const auto b = EvalJointPositions(bvh_set, bvh_transforms);
    for (int i = 0; i < kNumEvalJoints; ++i)
      EXPECT_LT((a[i] - b[i]).norm(), 1e-9) << EvalJointName(static_cast<EvalJoint>(i)) << " frame " << f;
  }
}

TEST(EvalJoints, MissingJointIsNamed) {
  std::vector<std::string> names = kAsfNames;
  names.erase(std::find(names.begin(), names.end(), "rradius"));
  const Skeleton skeleton = NamedSkeleton(names);
  try {
    MakeEvalJointSet(skeleton);
    FAIL() << "expected InvalidInputError";
  } catch (const InvalidInputError& error) {
    EXPECT_THAT(error.what(), ::testing::HasSubstr("r_elbow"));
    EXPECT_THAT(error.what(), ::testing::HasSubstr("rradius"));
  }
  EXPECT_THROW(MakeEvalJointSet(NamedSkeleton({"x", "y"})), InvalidInputError);
}

TEST(EvalJoints, HeadWithoutTipUsesItsChildren) {
  // A head bone with one child (e.g. a "HeadEnd" joint) and no end site.
  const Skeleton named = NamedSkeleton(kAsfNames);
  Skeleton skeleton;
  for (Joint joint : named.joints()) {
    if (joint.name == "head") joint.end_site.reset();
    skeleton.AddJoint(joint);
  }
  Skeleton with_child;
  for (const Joint& joint : skeleton.joints()) with_child.AddJoint(joint);
  Joint top;
  top.name = "head_top";
  top.parent = with_child.JointIndex("head");
  top.offset_in_parent = Eigen::Vector3d(0, 0.2, 0.04);
  with_child.AddJoint(top);
  const EvalJointSet set = MakeEvalJointSet(with_child);
  EXPECT_LT((set.point_in_joint[static_cast<int>(EvalJoint::kHead)] -
             Eigen::Vector3d(0, 0.1, 0.02)).norm(), 1e-15);
  // A head bone with neither: an error naming it.
  EXPECT_THROW(MakeEvalJointSet(skeleton), InvalidInputError);
}

}  // namespace
}  // namespace markerless
