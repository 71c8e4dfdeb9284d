#include "markerless/pipeline/eval_pipeline.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <sstream>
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
using ::testing::HasSubstr;

const fs::path& SharedCapture() { return testing::SharedTestCapture(); }

GroundTruthJoints CaptureTruth() {
  const auto truth = Capture::Open(SharedCapture()).ReadGroundTruthJoints();
  if (!truth) throw Error("the test capture has no ground-truth joints");
  return *truth;
}

// A hand-made result folder (result.json + joints.json in track's format) whose joints are the
// capture's truth for frames first..first+count-1, moved by `shift` [m].
fs::path MakeResult(const fs::path& dir, int first, int count, const Eigen::Vector3d& shift,
                    double rate_hz = 0, const GroundTruthJoints* joints_override = nullptr) {
  const GroundTruthJoints truth = CaptureTruth();
  GroundTruthJoints joints;
  if (joints_override) {
    joints = *joints_override;
  } else {
    joints.joint_names = truth.joint_names;
    joints.frame_rate_hz = truth.frame_rate_hz;
    for (int k = 0; k < count; ++k) {
      std::vector<Eigen::Vector3d> frame = truth.positions.at(first + k);
      for (Eigen::Vector3d& p : frame) p += shift;
      joints.positions.push_back(frame);
    }
  }
  fs::create_directories(dir);
  WriteGroundTruthJoints(dir / "joints.json", joints);
  nlohmann::json info = {
      {"format", "markerless-tracking-result"}, {"format_version", 1}, {"complete", true},
      {"capture", fs::absolute(SharedCapture()).string()}, {"first_frame", first},
      {"frame_count", count}, {"frame_rate_hz", rate_hz > 0 ? rate_hz : truth.frame_rate_hz},
      {"body", "body.glb"}, {"state", "state.csv"}, {"joints", "joints.json"},
      {"motion_bvh", "motion.bvh"}, {"motion_asf", ""}, {"motion_amc", ""}, {"log", "log.csv"},
      {"options", nlohmann::json::object()}, {"provenance", {{"command", "hand-made"}}}};
  WriteFileAtomically(dir / "result.json", [&](std::ostream& out) { out << info.dump(2); });
  return dir;
}

TEST(EvalPipelineTest, ShiftedTruthGivesTenMillimetresAndWritesEveryFile) {
  const fs::path result = MakeResult(testing::MakeTempDir() / "result", 2, 4, {0, 0.006, 0.008});
  EvalPipelineOptions options;
  options.capture = SharedCapture();
  options.result = result;
  options.plot.width = 720;
  options.plot.height = 360;
  const EvalPipelineSummary out = RunEvalPipeline(options);
  EXPECT_EQ(out.out_dir, result / "eval");
  EXPECT_EQ(out.info.first_frame, 2);
  ASSERT_EQ(out.evaluation.frames.size(), 4u);
  EXPECT_EQ(out.evaluation.frames.front().frame, 2);
  EXPECT_EQ(out.evaluation.frames.back().frame, 5);
  EXPECT_NEAR(out.evaluation.summary.mpjpe_mm, 10.0, 1e-6);
  EXPECT_NEAR(out.evaluation.summary.root_aligned_mm, 0.0, 1e-6);
  EXPECT_NEAR(out.evaluation.summary.orientation_deg, 0.0, 1e-4);

  ASSERT_EQ(out.files.size(), 4u);
  const nlohmann::json summary =
      nlohmann::json::parse(ReadFileToString(result / "eval" / "summary.json"));
  EXPECT_NEAR(summary["mpjpe_mm"].get<double>(), 10.0, 1e-6);
  EXPECT_NEAR(summary["mpjpe_root_aligned_mm"].get<double>(), 0.0, 1e-6);
  EXPECT_NEAR(summary["orientation_error_deg"].get<double>(), 0.0, 1e-4);
  EXPECT_EQ(summary["frames"], 4);
  EXPECT_EQ(summary["frames_over_100mm"], 0);
  EXPECT_EQ(summary["frames_excluded"], 0);
  EXPECT_EQ(summary["per_joint_mm"].size(), 15u);
  EXPECT_EQ(summary["inputs"]["result_complete"], "true");

  std::stringstream csv(ReadFileToString(result / "eval" / "per_frame.csv"));
  std::string line;
  int rows = -1;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 4);
  for (const char* name : {"error_position.png", "error_orientation.png"}) {
    const RgbImage image = ReadImageRgb(result / "eval" / name);
    EXPECT_EQ(image.width, 720) << name;
    EXPECT_EQ(image.height, 360) << name;
  }
}

TEST(EvalPipelineTest, ResultOfAnotherPersonIsRejectedAFittedBodyIsScoredPerSegment) {
  // The truth scaled about the pelvis: by 1.5 every segment is 50 % longer (another person).
  const auto scaled_truth = [](double factor) {
    GroundTruthJoints scaled = CaptureTruth();
    scaled.positions.resize(3);
    for (std::vector<Eigen::Vector3d>& frame : scaled.positions) {
      const Eigen::Vector3d pelvis = frame[0];
      for (Eigen::Vector3d& p : frame) p = pelvis + factor * (p - pelvis);
    }
    return scaled;
  };
  const fs::path dir = testing::MakeTempDir();
  GroundTruthJoints other = scaled_truth(1.5);
  const fs::path result = MakeResult(dir / "result", 0, 3, {0, 0, 0}, 0, &other);
  EvalPipelineOptions options;
  options.capture = SharedCapture();
  options.result = result;
  options.plots = false;
  try {
    RunEvalPipeline(options);
    FAIL() << "a result of another person was evaluated";
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("is not the person of the ground truth"));
    EXPECT_THAT(e.what(), HasSubstr("mm"));
    EXPECT_THAT(e.what(), HasSubstr("more than 50 %"));
  }
  EXPECT_FALSE(fs::exists(result / "eval"));
  // 6 % longer everywhere (a body whose proportions were estimated): scored, and the bone-length
  // error of each segment reported. (A hip width off by 45 % alone passes too: see below.)
  GroundTruthJoints fitted = scaled_truth(1.06);
  const fs::path fitted_result = MakeResult(dir / "fitted", 0, 3, {0, 0, 0}, 0, &fitted);
  const EvalPipelineSummary summary =
      RunEvalPipeline({.capture = SharedCapture(), .result = fitted_result, .plots = false});
  ASSERT_EQ(summary.evaluation.segments.size(), 11u);
  for (const SegmentLength& segment : summary.evaluation.segments)
    EXPECT_NEAR(segment.ErrorFraction(), 0.06, 1e-6) << segment.Name();
  const nlohmann::json json = nlohmann::json::parse(ReadFileToString(fitted_result / "eval" / "summary.json"));
  ASSERT_EQ(json.at("segment_lengths").size(), 11u);
  EXPECT_EQ(json.at("segment_lengths")[3].at("segment"), "l_hip-l_knee");
  EXPECT_NEAR(json.at("segment_lengths")[3].at("error_percent").get<double>(), 6.0, 1e-4);
  EXPECT_NEAR(json.at("max_segment_error_percent").get<double>(), 6.0, 1e-4);
  EXPECT_GT(summary.evaluation.summary.mpjpe_mm, 0.0);  // the joints are off by the scaling
  // Hip joints 45 % further apart, the rest the truth's: one hidden joint misplaced, scored.
  GroundTruthJoints wide = CaptureTruth();
  wide.positions.resize(3);
  const auto index = [&](const char* name) {
    return static_cast<int>(std::find(wide.joint_names.begin(), wide.joint_names.end(), name) -
                            wide.joint_names.begin());
  };
  const int left = index("l_hip"), right = index("r_hip");
  ASSERT_LT(left, static_cast<int>(wide.joint_names.size()));
  for (std::vector<Eigen::Vector3d>& frame : wide.positions) {
    const Eigen::Vector3d middle = 0.5 * (frame[left] + frame[right]);
    frame[left] = middle + 1.45 * (frame[left] - middle);
    frame[right] = middle + 1.45 * (frame[right] - middle);
  }
  const EvalPipelineSummary hips = RunEvalPipeline(
      {.capture = SharedCapture(), .result = MakeResult(dir / "hips", 0, 3, {0, 0, 0}, 0, &wide),
       .plots = false});
  EXPECT_NEAR(hips.evaluation.segments[1].ErrorFraction(), 0.45, 1e-6);
  // The same joints moved rigidly (same proportions) are accepted.
  EXPECT_NO_THROW(RunEvalPipeline({.capture = SharedCapture(),
                               .result = MakeResult(dir / "moved", 0, 3, {0.2, 0, 0}),
                               .plots = false}));
}

TEST(EvalPipelineTest, FramesWithMissingGroundTruthAreExcludedAndCounted) {
  // A copy of the capture whose ground truth lacks the head in frame 1 (null in joints.json).
  const fs::path dir = testing::MakeTempDir();
  const fs::path capture = testing::CopyTestCapture(SharedCapture(), dir, "capture");
  const fs::path joints_file = capture / Capture::Open(capture).manifest().ground_truth_joints;
  GroundTruthJoints truth = ReadGroundTruthJoints(joints_file);
  truth.positions[1][2] = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  WriteGroundTruthJoints(joints_file, truth);
  EvalPipelineOptions options;
  options.capture = capture;
  options.result = MakeResult(dir / "result", 0, 3, {0.01, 0, 0});
  options.plots = false;
  const EvalPipelineSummary result = RunEvalPipeline(options);
  EXPECT_EQ(result.evaluation.summary.frames, 2);
  EXPECT_EQ(result.evaluation.summary.frames_excluded, 1);
  EXPECT_NEAR(result.evaluation.summary.mpjpe_mm, 10.0, 1e-6);  // the excluded frame is not averaged
  EXPECT_FALSE(result.evaluation.frames[1].evaluated);
}

TEST(EvalPipelineTest, OutFolderNoPlotsAndThreshold) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path result = MakeResult(dir / "result", 0, 3, {0.05, 0, 0});
  EvalPipelineOptions options;
  options.capture = SharedCapture();
  options.result = result;
  options.out = dir / "report";
  options.plots = false;
  options.evaluation.threshold_mm = 40;
  RunEvalPipeline(options);
  const nlohmann::json summary = nlohmann::json::parse(ReadFileToString(dir / "report" / "summary.json"));
  EXPECT_NEAR(summary["mpjpe_mm"].get<double>(), 50.0, 1e-6);
  EXPECT_EQ(summary["frames_over_threshold"], 3);  // 50 mm: over the 40 mm threshold given
  EXPECT_EQ(summary["frames_over_100mm"], 0);      // but not over 100 mm
  EXPECT_EQ(summary["threshold_mm"], 40.0);
  EXPECT_TRUE(fs::exists(dir / "report" / "per_frame.csv"));
  EXPECT_FALSE(fs::exists(dir / "report" / "error_position.png"));
  EXPECT_FALSE(fs::exists(result / "eval"));
  // The folder exists now: replaced only with overwrite.
  EXPECT_THROW(RunEvalPipeline(options), InvalidInputError);
  options.overwrite = true;
  EXPECT_NO_THROW(RunEvalPipeline(options));
  EXPECT_FALSE(fs::exists(dir / "report.partial"));
}

void ExpectInvalid(const EvalPipelineOptions& options, const std::vector<std::string>& texts) {
  try {
    RunEvalPipeline(options);
    ADD_FAILURE() << "no error; expected " << texts.front();
  } catch (const InvalidInputError& error) {
    for (const std::string& text : texts) EXPECT_THAT(error.what(), HasSubstr(text));
  }
}

TEST(EvalPipelineTest, ResultLongerThanCaptureIsAnError) {
  const int frames = Capture::Open(SharedCapture()).NumFrames();
  const fs::path result = MakeResult(testing::MakeTempDir() / "result", 2, frames - 2, {0, 0, 0});
  // result.json says one frame more than the capture has after frame 2.
  nlohmann::json info = nlohmann::json::parse(ReadFileToString(result / "result.json"));
  info["frame_count"] = frames - 1;
  WriteFileAtomically(result / "result.json", [&](std::ostream& out) { out << info.dump(); });
  EvalPipelineOptions options;
  options.capture = SharedCapture();
  options.result = result;
  ExpectInvalid(options, {"different lengths", (result / "result.json").string(), "capture.json",
                          fmt::format("covers frames 2..{}", frames)});
  EXPECT_FALSE(fs::exists(result / "eval" / "summary.json"));
}

TEST(EvalPipelineTest, JointsFileLengthDifferentFromResultJsonIsAnError) {
  const fs::path result = MakeResult(testing::MakeTempDir() / "result", 1, 3, {0, 0, 0});
  nlohmann::json info = nlohmann::json::parse(ReadFileToString(result / "result.json"));
  info["frame_count"] = 4;
  WriteFileAtomically(result / "result.json", [&](std::ostream& out) { out << info.dump(); });
  EvalPipelineOptions options;
  options.capture = SharedCapture();
  options.result = result;
  ExpectInvalid(options, {(result / "joints.json").string(), "has 3 frames", "frame_count 4"});
}

TEST(EvalPipelineTest, DifferentFrameRateIsAnError) {
  const fs::path result = MakeResult(testing::MakeTempDir() / "result", 0, 2, {0, 0, 0}, 25.0);
  EvalPipelineOptions options;
  options.capture = SharedCapture();
  options.result = result;
  ExpectInvalid(options, {"different frame rates", "25 Hz"});
}

TEST(EvalPipelineTest, JointNamesThatDoNotMatchAreAnError) {
  GroundTruthJoints joints = CaptureTruth();
  joints.positions.resize(2);
  for (std::string& name : joints.joint_names)
    if (name == "l_elbow") name = "LeftElbow";
  const fs::path result =
      MakeResult(testing::MakeTempDir() / "result", 0, 2, {0, 0, 0}, 0, &joints);
  EvalPipelineOptions options;
  options.capture = SharedCapture();
  options.result = result;
  ExpectInvalid(options, {(result / "joints.json").string(), "do not match", "missing l_elbow"});
}

TEST(EvalPipelineTest, CaptureWithoutGroundTruthJointsIsAnError) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path capture = testing::CopyTestCapture(SharedCapture(), dir, "no_truth");
  CaptureManifest manifest = ReadCaptureManifest(capture / kCaptureManifestFile);
  ASSERT_FALSE(manifest.ground_truth_joints.empty());
  manifest.ground_truth_joints.clear();
  WriteCaptureManifest(capture / kCaptureManifestFile, manifest);
  EvalPipelineOptions options;
  options.capture = capture;
  options.result = MakeResult(dir / "result", 0, 2, {0, 0, 0});
  ExpectInvalid(options, {"has no ground-truth joints", (capture / "capture.json").string()});
}

TEST(EvalPipelineTest, MissingInputsAndGnuplot) {
  const fs::path dir = testing::MakeTempDir();
  EvalPipelineOptions options;
  options.capture = SharedCapture();
  options.result = dir / "no_result";
  EXPECT_THROW(RunEvalPipeline(options), IoError);  // result.json missing
  options.result = MakeResult(dir / "result", 0, 2, {0, 0, 0});
  options.plot.gnuplot = "/nonexistent/gnuplot";
  try {
    RunEvalPipeline(options);
    ADD_FAILURE() << "no error";
  } catch (const IoError& error) {
    EXPECT_THAT(error.what(), HasSubstr("gnuplot"));
  }
  // The folder is staged: a failed plot leaves no output at all.
  EXPECT_FALSE(fs::exists(options.result / "eval"));
  EXPECT_FALSE(fs::exists(options.result / "eval.partial"));
  options.capture = dir / "no_capture";
  EXPECT_THROW(RunEvalPipeline(options), IoError);
}

}  // namespace
}  // namespace markerless
