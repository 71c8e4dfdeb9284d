#include "markerless/exe/convert_command.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "markerless/body/kinematics.h"
#include "markerless/exe/commands.h"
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
  SplitConvertPaths({asf, amc, (dir / "walk.bvh").string()}, &to_bvh);
  ASSERT_EQ(to_bvh.inputs.size(), 2u);
  to_bvh.out_unit = "mm";
  to_bvh.rotation_order = "XYZ";
  const ConvertSummary summary = ConvertMotionImpl(to_bvh);
  EXPECT_EQ(summary.num_frames, 517);
  EXPECT_EQ(summary.num_joints, original.skeleton.NumJoints());
  EXPECT_NEAR(summary.seconds, 517 / 120.0, 1e-9);
  EXPECT_THAT(summary.ToString(), HasSubstr("517 frames"));
  const BvhData bvh = ReadBvh(dir / "walk.bvh");
  EXPECT_DOUBLE_EQ(bvh.metres_per_unit, 0.001);
  EXPECT_EQ(bvh.skeleton.joint(1).rotation_order, EulerOrder::XYZ());
  EXPECT_LT(MaxPositionDifference(original, {bvh.skeleton, bvh.motion}), 1e-6);

  ConvertOptions to_asf;
  SplitConvertPaths({(dir / "walk.bvh").string(), (dir / "w.asf").string(),
                     (dir / "w.amc").string()},
                    &to_asf);
  ASSERT_EQ(to_asf.outputs.size(), 2u);
  ConvertMotionImpl(to_asf);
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
  options.inputs = {input};
  options.outputs = {dir / "cut.bvh"};
  options.frames = "100:350";
  options.out_unit = "m";
  const ConvertSummary summary = ConvertMotionImpl(options);
  EXPECT_EQ(summary.num_frames, 250);
  const SkeletonMotion cut = ReadMotionFiles({dir / "cut.bvh"});
  ASSERT_EQ(cut.motion.NumFrames(), 250);
  EXPECT_LT(MaxPositionDifference(original, cut, 100), 1e-6);

  // ASF alone in, ASF/AMC out: the rest pose, one frame.
  options.inputs = {dir / "cut.bvh"};
  options.outputs = {dir / "c.asf"};
  options.frames = ":1";
  ConvertMotionImpl(options);
  ConvertOptions rest;
  SplitConvertPaths({(dir / "c.asf").string(), (dir / "r.asf").string(), (dir / "r.amc").string()},
                    &rest);
  ASSERT_EQ(rest.inputs.size(), 1u);
  EXPECT_EQ(ConvertMotionImpl(rest).num_frames, 1);
  EXPECT_EQ(ReadMotionFiles({dir / "r.asf", dir / "r.amc"}).motion.NumFrames(), 1);
}

TEST(ConvertMotion, FailuresWriteNoOutput) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::filesystem::path dir = testing::MakeTempDir();
  const std::filesystem::path input = testing::SharedDataFile("cmu_bvh/131_01.bvh");
  auto expect_fails = [&](ConvertOptions options, const std::string& message_part) {
    try {
      ConvertMotionImpl(options);
      ADD_FAILURE() << "expected an error mentioning " << message_part;
    } catch (const Error& error) {
      EXPECT_THAT(error.what(), HasSubstr(message_part));
    }
    EXPECT_TRUE(Names(dir).empty()) << "left " << Names(dir).front();
  };
  ConvertOptions options;
  options.inputs = {input};
  options.outputs = {dir / "out.asf", dir / "out.amc"};
  options.frames = "900:2000";  // beyond the 994 frames
  expect_fails(options, "994 frames");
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
  options.inputs = {dir / "missing.bvh"};
  expect_fails(options, "missing.bvh");
}

TEST(ConvertMotion, TruncatedInputIsParseErrorAndNoOutput) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::filesystem::path dir = testing::MakeTempDir();
  const std::string text = ReadFileToString(testing::SharedDataFile("cmu_bvh/131_01.bvh"));
  const std::filesystem::path truncated = dir / "truncated.bvh";
  WriteFileAtomically(truncated, [&](std::ostream& out) { out << text.substr(0, text.size() / 2); });
  ConvertOptions options;
  options.inputs = {truncated};
  options.outputs = {dir / "out.bvh"};
  EXPECT_THROW(ConvertMotionImpl(options), ParseError);
  EXPECT_EQ(Names(dir), std::vector<std::string>{"truncated.bvh"});
}

TEST(ConvertMotion, SplitsPathsAndParsesRanges) {
  ConvertOptions options;
  SplitConvertPaths({"a.asf", "b.amc", "c.bvh"}, &options);
  EXPECT_EQ(options.inputs.size(), 2u);
  EXPECT_EQ(options.outputs, std::vector<std::filesystem::path>{"c.bvh"});
  SplitConvertPaths({"a.bvh", "b.asf", "c.amc"}, &options);
  EXPECT_EQ(options.inputs.size(), 1u);
  EXPECT_EQ(options.outputs.size(), 2u);
  SplitConvertPaths({"a.asf", "b.asf", "c.amc"}, &options);
  EXPECT_EQ(options.inputs.size(), 1u);
  EXPECT_THROW(SplitConvertPaths({"a.asf", "b.amc"}, &options), InvalidInputError);
  EXPECT_THROW(SplitConvertPaths({"a.bvh"}, &options), InvalidInputError);

  EXPECT_EQ(ParseFrameRange("", 10), std::make_pair(0, 10));
  EXPECT_EQ(ParseFrameRange("2:5", 10), std::make_pair(2, 5));
  EXPECT_EQ(ParseFrameRange("3:", 10), std::make_pair(3, 10));
  EXPECT_EQ(ParseFrameRange(":4", 10), std::make_pair(0, 4));
  for (const char* bad : {"5", "5:5", "6:2", "0:11", "-1:3", "a:b", "1:2:3", "1.5:3"})
    EXPECT_THROW(ParseFrameRange(bad, 10), InvalidInputError) << bad;
  EXPECT_DOUBLE_EQ(MetresPerUnitFromName("inch"), 0.0254);
  EXPECT_THROW(MetresPerUnitFromName("yard"), InvalidInputError);
}

TEST(ConvertMotion, CommandLineHelpAndBadFlags) {
  auto run = [](std::vector<std::string> args) {
    args.insert(args.begin(), "markerless convert");
    std::vector<char*> argv;
    for (std::string& arg : args) argv.push_back(arg.data());
    return RunConvert(static_cast<int>(argv.size()), argv.data());
  };
  ::testing::internal::CaptureStdout();
  EXPECT_EQ(run({"--help"}), 0);
  const std::string help = ::testing::internal::GetCapturedStdout();
  for (const char* flag : {"--bvh-scale", "--out-unit", "--rotation-order", "--frames", "Examples"})
    EXPECT_THAT(help, HasSubstr(flag));
  ::testing::internal::CaptureStderr();
  EXPECT_NE(run({"a.bvh", "b.bvh", "--out-unit", "furlong"}), 0);
  EXPECT_NE(run({"a.bvh"}), 0);  // at least two files
  ::testing::internal::GetCapturedStderr();
}

}  // namespace
}  // namespace markerless
