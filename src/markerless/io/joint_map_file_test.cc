#include "markerless/io/joint_map_file.h"

#include <gtest/gtest.h>

#include <string>

#include "markerless/body/humanoid.h"
#include "markerless/body/joint_map.h"
#include "markerless/util/error.h"

namespace markerless {
namespace {

// The humanoid with every joint renamed "rig:bone_<index>": no convention names it.
Skeleton AnonymousRig() {
  const Skeleton humanoid = MakeSampleHumanoid();
  Skeleton rig;
  for (int j = 0; j < humanoid.NumJoints(); ++j) {
    Joint joint = humanoid.joint(j);
    joint.name = "rig:bone_" + std::to_string(j);
    rig.AddJoint(joint);
  }
  return rig;
}

TEST(JointMapFile, ParsesAndRenamesARigSoItsJointsArePlaced) {
  const Skeleton humanoid = MakeSampleHumanoid();
  const Skeleton rig = AnonymousRig();
  ASSERT_FALSE(DetectJointNaming(rig).has_value());
  // A message for a person: the closest convention, what it lacks, the rig's joints, the fix.
  const std::string problem = JointNamingProblem(rig);
  EXPECT_NE(problem.find("l_hip"), std::string::npos) << problem;
  EXPECT_NE(problem.find("rig:bone_3"), std::string::npos) << problem;
  EXPECT_NE(problem.find("--joint-map"), std::string::npos) << problem;
  // A map naming each canonical joint of the humanoid ("bone_N" without the prefix works too).
  std::string text = "{";
  for (int j = 0; j < humanoid.NumJoints(); ++j) {
    const std::optional<std::string> canonical = CanonicalJointName(humanoid, j);
    if (!canonical) continue;
    text += (text.size() > 1 ? ", \"" : "\"") + *canonical + "\": \"bone_" + std::to_string(j) + "\"";
  }
  text += "}";
  const JointNameMap map = ParseJointMap(text, "map.json");
  EXPECT_GE(map.size(), 15u);
  const Skeleton renamed = RenameJointsToCanonical(rig, map, "map.json");
  ASSERT_EQ(DetectJointNaming(renamed), JointNaming::kHAnim);
  for (const char* name : {"humanoid_root", "l_knee", "r_wrist", "skullbase"})
    EXPECT_EQ(FindJointByCanonicalName(renamed, name), FindJointByCanonicalName(humanoid, name))
        << name;
  EXPECT_EQ(renamed.joint(1).offset_in_parent, rig.joint(1).offset_in_parent);
}

TEST(JointMapFile, BadMapsAreRefusedNamingTheFileAndKey) {
  const Skeleton rig = AnonymousRig();
  EXPECT_THROW(ParseJointMap("[1, 2]", "map.json"), ParseError);
  EXPECT_THROW(ParseJointMap("{}", "map.json"), ParseError);
  EXPECT_THROW(ParseJointMap("{\"l_hip\": 3}", "map.json"), ParseError);
  EXPECT_THROW(ParseJointMap("{\"l_hip\": \"bone_1\",", "map.json"), ParseError);
  try {
    ParseJointMap("{\n  \"left_thigh\": \"bone_1\"\n}", "map.json");
    FAIL() << "an unknown joint name was accepted";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("map.json:2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("left_thigh"), std::string::npos) << e.what();
  }
  try {
    RenameJointsToCanonical(rig, {{"l_hip", "no_such_bone"}}, "map.json");
    FAIL() << "a missing rig joint was accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_bone"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("rig:bone_0"), std::string::npos) << e.what();
  }
  EXPECT_THROW(RenameJointsToCanonical(rig, {{"l_hip", "bone_1"}, {"r_hip", "bone_1"}}, "m"),
               InvalidInputError);
}

TEST(JointMapFile, MixamoNamesWithANamespaceAreDetected) {
  // The humanoid's CMU names in their Mixamo form, "mixamorig:" in front.
  const Skeleton humanoid = MakeSampleHumanoid();
  Skeleton mixamo;
  for (int j = 0; j < humanoid.NumJoints(); ++j) {
    Joint joint = humanoid.joint(j);
    if (const std::optional<std::string> canonical = CanonicalJointName(humanoid, j))
      if (const std::optional<std::string> name = ConventionJointName(*canonical, JointNaming::kMixamo))
        joint.name = "mixamorig:" + *name;
    mixamo.AddJoint(joint);
  }
  ASSERT_EQ(DetectJointNaming(mixamo), JointNaming::kMixamo);
  for (const char* name : {"humanoid_root", "l_hip", "l_elbow", "r_ankle", "vc7", "skullbase"})
    EXPECT_EQ(FindJointByCanonicalName(mixamo, name), FindJointByCanonicalName(humanoid, name))
        << name;
}

}  // namespace
}  // namespace markerless
