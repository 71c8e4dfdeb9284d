#include "markerless/pipeline/overlay_pipeline.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "markerless/body/body_builders.h"
#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/image/image_io.h"
#include "markerless/image/video_io.h"
#include "markerless/io/capture.h"
#include "markerless/synth/synth_testing.h"
#include "markerless/io/tracking_result.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;

const fs::path& Capture2() { return testing::SharedTestCapture(); }  // 2 cameras, 160x120

// A result folder holding the capture's ground truth as the "tracked" motion: the procedural body
// on the sample humanoid (AllChannelsLayout: a state is a full frame) walking the synth_testing
// circle, capture frame i = source frame 2i (120 -> 60 Hz), frames first..first+count-1.
fs::path WriteTruthResult(const fs::path& dir, int first, int count) {
  const Capture capture = Capture::Open(Capture2());
  const testing::TestCaptureOptions capture_options;
  TrackingResult result;
  const Skeleton skeleton = MakeSampleHumanoid();
  result.body = MakeProceduralBody(skeleton);
  const Motion motion = MakeWalkMotion(
      skeleton, {.duration_s = (capture_options.source_last_frame + 1) / 120.0 + 0.05,
                 .frame_rate_hz = 120.0,
                 .path_radius_m = 1.0});
  result.info.capture = fs::absolute(Capture2());
  result.info.first_frame = first;
  result.info.frame_rate_hz = capture.manifest().frame_rate_hz;
  for (int k = 0; k < count; ++k) {
    const int frame = first + k;
    result.frames.push_back(frame);
    result.states.push_back(
        result.body.layout.SelectState(motion.Frame(std::min(2 * frame, motion.NumFrames() - 1))));
    TrackingLogRow row;
    row.frame = frame;
    row.views = capture.NumCameras();
    result.log.push_back(row);
  }
  fs::create_directories(dir);
  WriteTrackingResult(dir, result);
  return dir;
}

std::vector<std::string> FileNames(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(ParseOverlayFramesTest, RangesListsAndErrors) {
  const std::vector<int> tracked = {2, 3, 4, 5, 6};
  EXPECT_TRUE(ParseOverlayFrames("", tracked, "--frames").empty());
  EXPECT_EQ(ParseOverlayFrames("3:5", tracked, "--frames"), (std::vector<int>{3, 4, 5}));
  EXPECT_EQ(ParseOverlayFrames(":3", tracked, "--frames"), (std::vector<int>{2, 3}));
  EXPECT_EQ(ParseOverlayFrames("5:", tracked, "--frames"), (std::vector<int>{5, 6}));
  EXPECT_EQ(ParseOverlayFrames(" 6, 2 ,6", tracked, "--frames"), (std::vector<int>{2, 6}));
  // N is the first N tracked frames (the frame-range rule of every command); one frame is A:A.
  EXPECT_EQ(ParseOverlayFrames("3", tracked, "--frames"), (std::vector<int>{2, 3, 4}));
  EXPECT_EQ(ParseOverlayFrames("4:4", tracked, "--frames"), (std::vector<int>{4}));
  // A list is not checked here (WriteOverlays names the untracked frame).
  EXPECT_EQ(ParseOverlayFrames("9,9", tracked, "--frames"), (std::vector<int>{9}));
  for (const char* bad :
       {"1:4", "3:7", "5:3", "a:3", "3:b", "1,,2", "x", "1.5", "2,", "0", "6", ":", "9"}) {
    try {
      ParseOverlayFrames(bad, tracked, "--sheet-frames");
      ADD_FAILURE() << "no error for '" << bad << "'";
    } catch (const InvalidInputError& error) {
      EXPECT_NE(std::string(error.what()).find("--sheet-frames"), std::string::npos) << error.what();
    }
  }
}

TEST(OverlayPipelineTest, WritesTheDefaultFolderAndReplacesItOnlyWithOverwrite) {
  const fs::path temp = testing::MakeTempDir();
  const Capture capture = Capture::Open(Capture2());
  const int n = capture.NumFrames();
  const fs::path result_dir = WriteTruthResult(temp / "result", 1, n - 2);
  OverlayPipelineOptions options;
  options.capture = Capture2();
  options.result = result_dir;
  int last_done = 0, last_total = 0;
  const OverlayPipelineSummary result = RunOverlayPipeline(options, [&](int done, int total) {
    last_done = done;
    last_total = total;
  });
  EXPECT_EQ(result.out, result_dir / "overlay");
  EXPECT_EQ(last_done, 2 * (n - 2));
  EXPECT_EQ(last_total, 2 * (n - 2));
  EXPECT_EQ(result.summary.frames.front(), 1);
  EXPECT_EQ(result.summary.frames.back(), n - 2);
  EXPECT_TRUE(result.summary.truth_joints);
  EXPECT_LT(result.summary.mean_joint_error_mm, 0.01);  // the truth drawn as the result
  std::vector<std::string> expected_top;
  for (const Camera& camera : capture.rig().cameras) {
    expected_top.push_back(camera.name);
    expected_top.push_back(camera.name + ".mp4");
    const std::vector<std::string> pngs = FileNames(result.out / camera.name);
    ASSERT_EQ(pngs.size(), static_cast<std::size_t>(n - 2));
    EXPECT_EQ(pngs.front(), "000001.png");
    const RgbImage image = ReadImageRgb(result.out / camera.name / pngs.back());
    EXPECT_EQ(image.width, camera.width);
    EXPECT_EQ(image.height, camera.height);
    VideoReader video(result.out / (camera.name + ".mp4"));
    RgbImage frame;
    int decoded = 0;
    while (video.Read(&frame)) ++decoded;
    EXPECT_EQ(decoded, n - 2);
  }
  expected_top.push_back("contact_sheet.png");
  std::sort(expected_top.begin(), expected_top.end());
  EXPECT_EQ(FileNames(result.out), expected_top);
  const RgbImage sheet = ReadImageRgb(result.out / "contact_sheet.png");
  EXPECT_EQ(sheet.width, kContactSheetGapPx + 2 * (80 + kContactSheetGapPx));
  EXPECT_EQ(sheet.height, kContactSheetHeaderPx + 4 * (60 + kContactSheetGapPx));
  EXPECT_FALSE(fs::exists(result_dir / "overlay.partial"));

  // A rerun needs overwrite; then it replaces the default folder.
  options.frames = "2:3";
  options.overlay.video = false;
  EXPECT_THROW(RunOverlayPipeline(options), InvalidInputError);
  EXPECT_EQ(FileNames(result.out / capture.rig().cameras[0].name).size(),
            static_cast<std::size_t>(n - 2));
  options.overwrite = true;
  RunOverlayPipeline(options);
  EXPECT_EQ(FileNames(result.out / capture.rig().cameras[0].name),
            (std::vector<std::string>{"000002.png", "000003.png"}));
  EXPECT_FALSE(fs::exists(result.out / (capture.rig().cameras[0].name + ".mp4")));
}

// Runs RunOverlayPipeline and checks it throws E with `needle` in the message and leaves no folder.
template <typename E>
void ExpectFailure(const OverlayPipelineOptions& options, const std::string& needle) {
  try {
    RunOverlayPipeline(options);
    ADD_FAILURE() << "no error; expected one containing '" << needle << "'";
  } catch (const E& error) {
    EXPECT_NE(std::string(error.what()).find(needle), std::string::npos) << error.what();
  }
  EXPECT_FALSE(fs::exists(options.result / "overlay")) << needle;
  EXPECT_FALSE(fs::exists(options.result / "overlay.partial")) << needle;
}

TEST(OverlayPipelineTest, BadInputGivesClearErrors) {
  const fs::path temp = testing::MakeTempDir();
  const Capture capture = Capture::Open(Capture2());
  const int n = capture.NumFrames();
  OverlayPipelineOptions options;
  options.capture = Capture2();

  // Result frames past the capture's end.
  options.result = WriteTruthResult(temp / "late", n - 2, 4);
  ExpectFailure<InvalidInputError>(options, fmt::format("tracked frame {} is outside capture", n));

  options.result = WriteTruthResult(temp / "ok", 0, 3);
  OverlayPipelineOptions bad = options;
  bad.cameras = capture.rig().cameras[0].name + ",cam_missing";
  ExpectFailure<InvalidInputError>(bad, "no camera 'cam_missing'");
  bad = options;
  bad.frames = "1,5";
  ExpectFailure<InvalidInputError>(bad, "frame 5 was not tracked");
  bad = options;
  bad.frames = "0:7";
  ExpectFailure<InvalidInputError>(bad, "--frames 0:7: out of range");
  bad = options;
  bad.sheet_frames = "one";
  ExpectFailure<InvalidInputError>(bad, "--sheet-frames 'one'");
  bad = options;
  bad.cameras = ",";
  ExpectFailure<InvalidInputError>(bad, "empty camera name");

  // A body whose layout does not match state.csv (H4's reader names the file).
  const fs::path mismatched = WriteTruthResult(temp / "mismatch", 0, 3);
  std::string state = ReadFileToString(mismatched / "state.csv");
  state.replace(state.find(','), 1, ",extra.Rx,");
  WriteFileAtomically(mismatched / "state.csv", [&](std::ostream& out) { out << state; });
  options.result = mismatched;
  ExpectFailure<ParseError>(options, "state.csv");

  // A missing result folder.
  options.result = temp / "nothing";
  ExpectFailure<IoError>(options, "result.json");
}

}  // namespace
}  // namespace markerless
