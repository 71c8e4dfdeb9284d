#include "markerless/pipeline/demo.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <functional>
#include <vector>

#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

TEST(DemoPipeline, WritesAReportWithExactRoundTrips) {
  const auto dir = testing::MakeTempDir();
  DemoOptions options;
  options.out = dir / "report";
  options.seconds = 0.5;
  options.particles = 40;
  options.layers = 3;
  options.picture_frames = 2;
  int steps = 0;
  const DemoSummary result = RunDemoPipeline(options, [&](const DemoProgress& p) {
    if (p.total == 0) {
      EXPECT_EQ(p.step, ++steps);
    }
  });
  EXPECT_EQ(steps, 9);
  EXPECT_LT(result.bvh_round_trip_mm, 0.1);
  const nlohmann::json summary = nlohmann::json::parse(ReadFileToString(dir / "report/summary.json"));
  EXPECT_LT(summary["round_trip_max_joint_error_mm"]["bvh"].get<double>(), 0.1);
  EXPECT_LT(summary["round_trip_max_joint_error_mm"]["asf_amc"].get<double>(), 0.1);
  EXPECT_TRUE(std::filesystem::exists(dir / "report/contact_sheet.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "report/body_procedural.glb"));
  EXPECT_TRUE(std::filesystem::exists(dir / "report" / result.contact_sheet));
  EXPECT_FALSE(std::filesystem::exists(dir / "report.partial"));
  EXPECT_NE(result.ToString().find("report.md"), std::string::npos);
  // Without overwrite an existing report is kept and the demo fails.
  EXPECT_THROW(RunDemoPipeline(options), InvalidInputError);
  EXPECT_TRUE(std::filesystem::exists(dir / "report/summary.json"));
}

TEST(DemoPipeline, RendersNoMorePicturesThanFrames) {
  const auto dir = testing::MakeTempDir();
  DemoOptions options;
  options.out = dir / "report";
  options.seconds = 0.01;
  options.particles = 20;
  options.layers = 2;
  options.picture_frames = 4;
  RunDemoPipeline(options);
  const nlohmann::json summary = nlohmann::json::parse(ReadFileToString(dir / "report/summary.json"));
  const int frames = summary["motion"]["frames"].get<int>();
  ASSERT_LT(frames, 4);
  EXPECT_EQ(summary["pictures_per_body"].get<int>(), frames);
}

TEST(DemoPipeline, BadOptionsAreRejectedBeforeAnythingIsWritten) {
  const auto dir = testing::MakeTempDir();
  DemoOptions options;
  options.out = dir / "report";
  for (const auto& change : std::vector<std::function<void(DemoOptions*)>>{
           [](DemoOptions* o) { o->seconds = 0; }, [](DemoOptions* o) { o->picture_frames = 13; },
           [](DemoOptions* o) { o->size = "320"; }, [](DemoOptions* o) { o->particles = 0; }}) {
    DemoOptions bad = options;
    change(&bad);
    std::string why;
    EXPECT_FALSE(bad.Check(&why));
    EXPECT_THROW(RunDemoPipeline(bad), InvalidInputError) << why;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "report"));
}

}  // namespace
}  // namespace markerless
