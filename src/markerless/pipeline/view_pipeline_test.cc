#include "markerless/pipeline/view_pipeline.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <fstream>

#include "markerless/body/humanoid.h"
#include "markerless/image/image_io.h"
#include "markerless/io/body_source.h"
#include "markerless/io/tracking_result.h"
#include "markerless/synth/synth_testing.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;

// A result of the sample humanoid (procedural skin) on the shared test capture: frames 1..6.
fs::path WriteResult(const fs::path& dir) {
  TrackingResult result;
  result.info.capture = fs::absolute(testing::SharedTestCapture());
  result.info.first_frame = 1;
  result.info.frame_rate_hz = 60;
  result.info.world_up = Eigen::Vector3d::UnitY();
  result.body = BuildBody(MakeSampleHumanoid(), "procedural");
  for (int k = 0; k < 6; ++k) {
    Eigen::VectorXd state = Eigen::VectorXd::Zero(result.body.layout.Size());
    state[0] = 0.02 * k;
    result.states.push_back(state);
    result.frames.push_back(1 + k);
    result.log.emplace_back().frame = 1 + k;
  }
  fs::create_directories(dir);
  WriteTrackingResult(dir, result);
  return dir;
}

nlohmann::json PageData(const fs::path& page) {
  const std::string html = ReadFileToString(page);
  const std::string open = "<script id=\"markerless-data\" type=\"application/json\">";
  const std::size_t start = html.find(open);
  EXPECT_NE(start, std::string::npos);
  const std::size_t end = html.find("</script>", start);
  return nlohmann::json::parse(html.substr(start + open.size(), end - start - open.size()));
}

TEST(ViewPipeline, PageHoldsTheBodyTruthCamerasAndErrors) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path result = WriteResult(dir / "result");
  ViewPipelineOptions options;
  options.result = result;
  const ViewPipelineSummary summary = RunViewPipeline(options);
  EXPECT_EQ(summary.out, result / "view.html");
  EXPECT_EQ(summary.frames, 6);
  EXPECT_EQ(summary.cameras, 2);
  EXPECT_TRUE(summary.truth);
  const nlohmann::json data = PageData(summary.out);
  EXPECT_EQ(data["frames"].size(), 6u);
  EXPECT_EQ(data["frames"][0], 1);
  EXPECT_EQ(data["cameras"].size(), 2u);
  EXPECT_EQ(data["truth"].size(), 6u);
  EXPECT_EQ(data["truth"][0].size(), 15u);
  EXPECT_GT(data["errors_mm"][0].get<double>(), 1.0);  // a standing pose against a walk
  EXPECT_GT(data["glb"].get<std::string>().size(), 10000u);
  // Nothing on the network: no http(s) URL is loaded (three.js is inside).
  const std::string html = ReadFileToString(summary.out);
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);
  EXPECT_EQ(html.find("<script src="), std::string::npos);
  // An existing page is replaced only with overwrite.
  EXPECT_THROW(RunViewPipeline(options), InvalidInputError);
  options.overwrite = true;
  EXPECT_NO_THROW(RunViewPipeline(options));
  options.out = dir / "page.htm";
  EXPECT_THROW(RunViewPipeline(options), InvalidInputError);
}

TEST(ViewPipeline, WithoutItsCaptureThePageShowsTheBodyAlone) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path result = WriteResult(dir / "result");
  // Point the result at a capture that is gone.
  std::string json = ReadFileToString(result / "result.json");
  const std::string from = fs::absolute(testing::SharedTestCapture()).lexically_normal().string();
  const std::size_t at = json.find("\"capture\": \"");
  ASSERT_NE(at, std::string::npos);
  const std::size_t value = at + std::string("\"capture\": \"").size();
  json.replace(value, json.find('"', value) - value, (dir / "gone").string());
  std::ofstream(result / "result.json") << json;
  ViewPipelineOptions options;
  options.result = result;
  options.out = dir / "alone.html";
  const ViewPipelineSummary summary = RunViewPipeline(options);
  EXPECT_FALSE(summary.truth);
  EXPECT_EQ(summary.cameras, 0);
  ASSERT_EQ(summary.warnings.size(), 1u);
  EXPECT_NE(summary.warnings[0].find("gone"), std::string::npos);
  EXPECT_TRUE(PageData(options.out)["truth"].is_null());
}

// The page in headless Chromium (Debian's package): it logs "ready" and no error, and the
// screenshot shows the body (its orange) in the middle of the view.
TEST(ViewPipeline, HeadlessChromiumDrawsTheBodyWithoutErrors) {
  const fs::path dir = testing::MakeTempDir();
  ViewPipelineOptions options;
  options.result = WriteResult(dir / "result");
  options.out = dir / "view.html";
  RunViewPipeline(options);
  const fs::path shot = dir / "shot.png", log = dir / "chromium.log";
  const std::string command = fmt::format(
      "'{}' --headless --no-sandbox --use-angle=swiftshader --enable-unsafe-swiftshader "
      "--enable-logging=stderr --v=0 --user-data-dir='{}' --window-size=640,480 "
      "--virtual-time-budget=8000 --screenshot='{}' 'file://{}' > '{}' 2>&1",
      MARKERLESS_CHROMIUM, (dir / "profile").string(), shot.string(),
      fs::absolute(options.out).string(), log.string());
  ASSERT_EQ(std::system(command.c_str()), 0) << command << "\n" << ReadFileToString(log);
  const std::string output = ReadFileToString(log);
  EXPECT_NE(output.find("markerless-viewer: ready 6 frames"), std::string::npos) << output;
  EXPECT_EQ(output.find("markerless-viewer: error"), std::string::npos) << output;
  EXPECT_EQ(output.find("Uncaught"), std::string::npos) << output;
  const RgbImage image = ReadImageRgb(shot);
  ASSERT_EQ(image.width, 640);
  int body = 0;
  for (int y = image.height / 8; y < image.height * 7 / 8; ++y)
    for (int x = image.width / 4; x < image.width * 3 / 4; ++x) {
      const auto r = image.at(x, y, 0), g = image.at(x, y, 1), b = image.at(x, y, 2);
      if (r > 140 && g > 70 && g < 200 && b < 90 && r > g + 30) ++body;
    }
  EXPECT_GT(body, 2000) << "orange body pixels in the middle of the screenshot";
}

}  // namespace
}  // namespace markerless
