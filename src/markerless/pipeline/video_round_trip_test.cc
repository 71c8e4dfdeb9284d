// Issue 14 item 3: a synthetic capture written as videos (synth --video mkv), imported back with
// `markerless import`, gives the PNG capture's frames and tracks to the same joints.
#include <gtest/gtest.h>

#include <algorithm>

#include "markerless/io/capture.h"
#include "markerless/io/tracking_result.h"
#include "markerless/pipeline/import_pipeline.h"
#include "markerless/pipeline/tracking_pipeline.h"
#include "markerless/synth/synth_testing.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;

TrackingPipelineOptions Fast(const fs::path& capture, const fs::path& out) {
  TrackingPipelineOptions options;
  options.capture = capture;
  options.out = out;
  options.masks = "auto";  // segmented from the background frames, as a user's capture is
  options.annealing.particles = 30;
  options.annealing.layers = 3;
  options.annealing.seed = 7;
  options.annealing.threads = 1;
  options.command_line = "video_round_trip_test";
  return options;
}

TEST(VideoRoundTrip, LosslessVideoCaptureImportedBackTracksLikeThePngCapture) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path& png = testing::SharedTestCapture();
  testing::TestCaptureOptions video_options;
  video_options.video = "mkv";
  const fs::path& video = testing::SharedTestCapture(video_options);
  ASSERT_TRUE(fs::is_regular_file(video / "frames" / "cam1.mkv"));
  ASSERT_FALSE(fs::exists(video / "frames" / "cam1"));

  ImportPipelineOptions import;
  import.recordings = (video / "frames" / "{camera}.mkv").string();
  import.background = (video / "background" / "{camera}.mkv").string();
  import.calibration = video / "calibration.yml";
  import.out = dir / "imported";
  RunImportPipeline(import);

  const Capture a = Capture::Open(png, {.ground_truth = false});
  const Capture b = Capture::Open(import.out);
  ASSERT_EQ(a.NumFrames(), b.NumFrames());
  ASSERT_EQ(a.manifest().background.frame_count, b.manifest().background.frame_count);
  for (int c = 0; c < a.NumCameras(); ++c) {
    for (int k = 0; k < a.NumFrames(); ++k)
      ASSERT_EQ(a.ReadFrame(c, k), b.ReadFrame(c, k)) << "camera " << c << " frame " << k;
    for (int k = 0; k < a.manifest().background.frame_count; ++k)
      ASSERT_EQ(a.ReadBackgroundFrame(c, k), b.ReadBackgroundFrame(c, k)) << "background " << k;
  }

  // Track both with the same body from the same first pose: those of a truth-started PNG run.
  TrackingPipelineOptions start = Fast(png, dir / "start");
  start.frames = "1:3";
  RunTrackingPipeline(start);
  TrackingPipelineOptions first = Fast(png, dir / "png_from_file");
  first.frames = "1:3";
  first.body = (dir / "start" / "body.glb").string();
  first.init = (dir / "start" / "state.csv").string();
  first.no_ground_truth = true;
  TrackingPipelineOptions second = first;
  second.capture = import.out;
  second.out = dir / "video";
  RunTrackingPipeline(first);
  RunTrackingPipeline(second);
  const TrackingResult from_png = ReadTrackingResult(dir / "png_from_file");
  const TrackingResult from_video = ReadTrackingResult(dir / "video");
  ASSERT_EQ(from_png.joints.NumFrames(), 3);
  ASSERT_EQ(from_video.joints.NumFrames(), 3);
  double worst_m = 0;
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 15; ++j)
      worst_m = std::max(worst_m, (from_png.joints.positions[k][j] -
                                   from_video.joints.positions[k][j]).norm());
  EXPECT_LE(worst_m, 0.002);  // the target
  EXPECT_EQ(worst_m, 0.0) << "lossless frames and the same seed give the same joints";
}

}  // namespace
}  // namespace markerless
