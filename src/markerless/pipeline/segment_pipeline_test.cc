#include "markerless/pipeline/segment_pipeline.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "markerless/image/image_io.h"
#include "markerless/io/capture.h"
#include "markerless/synth/synth_testing.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;

// The test capture (synth/synth_testing.h: 2 cameras at 160x120, 8 frames, 3 x `per_period`
// background frames), seed 5; SharedCapture() is synthesised once per process and only read.
testing::TestCaptureOptions CaptureOptions(int per_period = 5) {
  testing::TestCaptureOptions options;
  options.seed = 5;
  options.background_per_period = per_period;
  return options;
}

fs::path MakeCapture(const fs::path& out, int per_period = 5) {
  return testing::MakeTestCapture(out, CaptureOptions(per_period));
}

const fs::path& SharedCapture() { return testing::SharedTestCapture(CaptureOptions()); }

// A copy in `dir` (a test's MakeTempDir()).
fs::path CopyOfCapture(const fs::path& dir, const std::string& name) {
  return testing::CopyTestCapture(SharedCapture(), dir, name);
}

TEST(SegmentPipelineTest, WritesMasksIntoCaptureAndManifest) {
  const fs::path dir = CopyOfCapture(testing::MakeTempDir(), "into");
  SegmentPipelineOptions options;
  options.capture = dir;
  options.eval = true;
  options.segmenter.model.shadow.enabled = true;
  int last_done = 0;
  const SegmentPipelineSummary result =
      RunSegmentPipeline(options, [&](int done, int total) {
        EXPECT_EQ(total, 16);
        last_done = done;
      });
  EXPECT_EQ(last_done, 16);
  EXPECT_EQ(result.masks_dir, dir / "masks");
  ASSERT_EQ(result.camera_metrics.size(), 2u);
  EXPECT_EQ(result.overall.frames, 16);
  EXPECT_GT(result.overall.F1(), 0.85) << result.overall.ToString();
  EXPECT_NE(result.EvalTable().find("overall"), std::string::npos);

  // Re-opened, the capture lists the masks, and they are what the segmenter gives in memory.
  const Capture capture = Capture::Open(dir);
  ASSERT_TRUE(capture.manifest().masks.present());
  EXPECT_EQ(capture.manifest().masks.frame_count, 8);
  CaptureSegmenterOptions segmenter_options = options.segmenter;
  CaptureSegmenter segmenter(capture, segmenter_options);
  for (int camera = 0; camera < 2; ++camera) {
    for (int frame : {0, 7}) {
      const GrayImage written = ReadImageGray(capture.FramePath(capture.manifest().masks, camera, frame));
      EXPECT_EQ(written, segmenter.SegmentFrame(camera, frame)) << camera << " " << frame;
    }
  }
  // Running again replaces the capture's masks only with overwrite.
  EXPECT_THROW(RunSegmentPipeline(options), InvalidInputError);
  options.overwrite = true;
  EXPECT_NO_THROW(RunSegmentPipeline(options));
  EXPECT_FALSE(fs::exists(dir / "masks.partial"));
}

TEST(SegmentPipelineTest, OutFolderLeavesCaptureUntouched) {
  const fs::path tmp = testing::MakeTempDir();
  const fs::path dir = CopyOfCapture(tmp, "out_capture");
  const std::string manifest_before = ReadFileToString(dir / kCaptureManifestFile);
  const fs::path out = tmp / "masks_out";
  SegmentPipelineOptions first;
  first.capture = dir;
  first.out = out;
  first.segmenter.cleanup = false;
  first.segmenter.threads = 2;
  first.segmenter.model.false_positive_rate = 1e-4;
  RunSegmentPipeline(first);
  const Capture capture = Capture::Open(dir);
  EXPECT_EQ(ReadFileToString(dir / kCaptureManifestFile), manifest_before);
  EXPECT_FALSE(fs::exists(dir / "masks"));
  for (const Camera& camera : capture.rig().cameras) {
    for (int frame = 0; frame < 8; ++frame) {
      const fs::path file = out / camera.name / fmt::format("{:06}.png", frame);
      ASSERT_TRUE(fs::exists(file)) << file;
      const GrayImage mask = ReadImageGray(file);
      EXPECT_EQ(mask.width, 160);
      for (std::uint8_t v : mask.data) ASSERT_TRUE(v == 0 || v == 255);
    }
  }
  // An existing --out needs --overwrite.
  SegmentPipelineOptions options;
  options.capture = dir;
  options.out = out;
  EXPECT_THROW(RunSegmentPipeline(options), InvalidInputError);
  options.overwrite = true;
  EXPECT_NO_THROW(RunSegmentPipeline(options));
}

TEST(SegmentPipelineTest, BadInputIsAClearError) {
  SegmentPipelineOptions options;
  // --eval without ground-truth masks.
  const fs::path tmp = testing::MakeTempDir();
  const fs::path dir = CopyOfCapture(tmp, "no_truth");
  CaptureManifest manifest = ReadCaptureManifest(dir / kCaptureManifestFile);
  manifest.ground_truth_masks = {};
  WriteCaptureManifest(dir / kCaptureManifestFile, manifest);
  options.capture = dir;
  options.eval = true;
  try {
    RunSegmentPipeline(options);
    FAIL() << "no error for --eval without ground truth";
  } catch (const InvalidInputError& error) {
    EXPECT_NE(std::string(error.what()).find("no ground-truth masks"), std::string::npos)
        << error.what();
  }
  EXPECT_FALSE(fs::exists(dir / "masks"));
  // No background frames: an error from the command (main turns it into exit status 2).
  const fs::path bare = MakeCapture(tmp / "bare", 0);
  options = {};
  options.capture = bare;
  EXPECT_THROW(RunSegmentPipeline(options), InvalidInputError);
  EXPECT_FALSE(fs::exists(bare / "masks"));
  EXPECT_FALSE(fs::exists(bare / "masks.partial"));
  // An unknown colour mode.
  options.colour_mode = "sepia";
  EXPECT_THROW(RunSegmentPipeline(options), InvalidInputError);
}

}  // namespace
}  // namespace markerless
