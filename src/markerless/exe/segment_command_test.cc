#include "markerless/exe/segment_command.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "markerless/exe/commands.h"  // RunSegment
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

int RunCommand(std::vector<std::string> args) {
  args.insert(args.begin(), "markerless segment");
  std::vector<char*> argv;
  for (std::string& arg : args) argv.push_back(arg.data());
  return RunSegment(static_cast<int>(argv.size()), argv.data());
}

TEST(SegmentCommandTest, WritesMasksIntoCaptureAndManifest) {
  const fs::path dir = CopyOfCapture(testing::MakeTempDir(), "into");
  SegmentCommandOptions options;
  options.capture = dir;
  options.eval = true;
  options.segmenter.model.shadow.enabled = true;
  int last_done = 0;
  const SegmentCommandResult result =
      RunSegmentImpl(options, [&](int done, int total) {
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
  // Running again replaces the masks (no "exists" error for the capture's own masks).
  EXPECT_NO_THROW(RunSegmentImpl(options));
  EXPECT_FALSE(fs::exists(dir / "masks.partial"));
}

TEST(SegmentCommandTest, OutFolderLeavesCaptureUntouched) {
  const fs::path tmp = testing::MakeTempDir();
  const fs::path dir = CopyOfCapture(tmp, "out_capture");
  const std::string manifest_before = ReadFileToString(dir / kCaptureManifestFile);
  const fs::path out = tmp / "masks_out";
  ASSERT_EQ(RunCommand({dir.string(), "--out", out.string(), "--no-cleanup", "--threads", "2",
                        "--fpr", "1e-4"}),
            0);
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
  SegmentCommandOptions options;
  options.capture = dir;
  options.out = out;
  EXPECT_THROW(RunSegmentImpl(options), InvalidInputError);
  options.overwrite = true;
  EXPECT_NO_THROW(RunSegmentImpl(options));
}

TEST(SegmentCommandTest, BadInputIsAClearError) {
  SegmentCommandOptions options;
  // --eval without ground-truth masks.
  const fs::path tmp = testing::MakeTempDir();
  const fs::path dir = CopyOfCapture(tmp, "no_truth");
  CaptureManifest manifest = ReadCaptureManifest(dir / kCaptureManifestFile);
  manifest.ground_truth_masks = {};
  WriteCaptureManifest(dir / kCaptureManifestFile, manifest);
  options.capture = dir;
  options.eval = true;
  try {
    RunSegmentImpl(options);
    FAIL() << "no error for --eval without ground truth";
  } catch (const InvalidInputError& error) {
    EXPECT_NE(std::string(error.what()).find("no ground-truth masks"), std::string::npos)
        << error.what();
  }
  EXPECT_FALSE(fs::exists(dir / "masks"));
  // No background frames: an error from the command (main turns it into exit status 2).
  const fs::path bare = MakeCapture(tmp / "bare", 0);
  EXPECT_THROW(RunCommand({bare.string()}), InvalidInputError);
  EXPECT_FALSE(fs::exists(bare / "masks"));
  EXPECT_FALSE(fs::exists(bare / "masks.partial"));
  // Flags: --threshold and --fpr exclude each other; an unknown colour mode.
  EXPECT_NE(RunCommand({SharedCapture().string(), "--threshold", "-20", "--fpr", "0.01"}), 0);
  EXPECT_NE(RunCommand({SharedCapture().string(), "--colour", "sepia"}), 0);
  EXPECT_NE(RunCommand({}), 0);  // no capture
}

}  // namespace
}  // namespace markerless
