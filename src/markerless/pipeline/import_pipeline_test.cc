#include "markerless/pipeline/import_pipeline.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "markerless/camera/rig.h"
#include "markerless/image/image_io.h"
#include "markerless/image/video_io.h"
#include "markerless/io/calibration_io.h"
#include "markerless/util/error.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr int kWidth = 64, kHeight = 48;

// Frame `index` of a recording: a uniform grey of level 8 * index (+ camera), so that a test can
// tell which recording frame a capture frame came from, even through MJPG.
RgbImage RecordingFrame(int camera, int index) {
  return RgbImage(kWidth, kHeight, static_cast<std::uint8_t>(8 * index + camera));
}

// Which recording frame an image shows (the inverse of RecordingFrame).
int RecordingIndex(const RgbImage& image, int camera) {
  return static_cast<int>(std::lround((image.at(kWidth / 2, kHeight / 2, 0) - camera) / 8.0));
}

struct Session {
  fs::path dir;
  fs::path calibration;
  std::vector<std::string> cameras = {"camA", "camB"};
};

// Two cameras; camB's video starts 2 frames later than camA's (so camB = camA - 2... the content
// of each is its own frame index); `frames` per video at `rates`.
Session MakeSession(std::vector<int> frames = {20, 18}, std::vector<double> rates = {30, 30},
                    std::vector<int> widths = {kWidth, kWidth}) {
  Session session;
  session.dir = testing::MakeTempDir();
  Rig rig = MakePresetRig("ring:2", kWidth, kHeight);
  for (int c = 0; c < 2; ++c) rig.cameras[c].name = session.cameras[c];
  session.calibration = session.dir / "calibration" / "rig.yml";
  fs::create_directories(session.calibration.parent_path());
  WriteCalibration(session.calibration, rig);
  fs::create_directories(session.dir / "videos");
  for (int c = 0; c < 2; ++c) {
    VideoWriter writer(session.dir / "videos" / (session.cameras[c] + ".avi"), rates[c], widths[c],
                       kHeight);
    for (int k = 0; k < frames[c]; ++k) {
      RgbImage frame = RecordingFrame(c, k);
      if (widths[c] != kWidth) frame = RgbImage(widths[c], kHeight, frame.at(0, 0, 0));
      writer.Write(frame);
    }
    writer.Close();
  }
  return session;
}

ImportPipelineOptions Options(const Session& session) {
  ImportPipelineOptions options;
  options.recordings = (session.dir / "videos" / "{camera}.avi").string();
  options.calibration = session.calibration;
  options.out = session.dir / "capture";
  return options;
}

std::string ImportError(const ImportPipelineOptions& options) {
  try {
    RunImportPipeline(options);
  } catch (const Error& error) {
    EXPECT_FALSE(fs::exists(options.out)) << "a refused import left " << options.out;
    return error.what();
  }
  ADD_FAILURE() << "imported";
  return "";
}

TEST(ImportPipeline, VideosWithOffsetRangeAndBackgroundFrames) {
  const Session session = MakeSession();
  ImportPipelineOptions options = Options(session);
  options.offsets = {{"camB", -2}};       // camB started 2 frames late: its frame 0 = camA's 2
  options.background_frames = "0:5";      // the empty scene before the person walks in
  options.frames = "6:13";
  const ImportPipelineSummary summary = RunImportPipeline(options);
  EXPECT_EQ(summary.manifest.frame_count, 8);
  EXPECT_EQ(summary.manifest.frame_rate_hz, 30);
  ASSERT_EQ(summary.cameras.size(), 2u);
  EXPECT_EQ(summary.cameras[0].frames, 20);
  EXPECT_EQ(summary.cameras[1].frames, 18);
  EXPECT_THAT(summary.ToString(), HasSubstr("2 cameras x 8 frames"));

  // The capture opens, and its frames come from the right recording frames: capture frame k of
  // camA is recording frame 2 + 6 + k (the common timeline starts where camB starts), camB's is
  // 6 + k.
  const Capture capture = Capture::Open(options.out);
  EXPECT_EQ(capture.manifest().format_version, 2);
  for (int k : {0, 3, 7}) {
    EXPECT_EQ(RecordingIndex(capture.ReadFrame(0, k), 0), 8 + k) << k;
    EXPECT_EQ(RecordingIndex(capture.ReadFrame(1, k), 1), 6 + k) << k;
  }
  ASSERT_EQ(capture.manifest().background.frame_count, 6);
  EXPECT_EQ(RecordingIndex(capture.ReadBackgroundFrame(0, 0), 0), 2);
  EXPECT_EQ(RecordingIndex(capture.ReadBackgroundFrame(1, 5), 1), 5);
  // The recordings are referred to, not copied.
  EXPECT_FALSE(fs::exists(options.out / "videos"));
  EXPECT_THAT(capture.manifest().frames.pattern, HasSubstr("../videos/{camera}.avi"));
}

TEST(ImportPipeline, WithoutBackgroundItImportsAndSaysWhatIsMissing) {
  const Session session = MakeSession({10, 10});
  const ImportPipelineSummary summary = RunImportPipeline(Options(session));
  EXPECT_FALSE(summary.manifest.background.present());
  ASSERT_FALSE(summary.warnings.empty());
  EXPECT_THAT(summary.warnings.back(), HasSubstr("no background frames"));
  EXPECT_THAT(summary.ToString(), HasSubstr("no background frames"));
  EXPECT_EQ(Capture::Open(Options(session).out).NumFrames(), 10);
}

TEST(ImportPipeline, CleanPlateRecordingsAndImageFolders) {
  const Session session = MakeSession({12, 12});
  // Image folders numbered from 000001, and a clean plate per camera.
  for (int c = 0; c < 2; ++c) {
    const fs::path folder = session.dir / "images" / session.cameras[c];
    fs::create_directories(folder);
    for (int k = 0; k < 7; ++k)
      WritePng(folder / fmt::format("{:06d}.png", k + 1), RecordingFrame(c, k));
    VideoWriter plate(session.dir / "videos" / (session.cameras[c] + "_empty.avi"), 30, kWidth,
                      kHeight);
    for (int k = 0; k < 7; ++k) plate.Write(RecordingFrame(c, 20));
    plate.Close();
  }
  ImportPipelineOptions options = Options(session);
  options.recordings = (session.dir / "images" / "{camera}" / "{frame}.png").string();
  options.background = (session.dir / "videos" / "{camera}_empty.avi").string();
  // Images have no rate.
  EXPECT_THAT(ImportError(options), HasSubstr("--rate"));
  options.frame_rate_hz = 25;
  const ImportPipelineSummary summary = RunImportPipeline(options);
  EXPECT_EQ(summary.manifest.frame_count, 7);
  EXPECT_EQ(summary.manifest.frames.kind, "images");
  EXPECT_EQ(summary.manifest.background.frame_count, 6);  // 7 trimmed to 3 periods of 2
  const Capture capture = Capture::Open(options.out);
  EXPECT_EQ(RecordingIndex(capture.ReadFrame(1, 0), 1), 0);
  EXPECT_EQ(RecordingIndex(capture.ReadFrame(1, 6), 1), 6);
  EXPECT_EQ(RecordingIndex(capture.ReadBackgroundFrame(0, 3), 0), 20);
}

TEST(ImportPipeline, SizeMismatchIsRefusedUnlessAccepted) {
  const Session session = MakeSession({6, 6}, {30, 30}, {kWidth - 8, kWidth});
  ImportPipelineOptions options = Options(session);
  const std::string message = ImportError(options);
  EXPECT_THAT(message, HasSubstr("camera camA"));
  EXPECT_THAT(message, HasSubstr("56x48"));
  EXPECT_THAT(message, HasSubstr("64x48"));
  EXPECT_THAT(message, HasSubstr("--accept-size-mismatch"));
  options.accept_size_mismatch = true;
  const ImportPipelineSummary summary = RunImportPipeline(options);
  ASSERT_FALSE(summary.warnings.empty());
  EXPECT_THAT(summary.warnings[0], HasSubstr("camera camA: recorded 56x48, calibrated 64x48"));
  EXPECT_EQ(summary.manifest.calibration, "calibration.yml");
  const Capture capture = Capture::Open(options.out);
  const Rig original = ReadCalibration(session.calibration);
  EXPECT_EQ(capture.rig().cameras[0].width, kWidth - 8);
  EXPECT_EQ(capture.rig().cameras[0].fx, original.cameras[0].fx);  // intrinsics kept
  EXPECT_EQ(capture.rig().cameras[0].cx, original.cameras[0].cx);
  EXPECT_EQ(capture.rig().cameras[1].width, kWidth);
}

TEST(ImportPipeline, BadInputGetsMessagesNamingCameraFileAndFrame) {
  Session session = MakeSession({10, 8}, {30, 25});
  ImportPipelineOptions options = Options(session);
  // Rates that disagree.
  std::string message = ImportError(options);
  EXPECT_THAT(message, HasSubstr("frame rates disagree"));
  EXPECT_THAT(message, HasSubstr("camB"));
  // --rate overrides them, with a warning.
  options.frame_rate_hz = 30;
  options.frames = "0:9";
  message = ImportError(options);  // camB has 8 frames
  EXPECT_THAT(message, HasSubstr("0:9"));
  EXPECT_THAT(message, HasSubstr("8 common frames"));
  EXPECT_THAT(message, HasSubstr("camera camB"));
  options.frames = "";
  EXPECT_FALSE(RunImportPipeline(options).warnings.empty());

  // A camera without a recording, and a recording without a camera.
  session = MakeSession({6, 6});
  options = Options(session);
  fs::rename(session.dir / "videos" / "camB.avi", session.dir / "videos" / "camC.avi");
  message = ImportError(options);
  EXPECT_THAT(message, HasSubstr("camC"));
  EXPECT_THAT(message, HasSubstr("does not have"));
  fs::remove(session.dir / "videos" / "camC.avi");
  message = ImportError(options);
  EXPECT_THAT(message, HasSubstr("camera camB"));
  EXPECT_THAT(message, HasSubstr("camB.avi is missing"));

  session = MakeSession({6, 6});
  options = Options(session);
  options.offsets = {{"camZ", 1}};
  EXPECT_THAT(ImportError(options), HasSubstr("--offset: 'camZ'"));
  options.offsets = {};
  options.cameras = {"camA", "camQ"};
  EXPECT_THAT(ImportError(options), HasSubstr("no camera 'camQ'"));
  options.cameras = {};
  options.recordings = (session.dir / "videos" / "camA.avi").string();
  EXPECT_THAT(ImportError(options), HasSubstr("has no {camera}"));
  options = Options(session);
  options.calibration = session.dir / "nothing.toml";
  EXPECT_THAT(ImportError(options), HasSubstr("nothing.toml"));
  // A calibration in a format no reader knows.
  options = Options(session);
  { std::ofstream(session.dir / "calib.xyz") << "cameras: 2\n"; }
  options.calibration = session.dir / "calib.xyz";
  EXPECT_THAT(ImportError(options), HasSubstr("calib.xyz"));
  options = Options(session);
  options.background = "x/{camera}.avi";
  options.background_frames = "0:2";
  EXPECT_THAT(ImportError(options), HasSubstr("give one"));
  // An existing capture folder survives without --overwrite.
  options = Options(session);
  fs::create_directories(options.out);
  EXPECT_THROW(RunImportPipeline(options), InvalidInputError);
  EXPECT_TRUE(fs::is_directory(options.out));
}

}  // namespace
}  // namespace markerless
