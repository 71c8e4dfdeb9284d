#include "markerless/pipeline/convert.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "markerless/body/kinematics.h"
#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/io/bvh.h"
#include "markerless/io/motion_io.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

using ::testing::HasSubstr;

// Largest distance between corresponding joint origins (by name; roots always correspond) over
// the frames of `b`, which shows frames first_a.. of `a`.
double MaxPositionDifference(const SkeletonMotion& a, const SkeletonMotion& b, int first_a = 0) {
  double worst = 0.0;
  for (int f = 0; f < b.motion.NumFrames(); ++f) {
    const std::vector<Eigen::Vector3d> pa = ComputeJointPositions(a.skeleton, a.motion.Frame(first_a + f));
    const std::vector<Eigen::Vector3d> pb = ComputeJointPositions(b.skeleton, b.motion.Frame(f));
    for (int j = 0; j < a.skeleton.NumJoints(); ++j) {
      const int k = j == 0 ? 0 : b.skeleton.JointIndex(a.skeleton.joint(j).name);
      worst = std::max(worst, (pa[j] - pb[k]).norm());
    }
  }
  return worst;
}

std::vector<std::string> Names(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(ConvertMotion, AsfAmcToBvhAndBack) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::filesystem::path dir = testing::MakeTempDir();
  const std::string asf = testing::SharedDataFile("cmu_asf_amc/07-walk.asf").string();
  const std::string amc = testing::SharedDataFile("cmu_asf_amc/07_05-walk.amc").string();
  const SkeletonMotion original = ReadMotionFiles({asf, amc});

  ConvertOptions to_bvh;
  to_bvh.skeleton = asf;
  to_bvh.motion = amc;
  to_bvh.outputs = {dir / "walk.bvh"};
  to_bvh.out_unit = "mm";
  to_bvh.rotation_order = "XYZ";
  const ConvertSummary summary = ConvertMotion(to_bvh);
  EXPECT_EQ(summary.num_frames, 517);
  EXPECT_EQ(summary.num_joints, original.skeleton.NumJoints());
  EXPECT_NEAR(summary.seconds, 517 / 120.0, 1e-9);
  EXPECT_THAT(summary.ToString(), HasSubstr("517 frames"));
  const BvhData bvh = ReadBvh(dir / "walk.bvh");
  EXPECT_DOUBLE_EQ(bvh.metres_per_unit, 0.001);
  EXPECT_EQ(bvh.skeleton.joint(1).rotation_order, EulerOrder::XYZ());
  EXPECT_LT(MaxPositionDifference(original, {bvh.skeleton, bvh.motion}), 1e-6);

  ConvertOptions to_asf;
  to_asf.motion = dir / "walk.bvh";
  to_asf.outputs = {dir / "w.asf", dir / "w.amc"};
  ConvertMotion(to_asf);
  const SkeletonMotion back = ReadMotionFiles({dir / "w.asf", dir / "w.amc"});
  const double error = MaxPositionDifference(original, back);
  EXPECT_LT(error, 1e-4);
  std::printf("convert AMC -> BVH (mm, XYZ) -> AMC: max joint position error %.3g m\n", error);
}

TEST(ConvertMotion, BvhFrameRangeToBvhAndAsfRestPose) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::filesystem::path dir = testing::MakeTempDir();
  const std::filesystem::path input = testing::SharedDataFile("cmu_bvh/131_03.bvh");
  const SkeletonMotion original = ReadMotionFiles({input});
  ConvertOptions options;
  options.motion = input;
  options.outputs = {dir / "cut.bvh"};
  options.frames = "100:349";  // both ends included
  options.out_unit = "m";
  const ConvertSummary summary = ConvertMotion(options);
  EXPECT_EQ(summary.num_frames, 250);
  const SkeletonMotion cut = ReadMotionFiles({dir / "cut.bvh"});
  ASSERT_EQ(cut.motion.NumFrames(), 250);
  EXPECT_LT(MaxPositionDifference(original, cut, 100), 1e-6);

  // ASF alone in, ASF/AMC out: the rest pose, one frame.
  options.motion = dir / "cut.bvh";
  options.outputs = {dir / "c.asf"};
  options.frames = ":0";
  ConvertMotion(options);
  ConvertOptions rest;
  rest.skeleton = dir / "c.asf";
  rest.outputs = {dir / "r.asf", dir / "r.amc"};
  EXPECT_EQ(ConvertMotion(rest).num_frames, 1);
  EXPECT_EQ(ReadMotionFiles({dir / "r.asf", dir / "r.amc"}).motion.NumFrames(), 1);
}

TEST(ConvertMotion, FailuresWriteNoOutput) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::filesystem::path dir = testing::MakeTempDir();
  const std::filesystem::path input = testing::SharedDataFile("cmu_bvh/131_01.bvh");
  auto expect_fails = [&](ConvertOptions options, const std::string& message_part) {
    try {
      ConvertMotion(options);
      ADD_FAILURE() << "expected an error mentioning " << message_part;
    } catch (const Error& error) {
      EXPECT_THAT(error.what(), HasSubstr(message_part));
    }
    EXPECT_TRUE(Names(dir).empty()) << "left " << Names(dir).front();
  };
  ConvertOptions options;
  options.motion = input;
  options.outputs = {dir / "out.asf", dir / "out.amc"};
  options.frames = "900:2000";  // beyond the 994 frames
  expect_fails(options, "0..993");
  options.frames = "abc";
  expect_fails(options, "'abc'");
  options.frames = "";
  options.rotation_order = "XXY";
  expect_fails(options, "XXY");
  options.rotation_order = "ZYX";
  options.out_unit = "furlong";
  expect_fails(options, "furlong");
  options.out_unit = "cm";
  options.bvh_scale = 0.3;  // a scale is fine, but the output combination is not
  options.outputs = {dir / "out.amc", dir / "out.bvh"};
  expect_fails(options, "cannot write");
  options.outputs = {dir / "out.bvh"};
  options.motion = dir / "missing.bvh";
  expect_fails(options, "missing.bvh");
}

TEST(ConvertMotion, TruncatedInputIsParseErrorAndNoOutput) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::filesystem::path dir = testing::MakeTempDir();
  const std::string text = ReadFileToString(testing::SharedDataFile("cmu_bvh/131_01.bvh"));
  const std::filesystem::path truncated = dir / "truncated.bvh";
  WriteFileAtomically(truncated, [&](std::ostream& out) { out << text.substr(0, text.size() / 2); });
  ConvertOptions options;
  options.motion = truncated;
  options.outputs = {dir / "out.bvh"};
  EXPECT_THROW(ConvertMotion(options), ParseError);
  EXPECT_EQ(Names(dir), std::vector<std::string>{"truncated.bvh"});
}

TEST(ConvertMotion, UnitsAndExistingOutputs) {
  EXPECT_DOUBLE_EQ(MetresPerUnitFromName("inch"), 0.0254);
  EXPECT_THROW(MetresPerUnitFromName("yard"), InvalidInputError);
  // An existing output is replaced only with overwrite.
  const std::filesystem::path dir = testing::MakeTempDir();
  const std::filesystem::path skeleton = dir / "humanoid.asf";
  const Skeleton humanoid = MakeSampleHumanoid();
  WriteMotionFiles({skeleton}, humanoid, MakeWalkMotion(humanoid));
  ConvertOptions options;
  options.skeleton = skeleton;  // alone: the rest pose
  options.outputs = {dir / "rest.bvh"};
  EXPECT_EQ(ConvertMotion(options).num_frames, 1);
  const std::string first = ReadFileToString(dir / "rest.bvh");
  options.out_unit = "m";
  try {
    ConvertMotion(options);
    ADD_FAILURE() << "no error for an existing output";
  } catch (const InvalidInputError& error) {
    EXPECT_THAT(error.what(), HasSubstr("--overwrite"));
  }
  EXPECT_EQ(ReadFileToString(dir / "rest.bvh"), first);
  options.overwrite = true;
  ConvertMotion(options);
  EXPECT_NE(ReadFileToString(dir / "rest.bvh"), first);
  // A BVH motion takes no --skeleton; an AMC needs one.
  options.motion = dir / "rest.bvh";
  EXPECT_THROW(ConvertMotion(options), InvalidInputError);
  options.skeleton.clear();
  options.motion = dir / "walk.amc";
  EXPECT_THROW(ConvertMotion(options), InvalidInputError);
}

}  // namespace
}  // namespace markerless
