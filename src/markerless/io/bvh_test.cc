#include "markerless/io/bvh.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "markerless/body/humanoid.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skeleton_convert.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/random.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

using ::testing::HasSubstr;
constexpr double kPi = std::numbers::pi;
constexpr double kCmuUnit = 0.0254 / 0.45;

// A humanoid with BVH-unlike features: rest rotations, one- and two-channel joints in other
// orders, a joint without channels and translation channels on a non-root joint.
Skeleton AwkwardSkeleton() {
  const Skeleton base = MakeSampleHumanoid();
  Skeleton skeleton;
  RandomStream random(77);
  for (int j = 0; j < base.NumJoints(); ++j) {
    Joint joint = base.joint(j);
    if (j > 0) {
      const Eigen::Vector3d v(random.Normal(), random.Normal(), random.Normal());
      joint.parent_from_joint_rest = ExpRotation(v.normalized() * random.Uniform(0.0, 2.0));
      const int kind = j % 5;
      if (kind == 1) joint.channels = {DofType::kRx};
      if (kind == 2) joint.channels = {DofType::kRz, DofType::kRx};
      if (kind == 3) joint.channels.clear();
      if (kind == 4) joint.rotation_order = *EulerOrder::FromString("YXZ");
      if (j == 3) {
        joint.channels = {DofType::kTy, DofType::kRy};
        joint.parent_from_joint_rest = Eigen::Matrix3d::Identity();
      }
      joint.limits.clear();
    }
    skeleton.AddJoint(std::move(joint));
  }
  return skeleton;
}

Motion RandomMotion(const Skeleton& skeleton, int num_frames, RandomStream* random) {
  Motion motion;
  motion.frame_time = 1.0 / 30.0;
  motion.frames.resize(num_frames, skeleton.NumChannels());
  for (int f = 0; f < num_frames; ++f)
    for (int j = 0; j < skeleton.NumJoints(); ++j)
      for (std::size_t c = 0; c < skeleton.joint(j).channels.size(); ++c)
        motion.frames(f, skeleton.ChannelOffset(j) + c) =
            IsRotation(skeleton.joint(j).channels[c]) ? random->Uniform(-kPi, kPi)
                                                      : random->Uniform(-1.0, 1.0);
  return motion;
}

std::string ToBvhText(const Skeleton& skeleton, const Motion& motion,
                      const BvhWriteOptions& options = {}) {
  std::ostringstream out;
  WriteBvh(out, skeleton, motion, options);
  return out.str();
}

// ---- Real data -----------------------------------------------------------------------------------

TEST(ReadBvh, CmuFilesHaveDocumentedShapeAndUnit) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::pair<const char*, int> kFiles[] = {{"cmu_bvh/131_01.bvh", 994},
                                                {"cmu_bvh/131_03.bvh", 1102}};
  for (const auto& [name, frames] : kFiles) {
    const BvhData data = ReadBvh(testing::SharedDataFile(name));
    EXPECT_EQ(data.skeleton.NumJoints(), 31) << name;
    EXPECT_EQ(data.skeleton.NumChannels(), 96) << name;
    EXPECT_EQ(data.motion.NumFrames(), frames) << name;
    EXPECT_NEAR(data.motion.frame_time, 1.0 / 120.0, 1e-6) << name;
    EXPECT_DOUBLE_EQ(data.metres_per_unit, kCmuUnit) << name;  // detected
    EXPECT_EQ(data.skeleton.joint(0).name, "Hips");
    EXPECT_TRUE(HasIdentityRest(data.skeleton));
    // The listed channel order sets the rotation order: ZYX on the legs, ZXY on the arms.
    EXPECT_EQ(data.skeleton.joint(data.skeleton.JointIndex("LeftKnee")).rotation_order,
              EulerOrder::ZYX());
    EXPECT_EQ(data.skeleton.joint(data.skeleton.JointIndex("LeftElbow")).rotation_order,
              *EulerOrder::FromString("ZXY"));
    // Offsets converted: LeftKnee's OFFSET is 2.49329 -6.85026 0 CMU units.
    const Joint& knee = data.skeleton.joint(data.skeleton.JointIndex("LeftKnee"));
    EXPECT_NEAR(knee.offset_in_parent.y(), -6.85026 * kCmuUnit, 1e-12);
    EXPECT_TRUE(data.skeleton.joint(data.skeleton.JointIndex("Head")).end_site.has_value());
    // A person: the rest pose (arms down) is 1.3-2 m tall, head above the toes.
    JointTransforms rest;
    ComputeJointTransforms(data.skeleton, data.skeleton.RestFrame(), &rest);
    const double head = EndSitePosition(data.skeleton, rest, data.skeleton.JointIndex("Head")).y();
    const double toe = EndSitePosition(data.skeleton, rest, data.skeleton.JointIndex("LeftToe")).y();
    EXPECT_GT(head - toe, 1.3);
    EXPECT_LT(head - toe, 2.0);
    // Every value is finite and the root moves (a walk/hop of metres, not kilometres).
    ASSERT_TRUE(data.motion.frames.allFinite());
    const double travelled =
        (data.motion.frames.row(frames - 1).head<3>() - data.motion.frames.row(0).head<3>()).norm();
    EXPECT_GT(travelled, 0.5) << name;
    EXPECT_LT(travelled, 20.0) << name;
  }
}

TEST(ReadBvh, FirstFrameValuesAreConverted) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::filesystem::path path = testing::SharedDataFile("cmu_bvh/131_01.bvh");
  const BvhData data = ReadBvh(path);
  // The first motion line of the file, converted by hand.
  const std::string text = ReadFileToString(path);
  std::istringstream in(text.substr(text.find("Frame Time:")));
  std::string line;
  std::getline(in, line);
  std::getline(in, line);
  std::istringstream values(line);
  for (int c = 0; c < 96; ++c) {
    double v = 0;
    ASSERT_TRUE(values >> v);
    const double expected = c < 3 ? v * kCmuUnit : v * kPi / 180.0;
    ASSERT_NEAR(data.motion.frames(0, c), expected, 1e-12) << c;
  }
}

TEST(WriteBvh, CmuFileRoundTripsThroughFile) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const BvhData data = ReadBvh(testing::SharedDataFile("cmu_bvh/131_01.bvh"));
  const std::filesystem::path dir = testing::MakeTempDir();
  for (const auto& [unit, order] : {std::pair{0.01, EulerOrder::ZYX()},
                                    std::pair{0.001, *EulerOrder::FromString("YXZ")}}) {
    const std::filesystem::path path = dir / "walk.bvh";
    BvhWriteOptions options;
    options.metres_per_unit = unit;
    options.rotation_order = order;
    WriteBvh(path, data.skeleton, data.motion, options);
    const BvhData back = ReadBvh(path);  // unit detected again
    EXPECT_DOUBLE_EQ(back.metres_per_unit, unit);
    EXPECT_EQ(back.skeleton.NumJoints(), 31);
    EXPECT_EQ(back.skeleton.NumChannels(), 96);
    EXPECT_NEAR(back.motion.frame_time, data.motion.frame_time, 1e-15);
    const double error = MaxJointPositionDifference(data.skeleton, data.motion, back.skeleton, back.motion);
    EXPECT_LT(error, 1e-6) << "unit " << unit << " order " << order.ToString();
    RecordProperty("max_error_m_" + order.ToString(), std::to_string(error));
  }
}

// ---- Round trips of generated skeletons ----------------------------------------------------------

TEST(WriteBvh, RoundTripKeepsPositionsForEveryOrderAndUnit) {
  const Skeleton skeleton = AwkwardSkeleton();
  RandomStream random(4);
  const Motion motion = RandomMotion(skeleton, 25, &random);
  const std::filesystem::path dir = testing::MakeTempDir();
  for (const char* letters : {"ZYX", "XYZ", "YZX", "ZXY", "XZY", "YXZ"}) {
    for (const double unit : {1.0, 0.01, 0.0254, 0.001, kCmuUnit}) {
      BvhWriteOptions options;
      options.rotation_order = *EulerOrder::FromString(letters);
      options.metres_per_unit = unit;
      // Through a stream, with the unit detected ...
      const BvhData from_stream = ParseBvh(ToBvhText(skeleton, motion, options), "memory.bvh");
      EXPECT_DOUBLE_EQ(from_stream.metres_per_unit, unit);
      EXPECT_LT(MaxJointPositionDifference(skeleton, motion, from_stream.skeleton, from_stream.motion),
                1e-6)
          << letters << " " << unit;
      // ... and through a file, with the unit given.
      const std::filesystem::path path = dir / "motion.bvh";
      WriteBvh(path, skeleton, motion, options);
      const BvhData from_file = ReadBvh(path, {.metres_per_unit = unit});
      EXPECT_LT(MaxJointPositionDifference(skeleton, motion, from_file.skeleton, from_file.motion), 1e-6)
          << letters << " " << unit;
      // The written channels follow the requested order.
      for (const Joint& joint : from_file.skeleton.joints()) {
        if (!joint.channels.empty()) {
          EXPECT_EQ(joint.rotation_order, options.rotation_order);
        }
      }
    }
  }
}

TEST(WriteBvh, WritesDocumentedChannelLayout) {
  const Skeleton skeleton = AwkwardSkeleton();
  Motion motion;
  motion.frames = FrameMatrix::Zero(2, skeleton.NumChannels());
  const BvhData back = ParseBvh(ToBvhText(skeleton, motion), "layout.bvh");
  for (int j = 0; j < skeleton.NumJoints(); ++j) {
    const Joint& in = skeleton.joint(j);
    const Joint& out = back.skeleton.joint(back.skeleton.JointIndex(in.name));
    bool has_translation = false;
    for (DofType type : in.channels) has_translation |= !IsRotation(type);
    std::vector<DofType> expected;
    if (j == 0 || has_translation) expected = {DofType::kTx, DofType::kTy, DofType::kTz};
    if (j == 0 || !in.channels.empty())
      for (DofType type : {DofType::kRz, DofType::kRy, DofType::kRx}) expected.push_back(type);
    EXPECT_EQ(out.channels, expected) << in.name;
  }
  EXPECT_EQ(back.motion.NumFrames(), 2);
}

TEST(WriteBvh, RootPositionIsWrittenInItsChannels) {
  const Skeleton skeleton = MakeSampleHumanoid();
  Motion motion;
  motion.frames = FrameMatrix::Zero(1, skeleton.NumChannels());
  const std::string text = ToBvhText(skeleton, motion, {.metres_per_unit = 1.0});
  EXPECT_THAT(text, HasSubstr("ROOT root\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition "
                              "Zposition Zrotation Yrotation Xrotation\n"));
  EXPECT_THAT(text, HasSubstr("Frames: 1\nFrame Time: 0.008333333333333333\n"));
}

TEST(ReadBvh, AnyChannelOrderAndPositionChannelsOnAnyJoint) {
  const std::string text =
      "HIERARCHY\n"
      "ROOT base {\n"
      "  OFFSET 0 1 0\n"
      "  CHANNELS 4 Yrotation Xposition Xrotation Zposition\n"
      "  JOINT arm\n"
      "  {\n"
      "    OFFSET 0.5 0 0\n"
      "    CHANNELS 3 Yposition Zrotation Yrotation\n"
      "    End Site\n"
      "    {\n"
      "      OFFSET 0 0 0.25\n"
      "    }\n"
      "  }\n"
      "}\n"
      "MOTION\n"
      "Frames: 1\n"
      "Frame Time: 0.04\n"
      "30 0.2 -45 0.1 0.3 60 10\n";
  const BvhData data = ParseBvh(text, "orders.bvh", {.metres_per_unit = 1.0});
  const Skeleton& s = data.skeleton;
  ASSERT_EQ(s.NumJoints(), 2);
  EXPECT_EQ(s.joint(0).rotation_order, *EulerOrder::FromString("YXZ"));  // Y, X listed, Z added
  EXPECT_EQ(s.joint(1).rotation_order, *EulerOrder::FromString("ZYX"));
  EXPECT_EQ(data.motion.frame_time, 0.04);
  // Forward kinematics by hand: base at (0.2, 1, 0.1) turned Ry(30) Rx(-45); arm at +0.5 x plus
  // Yposition 0.3, turned Rz(60) Ry(10); the end site 0.25 along the arm's z.
  const double d = kPi / 180.0;
  const Eigen::Matrix3d base =
      AxisRotation(Axis::kY, 30 * d) * AxisRotation(Axis::kX, -45 * d);
  const Eigen::Matrix3d arm = AxisRotation(Axis::kZ, 60 * d) * AxisRotation(Axis::kY, 10 * d);
  const Eigen::Vector3d base_position(0.2, 1.0, 0.1);
  const Eigen::Vector3d arm_position = base_position + base * Eigen::Vector3d(0.5, 0.3, 0.0);
  const Eigen::Vector3d tip = arm_position + base * arm * Eigen::Vector3d(0, 0, 0.25);
  JointTransforms transforms;
  ComputeJointTransforms(s, data.motion.Frame(0), &transforms);
  EXPECT_LT((transforms[0].translation() - base_position).norm(), 1e-12);
  EXPECT_LT((transforms[1].translation() - arm_position).norm(), 1e-12);
  EXPECT_LT((EndSitePosition(s, transforms, 1) - tip).norm(), 1e-12);
}

TEST(ReadBvh, DetectsUnitsFromSkeletonSize) {
  EXPECT_EQ(DetectBvhUnit(1.8), 1.0);
  EXPECT_EQ(DetectBvhUnit(30.0), kCmuUnit);
  EXPECT_EQ(DetectBvhUnit(70.0), 0.0254);
  EXPECT_EQ(DetectBvhUnit(170.0), 0.01);
  EXPECT_EQ(DetectBvhUnit(1700.0), 0.001);
  EXPECT_FALSE(DetectBvhUnit(8.0).has_value());
  EXPECT_FALSE(DetectBvhUnit(400.0).has_value());
  EXPECT_FALSE(DetectBvhUnit(0.0).has_value());

  // A 1.75 m humanoid written with a 0.2 m unit (about 9 units across, which fits no unit) must
  // ask for an explicit scale, and read fine with one.
  const Skeleton skeleton = MakeSampleHumanoid();
  Motion motion;
  motion.frames = FrameMatrix::Zero(1, skeleton.NumChannels());
  const std::string text = ToBvhText(skeleton, motion, {.metres_per_unit = 0.2});
  try {
    ParseBvh(text, "odd_unit.bvh");
    FAIL() << "expected InvalidInputError";
  } catch (const InvalidInputError& error) {
    EXPECT_THAT(error.what(), HasSubstr("odd_unit.bvh"));
    EXPECT_THAT(error.what(), HasSubstr("scale"));
  }
  const BvhData data = ParseBvh(text, "odd_unit.bvh", {.metres_per_unit = 0.2});
  EXPECT_LT(MaxJointPositionDifference(skeleton, motion, data.skeleton, data.motion), 1e-9);
  EXPECT_THROW(ParseBvh(text, "x.bvh", {.metres_per_unit = -1.0}), InvalidInputError);
}

TEST(WriteBvh, RejectsBadMotionAndLeavesNoFile) {
  const Skeleton skeleton = MakeSampleHumanoid();
  Motion motion;
  motion.frames = FrameMatrix::Zero(3, skeleton.NumChannels());
  motion.frames(1, 4) = std::nan("");
  const std::filesystem::path path = testing::MakeTempDir() / "bad.bvh";
  EXPECT_THROW(WriteBvh(path, skeleton, motion), InvalidInputError);
  EXPECT_FALSE(std::filesystem::exists(path));
  motion.frames.resize(3, skeleton.NumChannels() - 1);
  motion.frames.setZero();
  EXPECT_THROW(WriteBvh(path, skeleton, motion), InvalidInputError);
  EXPECT_THROW(WriteBvh(path, skeleton, Motion{}, {.metres_per_unit = 0.0}), InvalidInputError);
  for (const char* name : {"left\nhip", "a {", "two  spaces", " lead"}) {
    Skeleton named;
    Joint root;
    root.name = name;
    named.AddJoint(root);
    Motion empty;
    empty.frames.resize(1, 0);
    EXPECT_THROW(WriteBvh(path, named, empty), InvalidInputError) << name;
  }
  {
    // A name with single spaces survives.
    Skeleton named;
    Joint root;
    root.name = "Left Up Leg";
    root.end_site = Eigen::Vector3d(0, 1.7, 0);
    named.AddJoint(root);
    Motion one;
    one.frames = FrameMatrix::Zero(1, 0);
    std::ostringstream out;
    WriteBvh(out, named, one);
    EXPECT_EQ(ParseBvh(out.str(), "named.bvh").skeleton.joint(0).name, "Left Up Leg");
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_TRUE(std::filesystem::is_empty(path.parent_path()));
}

// ---- Bad input ------------------------------------------------------------------------------------

const char kGood[] =
    "HIERARCHY\n"                                          // 1
    "ROOT hips\n"                                          // 2
    "{\n"                                                  // 3
    "  OFFSET 0 0 0\n"                                     // 4
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"  // 5
    "  JOINT knee\n"                                       // 6
    "  {\n"                                                // 7
    "    OFFSET 0 -40 0\n"                                 // 8
    "    CHANNELS 1 Xrotation\n"                           // 9
    "    End Site\n"                                       // 10
    "    {\n"                                              // 11
    "      OFFSET 0 -45 0\n"                               // 12
    "    }\n"                                              // 13
    "  }\n"                                                // 14
    "}\n"                                                  // 15
    "MOTION\n"                                             // 16
    "Frames: 2\n"                                          // 17
    "Frame Time: 0.01\n"                                   // 18
    "1 90 3 4 5 6 7\n"                                     // 19
    "1 91 3 4 5 6 8\n";                                    // 20

// Replaces the first occurrence of `from` in kGood.
std::string Edited(const std::string& from, const std::string& to) {
  std::string text = kGood;
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

struct BadCase {
  std::string name;
  std::string text;
  std::size_t line;
  std::vector<std::string> message_parts;
};

TEST(ReadBvh, BadInputNamesFileLineAndValue) {
  ASSERT_NO_THROW(ParseBvh(kGood, "good.bvh", {.metres_per_unit = 0.01}));
  const std::vector<BadCase> cases = {
      {"extra brace", Edited("  }\n}\n", "  }\n}\n}\n"), 16, {"unbalanced '}'"}},
      {"missing brace", Edited("    }\n  }\n", "    }\n"), 15, {"MOTION", "not closed", "unbalanced"}},
      {"unknown keyword", Edited("    OFFSET 0 -40 0", "    OFSET 0 -40 0"), 8, {"unknown keyword 'OFSET'"}},
      {"bad channel", Edited("CHANNELS 1 Xrotation", "CHANNELS 1 Xrotatoin"), 9, {"'Xrotatoin'", "knee"}},
      {"channel count", Edited("CHANNELS 1 Xrotation", "CHANNELS 7 Xrotation"), 9, {"'7'"}},
      {"nan offset", Edited("OFFSET 0 -40 0", "OFFSET 0 nan 0"), 8, {"'nan'", "not a finite number"}},
      {"inf value", Edited("1 91 3 4 5 6 8", "1 91 3 inf 5 6 8"), 20, {"'inf'", "value 4", "hips Zrotation"}},
      {"non-numeric value", Edited("1 91 3 4 5 6 8", "1 91 3 4 five 6 8"), 20, {"'five'", "not a number"}},
      {"non-numeric offset", Edited("OFFSET 0 -45 0", "OFFSET 0 -45 zero"), 12, {"'zero'", "End Site"}},
      {"too few values", Edited("1 91 3 4 5 6 8", "1 91 3 4 5 6"), 20, {"expected 7 values", "found 6"}},
      {"too many values", Edited("1 90 3 4 5 6 7", "1 90 3 4 5 6 7 8"), 19, {"expected 7 values", "found 8"}},
      {"too few lines", Edited("Frames: 2", "Frames: 3"), 20, {"3 frames", "found 2"}},
      {"too many lines", Edited("Frames: 2", "Frames: 1"), 20, {"unexpected '1'"}},
      {"bad frame count", Edited("Frames: 2", "Frames: two"), 17, {"'two'"}},
      {"bad frame time", Edited("Frame Time: 0.01", "Frame Time: -0.01"), 18, {"'-0.01'"}},
      {"missing motion", std::string(kGood).substr(0, std::string(kGood).find("MOTION")), 15, {"missing MOTION"}},
      {"duplicate name", Edited("JOINT knee", "JOINT hips"), 6, {"duplicate joint name 'hips'"}},
      {"duplicate channel", Edited("CHANNELS 1 Xrotation", "CHANNELS 2 Xrotation Xrotation"), 9, {"twice"}},
      {"missing offset", Edited("    OFFSET 0 -40 0\n", ""), 13, {"knee", "no OFFSET"}},
      {"no hierarchy", Edited("HIERARCHY", "HIERARCHIE"), 1, {"'HIERARCHIE'"}},
      {"bad end", Edited("End Site", "End Sight"), 10, {"'End Sight'"}},
  };
  for (const BadCase& c : cases) {
    try {
      ParseBvh(c.text, "bad.bvh", {.metres_per_unit = 0.01});
      ADD_FAILURE() << c.name << ": expected a ParseError";
    } catch (const ParseError& error) {
      EXPECT_EQ(error.line(), c.line) << c.name << ": " << error.what();
      EXPECT_THAT(error.what(), HasSubstr("bad.bvh:" + std::to_string(c.line) + ": ")) << c.name;
      for (const std::string& part : c.message_parts)
        EXPECT_THAT(error.what(), HasSubstr(part)) << c.name;
    }
  }
}

TEST(ReadBvh, KeywordsMaySpanLinesAndBracesShareLines) {
  std::string text = Edited("Frame Time: 0.01", "Frame\nTime:\n  0.01");
  const std::size_t at = text.find("ROOT hips\n{");
  text.replace(at, 11, "ROOT hips {");
  const BvhData data = ParseBvh(text, "split.bvh", {.metres_per_unit = 0.01});
  EXPECT_EQ(data.motion.frame_time, 0.01);
  EXPECT_EQ(data.motion.NumFrames(), 2);
  EXPECT_EQ(data.skeleton.joint(0).name, "hips");
  EXPECT_NEAR(data.motion.frames(1, 6), 8 * kPi / 180, 1e-15);
}

TEST(ReadBvh, MissingFileIsIoError) {
  EXPECT_THROW(ReadBvh(testing::MakeTempDir() / "absent.bvh"), IoError);
}

// Parsing must end in a result or a markerless::Error, never anything else (or a crash: run
// under ASan with -DMARKERLESS_SANITIZE=address).
void ExpectParsesOrThrowsError(const std::string& text, const std::string& what) {
  try {
    ParseBvh(text, "fuzz.bvh");
  } catch (const Error&) {
  } catch (const std::exception& error) {
    ADD_FAILURE() << what << ": unexpected " << typeid(error).name() << ": " << error.what();
  }
}

TEST(ReadBvh, GarbageNeverCrashes) {
  RandomStream random(99);
  for (int trial = 0; trial < 300; ++trial) {
    std::string text(random.Index(2000), '\0');
    for (char& c : text) c = static_cast<char>(random.Index(256));
    ExpectParsesOrThrowsError(text, "random bytes");
    // Random tokens from the BVH vocabulary.
    static const char* kWords[] = {"HIERARCHY", "ROOT", "JOINT", "End", "Site", "{", "}",
                                   "OFFSET", "CHANNELS", "3", "6", "Xrotation", "Yposition",
                                   "MOTION", "Frames:", "Frame", "Time:", "0.1", "-1e308",
                                   "1e999", "nan", "\n", "\n", "a"};
    std::string words;
    const int n = static_cast<int>(random.Index(300));
    for (int k = 0; k < n; ++k) words += std::string(kWords[random.Index(std::size(kWords))]) + " ";
    ExpectParsesOrThrowsError(words, "random tokens");
    // Mutations of a valid file.
    std::string mutated = kGood;
    for (int k = 0; k < 3; ++k)
      mutated[random.Index(mutated.size())] = static_cast<char>(random.Index(256));
    ExpectParsesOrThrowsError(mutated, "mutated");
  }
}

TEST(ReadBvh, TruncatedRealFilesFailCleanly) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  for (const char* name : {"cmu_bvh/131_01.bvh", "cmu_bvh/131_03.bvh"}) {
    const std::string text = ReadFileToString(testing::SharedDataFile(name));
    // Byte mutations of the hierarchy and the first frames.
    const std::size_t frames_start = text.find('\n', text.find("Frame Time:")) + 1;
    const std::size_t two_frames_end = text.find('\n', text.find('\n', frames_start) + 1) + 1;
    const std::string head = text.substr(0, text.find("MOTION")) +
                             "MOTION\nFrames: 2\nFrame Time: 0.0083333\n" +
                             text.substr(frames_start, two_frames_end - frames_start);
    ASSERT_EQ(ParseBvh(head, name).motion.NumFrames(), 2);
    RandomStream random(7);
    for (int trial = 0; trial < 300; ++trial) {
      std::string mutated = head;
      const int edits = 1 + static_cast<int>(random.Index(4));
      for (int k = 0; k < edits; ++k) {
        const std::size_t at = random.Index(mutated.size());
        switch (random.Index(3)) {
          case 0: mutated[at] = static_cast<char>(random.Index(256)); break;
          case 1: mutated.erase(at, 1 + random.Index(20)); break;
          default: mutated.insert(at, mutated.substr(random.Index(mutated.size()), 12));
        }
      }
      ExpectParsesOrThrowsError(mutated, "mutated real file");
    }
    const std::size_t last_line = text.rfind('\n', text.size() - 2) + 1;
    const std::size_t motion = text.find("MOTION");
    // Densely through the hierarchy, sparsely through the frames.
    for (std::size_t n = 0; n < text.size(); n += n < motion + 200 ? 13 : 20011) {
      const std::string truncated = text.substr(0, n);
      try {
        ParseBvh(truncated, name);
        EXPECT_GE(n, last_line) << "truncated at " << n << " parsed";
      } catch (const ParseError& error) {
        EXPECT_THAT(error.what(), HasSubstr(name));
      } catch (const std::exception& error) {
        ADD_FAILURE() << "truncated at " << n << ": " << error.what();
      }
    }
  }
}

}  // namespace
}  // namespace markerless
