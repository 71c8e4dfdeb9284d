#include "markerless/segment/capture_segmenter.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "markerless/image/image_io.h"
#include "markerless/io/capture.h"
#include "markerless/segment/mask_metrics.h"
#include "markerless/synth/synth_testing.h"
#include "markerless/util/error.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;

// The shared test capture (synth/synth_testing.h: 2 cameras at 160x120, 8 frames, 3 background
// periods of `per_period` frames); tests that change files work on a copy.
fs::path MakeCapture(const fs::path& out, int per_period = 5) {
  testing::TestCaptureOptions options;
  options.background_per_period = per_period;
  return testing::MakeTestCapture(out, options);
}

const fs::path& SharedCapture() { return testing::SharedTestCapture(); }

fs::path CopyOfCapture(const fs::path& dir, const std::string& name) {
  return testing::CopyTestCapture(SharedCapture(), dir, name);
}

TEST(MaskMetricsTest, CountsAndRatios) {
  GrayImage truth(4, 2, 0), mask(4, 2, 0);
  truth.at(0, 0) = truth.at(1, 0) = truth.at(2, 0) = 255;  // 3 true pixels
  mask.at(1, 0) = mask.at(2, 0) = mask.at(3, 0) = 255;     // 2 hits, 1 false alarm
  mask.at(0, 1) = 128;                                     // not 255: background
  const MaskMetrics m = CompareMasks(mask, truth);
  EXPECT_EQ(m.true_positives, 2);
  EXPECT_EQ(m.false_positives, 1);
  EXPECT_EQ(m.false_negatives, 1);
  EXPECT_EQ(m.true_negatives, 4);
  EXPECT_DOUBLE_EQ(m.Precision(), 2.0 / 3);
  EXPECT_DOUBLE_EQ(m.Recall(), 2.0 / 3);
  EXPECT_DOUBLE_EQ(m.F1(), 2.0 / 3);
  EXPECT_DOUBLE_EQ(m.Iou(), 0.5);
  MaskMetrics sum = m;
  sum.Merge(CompareMasks(truth, truth));
  EXPECT_EQ(sum.frames, 2);
  EXPECT_EQ(sum.true_positives, 5);
  EXPECT_DOUBLE_EQ(sum.F1(), 10.0 / 12);  // pooled counts, not the mean of the frames' F1
  EXPECT_DOUBLE_EQ(MaskMetrics().F1(), 1.0);  // nothing to find, nothing found
  try {
    CompareMasks(GrayImage(3, 2), truth, "camera c1 frame 4");
    FAIL() << "no error for masks of different sizes";
  } catch (const InvalidInputError& error) {
    EXPECT_NE(std::string(error.what()).find("camera c1 frame 4"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("3x2"), std::string::npos) << error.what();
  }
}

TEST(CaptureSegmenterTest, MasksMatchGroundTruthAndAreThreadIndependent) {
  const Capture capture = Capture::Open(SharedCapture());
  ASSERT_EQ(capture.NumCameras(), 2);
  ASSERT_EQ(capture.NumFrames(), 8);
  CaptureSegmenterOptions options;
  options.threads = 1;
  options.model.shadow.enabled = true;
  CaptureSegmenter one(capture, options);
  EXPECT_EQ(one.model(0).num_components(), 3);
  EXPECT_EQ(one.model(0).num_channels(), 3);
  EXPECT_TRUE(one.learn_summary(0).threshold_learned);

  std::vector<std::vector<GrayImage>> masks(2, std::vector<GrayImage>(8));
  std::vector<MaskMetrics> metrics(2);
  std::vector<int> calls(2, 0);
  std::vector<int> progress;
  const CaptureSegmentSummary summary = one.SegmentAll(
      [&](int camera, int frame, const GrayImage& mask, const FrameSegmentStats& stats) {
        EXPECT_EQ(frame, calls[camera]++);  // per camera, increasing frames
        EXPECT_FALSE(stats.warning.has_value()) << *stats.warning;
        masks[camera][frame] = mask;
        metrics[camera].Add(mask, capture.ReadGroundTruthMask(camera, frame));
      },
      [&](int done, int total) {
        EXPECT_EQ(total, 16);
        progress.push_back(done);
      });
  EXPECT_EQ(summary.frames, 8);
  EXPECT_EQ(summary.Warnings(), 0);
  ASSERT_EQ(progress.size(), 16u);
  EXPECT_EQ(progress.back(), 16);
  for (int camera = 0; camera < 2; ++camera) {
    // Floors below what the model reaches at this tiny size (F1 about 0.9: limbs 2-3 px wide lose
    // pixels to the opening), far above chance.
    EXPECT_GT(metrics[camera].F1(), 0.85) << "camera " << camera << ": " << metrics[camera].ToString();
    EXPECT_GT(metrics[camera].Recall(), 0.8) << metrics[camera].ToString();
    std::printf("camera %d: %s\n", camera, metrics[camera].ToString().c_str());
  }

  // Same masks with two threads, and frame by frame through SegmentFrame.
  options.threads = 2;
  CaptureSegmenter two(capture, options);
  two.SegmentAll([&](int camera, int frame, const GrayImage& mask, const FrameSegmentStats&) {
    EXPECT_EQ(mask, masks[camera][frame]) << "camera " << camera << " frame " << frame;
  });
  EXPECT_EQ(two.SegmentFrame(1, 5), masks[1][5]);
  EXPECT_EQ(one.SegmentFrame(0, 7), masks[0][7]);
}

TEST(CaptureSegmenterTest, WarnsNamingCameraAndFrameForEmptyAndFullMasks) {
  const Capture capture = Capture::Open(SharedCapture());
  CaptureSegmenter segmenter(capture, {});
  // A background-only frame as frame 5 of camera 1: nothing in front of the background.
  GrayImage mask;
  const FrameSegmentStats empty = segmenter.Segment(1, capture.ReadBackgroundFrame(1, 2), 5, &mask);
  ASSERT_TRUE(empty.warning.has_value());
  const std::string camera_name = capture.rig().cameras[1].name;
  EXPECT_NE(empty.warning->find("'" + camera_name + "' frame 5"), std::string::npos) << *empty.warning;
  EXPECT_NE(empty.warning->find("empty"), std::string::npos) << *empty.warning;
  // An inverted frame: everything differs from the background.
  RgbImage inverted = capture.ReadFrame(0, 3);
  for (std::uint8_t& v : inverted.data) v = static_cast<std::uint8_t>(255 - v);
  const FrameSegmentStats full = segmenter.Segment(0, inverted, 3, &mask);
  ASSERT_TRUE(full.warning.has_value());
  EXPECT_TRUE(full.cleanup.all_foreground);
  EXPECT_NE(full.warning->find("frame 3"), std::string::npos) << *full.warning;
  // Also without clean-up.
  CaptureSegmenterOptions raw;
  raw.cleanup = false;
  CaptureSegmenter raw_segmenter(capture, raw);
  EXPECT_TRUE(raw_segmenter.Segment(0, inverted, 3, &mask).warning.has_value());
}

TEST(CaptureSegmenterTest, GrayscaleCaptureGetsGrayModel) {
  const fs::path dir = CopyOfCapture(testing::MakeTempDir(), "gray");
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    const std::string path = entry.path().string();
    if (entry.path().extension() == ".png" && (path.find("/frames/") != std::string::npos ||
                                               path.find("/background/") != std::string::npos))
      WritePng(entry.path(), ReadImageGray(entry.path()));
  }
  const Capture capture = Capture::Open(dir);
  CaptureSegmenter segmenter(capture, {});
  EXPECT_EQ(segmenter.model(0).num_channels(), 1);
  EXPECT_EQ(segmenter.model(1).num_channels(), 1);
  MaskMetrics metrics;
  segmenter.SegmentAll([&](int camera, int frame, const GrayImage& mask, const FrameSegmentStats&) {
    metrics.Add(mask, capture.ReadGroundTruthMask(camera, frame));
  });
  EXPECT_GT(metrics.F1(), 0.7) << metrics.ToString();  // luminance only: weaker, still a person

  CaptureSegmenterOptions colour;
  colour.colour_mode = SegmentColourMode::kColour;
  try {
    CaptureSegmenter wrong(capture, colour);
    FAIL() << "no error for a colour model on a grayscale capture";
  } catch (const InvalidInputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("'" + capture.rig().cameras[0].name + "' is grayscale"), std::string::npos)
        << message;
  }
  EXPECT_EQ(ParseSegmentColourMode("grey"), SegmentColourMode::kGray);
  EXPECT_THROW(ParseSegmentColourMode("sepia"), InvalidInputError);
}

std::string ErrorOf(const fs::path& dir, const CaptureSegmenterOptions& options = {}) {
  try {
    const Capture capture = Capture::Open(dir);
    CaptureSegmenter segmenter(capture, options);
  } catch (const InvalidInputError& error) {
    return error.what();
  }
  return "";
}

TEST(CaptureSegmenterTest, BadCapturesAreClearErrors) {
  const fs::path base = testing::MakeTempDir();
  // No background frames at all.
  const std::string none = ErrorOf(MakeCapture(base / "none", 0));
  EXPECT_NE(none.find("no background-only frames"), std::string::npos) << none;
  // One per period: too few once frames are held back for the threshold.
  const std::string few = ErrorOf(MakeCapture(base / "few", 1));
  EXPECT_NE(few.find("3 background frame(s) given"), std::string::npos) << few;
  EXPECT_NE(few.find("camera 'cam1'"), std::string::npos) << few;

  // A background frame of another size (camera 2, frame 4).
  const fs::path resized = CopyOfCapture(base, "resized");
  const Capture original = Capture::Open(resized);
  const fs::path frame_file = original.FramePath(original.manifest().background, 1, 4);
  WritePng(frame_file, RgbImage(80, 60, 7));
  const std::string size = ErrorOf(resized);
  EXPECT_NE(size.find(original.rig().cameras[1].name), std::string::npos) << size;
  EXPECT_NE(size.find("frame 4"), std::string::npos) << size;
  EXPECT_NE(size.find("80x60"), std::string::npos) << size;

  // Bad options.
  CaptureSegmenterOptions bad;
  bad.model.false_positive_rate = 2;
  EXPECT_NE(ErrorOf(SharedCapture(), bad).find("false_positive_rate"), std::string::npos);
}

}  // namespace
}  // namespace markerless
