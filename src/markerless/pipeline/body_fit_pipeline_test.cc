#include "markerless/pipeline/body_fit_pipeline.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "markerless/body/body_proportions.h"
#include "markerless/image/image_io.h"
#include "markerless/io/body_file.h"
#include "markerless/io/capture.h"
#include "markerless/pipeline/segment_pipeline.h"
#include "markerless/synth/synth_testing.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;

BodyFitPipelineOptions SmallOptions(const fs::path& capture, const fs::path& out) {
  BodyFitPipelineOptions options;
  options.capture = capture;
  options.out = out;
  options.masks = "segment";
  options.frames = "2:6";
  options.settings.skin = "cylinders";
  options.settings.span_s = 0.05;
  options.settings.fit.frames = 2;
  options.settings.fit.steps = {0.08};
  options.settings.fit.sweeps = 1;
  options.settings.fit.start.headings = 2;
  options.settings.fit.start.limb_rounds = 1;
  options.settings.fit.start.anneal_passes = 0;
  options.annealing.particles = 30;
  options.annealing.layers = 3;
  options.annealing.threads = 1;
  options.annealing.seed = 5;
  options.command_line = "body_fit_pipeline_test";
  return options;
}

TEST(BodyFitPipelineTest, WritesABodyAndItsReportReadingNothingOfTheTruth) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path capture = dir / "capture";
  fs::copy(testing::SharedTestCapture(), capture, fs::copy_options::recursive);
  // Garbage in place of the truth: reading any of it would fail.
  for (const char* name : {"joints.json", "motion.bvh", "body.glb"})
    std::ofstream(capture / "ground_truth" / name, std::ios::trunc) << "not a ground-truth file";
  const BodyFitPipelineOptions options = SmallOptions(capture, dir / "subject.glb");
  const BodyFitPipelineSummary summary = RunBodyFitPipeline(options);
  EXPECT_EQ(summary.report.frames, (std::vector<int>{2, 4}));
  EXPECT_EQ(summary.masks, "segment");
  ASSERT_TRUE(fs::exists(dir / "subject.glb"));
  ASSERT_TRUE(fs::exists(dir / "subject.json"));
  // The body file is the fitted body; the report's measurements are its skeleton's.
  const BodyModel body = LoadBody(dir / "subject.glb");
  EXPECT_EQ(body.skin.vertices, summary.report.body.skin.vertices);
  EXPECT_EQ(body.layout.Size(), summary.report.body.layout.Size());
  const nlohmann::json json = nlohmann::json::parse(ReadFileToString(dir / "subject.json"));
  EXPECT_EQ(json.at("ground_truth"), "not read");
  EXPECT_EQ(json.at("frames"), nlohmann::json::array({2, 4}));
  EXPECT_NEAR(json.at("fitted_m").at("thigh").get<double>(),
              MeasureSkeleton(body.skeleton).length_m[static_cast<int>(BodySegment::kThigh)], 1e-9);
  EXPECT_EQ(json.at("template").at("skeleton"), "humanoid");
  EXPECT_GT(json.at("evaluations").get<int>(), 0);
  for (const char* key : {"overall", "torso", "shin", "girth"})
    EXPECT_GT(json.at("factors").at(key).get<double>(), 0.5) << key;
  EXPECT_NE(summary.ToString().find("stature"), std::string::npos) << summary.ToString();
  EXPECT_LE(summary.report.energy, summary.report.template_energy);

  // Refusals, before anything is written or replaced.
  const std::string written = ReadFileToString(dir / "subject.glb");
  BodyFitPipelineOptions bad = options;
  EXPECT_NE(testing::InvalidInputMessage([&] { RunBodyFitPipeline(bad); }).find("--overwrite"),
            std::string::npos);
  EXPECT_EQ(ReadFileToString(dir / "subject.glb"), written);
  bad.out = dir / "subject.obj";
  EXPECT_NE(testing::InvalidInputMessage([&] { RunBodyFitPipeline(bad); }).find(".glb or .gltf"),
            std::string::npos);
  bad = options;
  bad.out = dir / "other.glb";
  bad.masks = "truth";
  EXPECT_NE(testing::InvalidInputMessage([&] { RunBodyFitPipeline(bad); }).find("ground truth"),
            std::string::npos);
  bad = options;
  bad.out = dir / "other.glb";
  bad.settings.skeleton = (dir / "missing.asf").string();
  EXPECT_THROW(RunBodyFitPipeline(bad), Error);
  EXPECT_FALSE(fs::exists(dir / "other.glb"));
  EXPECT_FALSE(fs::exists(dir / "other.json"));
}

TEST(BodyFitPipelineTest, AFirstFrameSeenByFewerThanTwoCamerasIsNamed) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path capture = dir / "capture";
  fs::copy(testing::SharedTestCapture(), capture, fs::copy_options::recursive);
  SegmentPipelineOptions segment;
  segment.capture = capture;
  segment.segmenter.threads = 1;
  RunSegmentPipeline(segment);
  // Frame 2 empty in every camera (the person out of view, or a failed segmentation).
  const Capture opened = Capture::Open(capture);
  for (const std::string& camera : opened.rig().Names()) {
    const fs::path mask = capture / "masks" / camera / "000002.png";
    ASSERT_TRUE(fs::exists(mask)) << mask;
    const GrayImage read = ReadImageGray(mask);
    WritePng(mask, GrayImage(read.width, read.height, 0));
  }
  BodyFitPipelineOptions options = SmallOptions(capture, dir / "subject.glb");
  options.masks = "capture";
  const std::string message = testing::InvalidInputMessage([&] { RunBodyFitPipeline(options); });
  EXPECT_NE(message.find("frame 2"), std::string::npos) << message;
  EXPECT_NE(message.find("0 camera(s)"), std::string::npos) << message;
  EXPECT_NE(message.find(opened.rig().Names().front()), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(dir / "subject.glb"));
  EXPECT_FALSE(fs::exists(dir / "subject.json"));
  // Starting at frame 3 works.
  options.frames = "3:6";
  EXPECT_EQ(RunBodyFitPipeline(options).report.frames.front(), 3);
}

}  // namespace
}  // namespace markerless
