#include "markerless/exe/body_commands.h"

#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "markerless/exe/commands.h"
#include "markerless/image/image_io.h"
#include "markerless/io/body_file.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

int CountFiles(const std::filesystem::path& dir) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) count += entry.is_regular_file();
  return count;
}

TEST(BodyCommand, BuildsAndSavesBuiltInBodies) {
  const auto dir = testing::MakeTempDir();
  for (const char* skin : {"procedural", "cylinders"}) {
    BodyCommandOptions options;
    options.skin = skin;
    options.output = dir / (std::string(skin) + ".glb");
    const BodyModel body = BuildBodyImpl(options);
    EXPECT_EQ(body.layout.Size(), 25) << skin;
    const BodyModel loaded = LoadBody(options.output);
    EXPECT_EQ(loaded.skin.NumVertices(), body.skin.NumVertices());
    EXPECT_EQ(loaded.layout.Size(), 25);
    const nlohmann::json summary = SummariseFile(options.output);
    EXPECT_EQ(summary["vertices"], body.skin.NumVertices());
    EXPECT_EQ(summary["dof"], 25);
  }
}

TEST(BodyCommand, BadSkinOrOutputWritesNothing) {
  const auto dir = testing::MakeTempDir();
  BodyCommandOptions options;
  options.skin = "no_such_skin";
  options.output = dir / "body.glb";
  EXPECT_THROW(BuildBodyImpl(options), InvalidInputError);
  options.skin = "procedural";
  options.output = dir / "body.txt";
  EXPECT_THROW(BuildBodyImpl(options), InvalidInputError);
  EXPECT_EQ(CountFiles(dir), 0);
}

TEST(PoseCommand, WritesObjAndPngOfTheBindPose) {
  const auto dir = testing::MakeTempDir();
  PoseCommandOptions options;
  options.body = "cylinders";
  options.output_prefix = dir / "rest";
  options.width = 200;
  options.height = 300;
  const PoseResult result = PoseImpl(options);
  EXPECT_GT(result.num_vertices, 100);
  const RgbImage picture = ReadImageRgb(result.png_path);
  EXPECT_EQ(picture.width, 200);
  EXPECT_EQ(picture.height, 300);
  // The body covers a good part of the picture: count pixels that differ from the corner.
  int covered = 0;
  for (int y = 0; y < picture.height; ++y)
    for (int x = 0; x < picture.width; ++x)
      covered += picture.at(x, y, 0) != picture.at(0, 0, 0);
  EXPECT_GT(covered, 200 * 300 / 20);
  EXPECT_NE(ReadFileToString(result.obj_path).find("\nf "), std::string::npos);
}

TEST(PoseCommand, FrameOutsideMotionIsAnError) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const auto dir = testing::MakeTempDir();
  PoseCommandOptions options;
  options.body = "cylinders";
  options.motion = {testing::SharedDataFile("cmu_asf_amc/07-walk.asf"),
                    testing::SharedDataFile("cmu_asf_amc/07_05-walk.amc")};
  options.frame = 100000;
  options.output_prefix = dir / "pose";
  EXPECT_THROW(PoseImpl(options), InvalidInputError);
  EXPECT_EQ(CountFiles(dir), 0);
  options.frame = 100;
  options.view = "camera";
  const PoseResult result = PoseImpl(options);
  EXPECT_TRUE(std::filesystem::exists(result.png_path));
}

TEST(InfoCommand, SummarisesRealFiles) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const auto asf = testing::SharedDataFile("cmu_asf_amc/07-walk.asf");
  const nlohmann::json skeleton = SummariseFile(asf);
  EXPECT_EQ(skeleton["joints"], 31);
  EXPECT_EQ(skeleton["channels"], 62);
  EXPECT_EQ(skeleton["dof"], 25);
  const nlohmann::json motion =
      SummariseFile(testing::SharedDataFile("cmu_asf_amc/07_05-walk.amc"), asf);
  EXPECT_EQ(motion["frames"], 517);
  const nlohmann::json bvh = SummariseFile(testing::SharedDataFile("cmu_bvh/131_01.bvh"));
  EXPECT_EQ(bvh["frames"], 994);
  EXPECT_EQ(bvh["joints"], 31);
  EXPECT_NE(FormatSummary(bvh).find("frames: 994"), std::string::npos);
  EXPECT_THROW(SummariseFile(testing::SharedDataFile("cmu_asf_amc/07_05-walk.amc")),
               InvalidInputError);
  EXPECT_THROW(SummariseFile(testing::SharedDataFile("README.md")), InvalidInputError);
}

TEST(DemoCommand, WritesAReportWithExactRoundTrips) {
  const auto dir = testing::MakeTempDir();
  const std::string out = (dir / "report").string();
  std::vector<std::string> args = {"markerless demo", "--out", out, "--seconds", "0.5",
                                   "--pictures", "2"};
  std::vector<char*> argv;
  for (std::string& arg : args) argv.push_back(arg.data());
  ASSERT_EQ(RunDemo(static_cast<int>(argv.size()), argv.data()), 0);
  const nlohmann::json summary = nlohmann::json::parse(ReadFileToString(dir / "report/summary.json"));
  EXPECT_LT(summary["round_trip_max_joint_error_mm"]["bvh"].get<double>(), 0.1);
  EXPECT_LT(summary["round_trip_max_joint_error_mm"]["asf_amc"].get<double>(), 0.1);
  EXPECT_TRUE(std::filesystem::exists(dir / "report/contact_sheet.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "report/body_procedural.glb"));
  EXPECT_FALSE(std::filesystem::exists(dir / "report.partial"));
  // Without --overwrite an existing report is kept and the command fails.
  EXPECT_THROW(RunDemo(static_cast<int>(argv.size()), argv.data()), InvalidInputError);
  EXPECT_TRUE(std::filesystem::exists(dir / "report/summary.json"));
}

}  // namespace
}  // namespace markerless
