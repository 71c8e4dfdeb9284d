#include "markerless/pipeline/tracking_pipeline.h"
#include "markerless/pipeline/eval_pipeline.h"

#include <gtest/gtest.h>

#include <cmath>

#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "markerless/body/body_builders.h"
#include "markerless/body/humanoid.h"
#include "markerless/image/image_io.h"
#include "markerless/io/body_file.h"
#include "markerless/io/body_source.h"
#include "markerless/io/capture.h"
#include "markerless/synth/synth_testing.h"
#include "markerless/io/tracking_result.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;

// The shared test capture: the humanoid walking, 2 ring cameras at 160x120, 8 frames at 60 Hz,
// 3 x 5 background frames, ground truth (masks, joints, motion, body).
const fs::path& Capture2() { return testing::SharedTestCapture(); }

// Small, fast settings: 30 particles, 3 layers, ground-truth masks.
TrackingPipelineOptions FastOptions(const fs::path& capture, const fs::path& out) {
  TrackingPipelineOptions options;
  options.capture = capture;
  options.out = out;
  options.masks = "truth";
  options.frames = "4";
  options.annealing.particles = 30;
  options.annealing.layers = 3;
  options.annealing.seed = 7;
  options.annealing.threads = 1;
  options.command_line = "tracking_pipeline_test";
  return options;
}

template <typename Error>
std::string ErrorOf(const std::function<void()>& run) {
  try {
    run();
  } catch (const Error& error) {
    return error.what();
  } catch (const std::exception& error) {
    return std::string("WRONG EXCEPTION TYPE: ") + error.what();
  }
  return "NO ERROR";
}

void ExpectContains(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "'" << text << "' lacks '" << part << "'";
}

// The body the command builds for --body procedural on the test capture.
// The body `track --body procedural` builds: the default tracking layout (with the mid-spine).
BodyModel CommandBody(const fs::path& capture) {
  BodySourceOptions source;
  source.layout = TrackingPipelineOptions{}.layout;
  EXPECT_TRUE(source.layout.spine);
  return BuildBody(LoadBody(capture / "ground_truth" / "body.glb").skeleton, "procedural", source);
}

TEST(TrackingPipelineTest, WritesEveryOutputAndTracksCloseToTheTruth) {
  const fs::path dir = testing::MakeTempDir();
  TrackingPipelineOptions options = FastOptions(Capture2(), dir / "result");
  options.annealing.recovery.enabled = false;  // its searches would add evaluations
  const TrackingPipelineSummary result = RunTrackingPipeline(options);
  EXPECT_EQ(result.frames, 4);
  EXPECT_EQ(result.masks, "truth");
  EXPECT_EQ(result.init, "truth");
  // N M + 1 per frame, plus at most 3 refinement rounds of 2 D + 2 (D = 28: 25 DOF + mid-spine)
  // and the refined state's energy.
  EXPECT_GE(result.evaluations, 4 * (30 * 3 + 1));
  EXPECT_LE(result.evaluations, 4 * (30 * 3 + 1 + 3 * (2 * 28 + 2) + 1));
  // The tracker body is built on the actor's own skeleton (ground_truth/body.glb): exact fit.
  ExpectContains(result.body, "ground_truth/body.glb");
  EXPECT_LT(result.init_error_m, 1e-3);
  ASSERT_TRUE(result.mean_joint_error_m.has_value());
  EXPECT_LT(*result.mean_joint_error_m, 0.060) << result.ToString();
  EXPECT_FALSE(fs::exists(dir / "result.partial"));

  // synth writes the actor body into the capture and names it in the provenance.
  const Capture capture = Capture::Open(Capture2());
  EXPECT_EQ(capture.manifest().provenance.at("ground_truth_body"), "ground_truth/body.glb");
  const BodyModel actor = LoadBody(Capture2() / "ground_truth" / "body.glb");
  const BodyModel expected_actor = MakeProceduralBody(MakeSampleHumanoid());
  EXPECT_EQ(actor.skin.vertices, expected_actor.skin.vertices);
  EXPECT_EQ(actor.skeleton.NumChannels(), expected_actor.skeleton.NumChannels());

  const TrackingResult read = ReadTrackingResult(dir / "result");
  EXPECT_TRUE(read.info.complete);
  EXPECT_EQ(read.info.first_frame, 0);
  EXPECT_EQ(read.info.frame_count, 4);
  EXPECT_EQ(read.info.frame_rate_hz, 60);
  EXPECT_EQ(read.info.capture, fs::absolute(Capture2()).lexically_normal());
  EXPECT_EQ(read.info.provenance.at("seed"), "7");
  ExpectContains(read.info.options_json, "\"particles\":30");
  EXPECT_EQ(read.frames, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(read.body.layout.dofs, CommandBody(Capture2()).layout.dofs);
  for (const char* name : {"motion.bvh", "motion.asf", "motion.amc", "joints.csv"})
    EXPECT_TRUE(fs::exists(dir / "result" / name)) << name;
  // joints.json holds the forward kinematics of state.csv.
  const GroundTruthJoints expected = TrackedJoints(read.body, read.states, 60);
  EXPECT_EQ(read.joints.positions, expected.positions);
  ASSERT_EQ(read.log.size(), 4u);
  for (const TrackingLogRow& row : read.log) {
    EXPECT_EQ(row.views, 2);
    // Every estimate is diagnosed part by part (recovery itself is off by default).
    EXPECT_FALSE(std::isnan(row.unexplained));
    EXPECT_EQ(row.recovered, "");
    EXPECT_EQ(row.recovery_evaluations, 0);
    EXPECT_EQ(row.ess.size(), 3u);
    EXPECT_GT(row.energy, 0);
    EXPECT_LT(row.energy, 1);
  }
  // Per-frame joint error against the capture's ground truth, from the files alone.
  const GroundTruthJoints truth = ReadGroundTruthJoints(Capture2() / "ground_truth" / "joints.json");
  for (int k = 0; k < 4; ++k) {
    double error = 0;
    for (int j = 0; j < kNumEvalJoints; ++j)
      error += (read.joints.positions[k][j] - truth.positions[k][j]).norm() / kNumEvalJoints;
    EXPECT_LT(error, 0.080) << "frame " << k;
  }
}

TEST(TrackingPipelineTest, SameSeedGivesIdenticalBytesForOneAndTwoThreads) {
  const fs::path dir = testing::MakeTempDir();
  TrackingPipelineOptions one = FastOptions(Capture2(), dir / "one");
  one.frames = "1:3";
  TrackingPipelineOptions two = one;
  two.out = dir / "two";
  two.annealing.threads = 2;
  RunTrackingPipeline(one);
  RunTrackingPipeline(two);
  for (const char* name : {"state.csv", "joints.json", "joints.csv", "motion.bvh", "motion.amc", "body.glb"})
    EXPECT_EQ(ReadFileToString(dir / "one" / name), ReadFileToString(dir / "two" / name)) << name;
  EXPECT_EQ(ReadTrackingResult(dir / "one").frames, (std::vector<int>{1, 2, 3}));
  // Another seed gives another result.
  TrackingPipelineOptions other = one;
  other.out = dir / "other";
  other.annealing.seed = 8;
  RunTrackingPipeline(other);
  EXPECT_NE(ReadFileToString(dir / "one" / "state.csv"), ReadFileToString(dir / "other" / "state.csv"));
}

TEST(TrackingPipelineTest, AutoMasksAreSegmentedFromTheBackgroundFrames) {
  const fs::path dir = testing::MakeTempDir();
  TrackingPipelineOptions options = FastOptions(Capture2(), dir / "result");
  options.masks = "auto";  // the test capture has no masks/: segmented on the fly
  options.frames = "2";
  const TrackingPipelineSummary result = RunTrackingPipeline(options);
  EXPECT_EQ(result.masks, "segment");
  EXPECT_EQ(result.frames, 2);
  EXPECT_EQ(result.empty_views, 0);
  ASSERT_TRUE(result.mean_joint_error_m.has_value());
  EXPECT_LT(*result.mean_joint_error_m, 0.080) << result.ToString();
}

TEST(TrackingPipelineTest, CaptureWithoutMasksOrBackgroundIsAClearError) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path& bare = testing::SharedTestCapture(
      {.background_per_period = 0, .body = "procedural", .seed = 3, .video = {}});
  TrackingPipelineOptions options = FastOptions(bare, dir / "result");
  options.masks = "auto";
  const std::string message = ErrorOf<InvalidInputError>([&] { RunTrackingPipeline(options); });
  ExpectContains(message, "neither masks nor background frames");
  ExpectContains(message, bare.string());
  options.masks = "segment";
  ExpectContains(ErrorOf<InvalidInputError>([&] { RunTrackingPipeline(options); }), "no background frames");
  options.masks = "capture";
  ExpectContains(ErrorOf<InvalidInputError>([&] { RunTrackingPipeline(options); }), "has no masks");
  EXPECT_FALSE(fs::exists(dir / "result"));
  EXPECT_FALSE(fs::exists(dir / "result.partial"));
}

TEST(TrackingPipelineTest, BodyWhoseSkeletonDoesNotMatchTheTruthIsAClearError) {
  const fs::path dir = testing::MakeTempDir();
  // A child-sized humanoid: same joints, bones 30% shorter than the actor's.
  SaveBody(dir / "small.glb", BuildBody(MakeSampleHumanoid(1.2), "cylinders"));
  TrackingPipelineOptions options = FastOptions(Capture2(), dir / "result");
  options.body = (dir / "small.glb").string();
  const std::string message = ErrorOf<InvalidInputError>([&] { RunTrackingPipeline(options); });
  ExpectContains(message, "cannot be matched to the ground truth");
  ExpectContains(message, "mean joint error");
  ExpectContains(message, "small.glb");
  EXPECT_FALSE(fs::exists(dir / "result"));
  // The same body with --init standing needs no match and tracks.
  options.init = "standing";
  options.frames = "1";
  EXPECT_EQ(RunTrackingPipeline(options).frames, 1);
  // A --skeleton for a body file is refused.
  options.skeleton = "humanoid";
  options.overwrite = true;
  ExpectContains(ErrorOf<InvalidInputError>([&] { RunTrackingPipeline(options); }), "--skeleton");
}

TEST(TrackingPipelineTest, InitialPoseFiles) {
  const fs::path dir = testing::MakeTempDir();
  const BodyModel body = CommandBody(Capture2());
  // A bounded DOF (a knee or elbow hinge) set past its upper limit.
  int bounded = -1;
  for (int i = 0; i < body.layout.Size() && bounded < 0; ++i)
    if (std::isfinite(body.layout.dofs[i].limits.upper) && body.layout.dofs[i].joint != 0) bounded = i;
  ASSERT_GE(bounded, 0);
  const StateDof& dof = body.layout.dofs[bounded];
  {
    std::ofstream out(dir / "outside.json");
    out << "{\"" << dof.name << "\": " << dof.limits.upper + 0.5 << "}";
  }
  TrackingPipelineOptions options = FastOptions(Capture2(), dir / "result");
  options.init = (dir / "outside.json").string();
  const std::string message = ErrorOf<InvalidInputError>([&] { RunTrackingPipeline(options); });
  ExpectContains(message, dof.name);
  EXPECT_FALSE(fs::exists(dir / "result"));
  {
    std::ofstream out(dir / "unknown.json");
    out << "{\"nosuchjoint.Rx\": 0.1}";
  }
  options.init = (dir / "unknown.json").string();
  ExpectContains(ErrorOf<ParseError>([&] { RunTrackingPipeline(options); }), "nosuchjoint.Rx");

  // A state.csv of an earlier result as the pose file: its first row starts tracking, and frame 2
  // tracked from the state of frame 2 of a truth-initialised run is close to it.
  TrackingPipelineOptions truth = FastOptions(Capture2(), dir / "truth");
  truth.frames = "2:3";
  RunTrackingPipeline(truth);
  options.init = (dir / "truth" / "state.csv").string();
  options.frames = "2:3";
  const TrackingPipelineSummary from_file = RunTrackingPipeline(options);
  EXPECT_EQ(from_file.init, "file");
  EXPECT_LT(*from_file.mean_joint_error_m, 0.080);
}

TEST(TrackingPipelineTest, EmptyViewMaskIsSkippedWithAWarning) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path capture = testing::CopyTestCapture(Capture2(), dir, "capture");
  const Capture opened = Capture::Open(capture);
  const fs::path mask_path = opened.FramePath(opened.manifest().ground_truth_masks, 0, 1);
  GrayImage empty = ReadImageGray(mask_path);
  empty.Fill(0);
  WritePng(mask_path, empty);
  TrackingPipelineOptions options = FastOptions(capture, dir / "result");
  options.frames = "3";
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  const TrackingPipelineSummary result = RunTrackingPipeline(options);
  const std::string logged =
      ::testing::internal::GetCapturedStdout() + ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(result.frames, 3);
  EXPECT_EQ(result.empty_views, 1);
  ExpectContains(logged, "frame 1: view '" + opened.rig().cameras[0].name + "' has an empty silhouette");
  const TrackingResult read = ReadTrackingResult(dir / "result");
  EXPECT_EQ(read.log[0].views, 2);
  EXPECT_EQ(read.log[1].views, 1);  // tracked from the other view
  EXPECT_EQ(read.log[2].views, 2);
}

TEST(TrackingPipelineTest, FramesOutOfRangeAreAnErrorBeforeAnythingIsWritten) {
  const fs::path dir = testing::MakeTempDir();
  TrackingPipelineOptions options = FastOptions(Capture2(), dir / "result");
  options.frames = "5:99";
  const std::string message = ErrorOf<InvalidInputError>([&] { RunTrackingPipeline(options); });
  ExpectContains(message, "--frames 5:99");
  ExpectContains(message, "0..7");
  EXPECT_FALSE(fs::exists(dir / "result"));
}

// --corrupt PART@FRAME re-initialises the filter at the previous estimate put wrong: the frame's
// error jumps (the heading turned by 180 degrees is far off), it is recorded in the options, and
// bad specs are errors before anything is written.
TEST(TrackingPipelineTest, CorruptPutsTheStateWrongBeforeTheFrame) {
  const fs::path dir = testing::MakeTempDir();
  TrackingPipelineOptions options = FastOptions(Capture2(), dir / "result");
  options.annealing.recovery.enabled = false;
  const TrackingPipelineSummary plain = RunTrackingPipeline(options);
  options.out = dir / "corrupted";
  options.corrupt = "heading@2";
  const TrackingPipelineSummary corrupted = RunTrackingPipeline(options);
  ASSERT_TRUE(plain.max_joint_error_m && corrupted.max_joint_error_m);
  EXPECT_GT(*corrupted.max_joint_error_m, *plain.max_joint_error_m + 0.1)
      << plain.ToString() << " / " << corrupted.ToString();
  ExpectContains(ReadTrackingResultInfo(dir / "corrupted").options_json, "\"corrupt\":\"heading@2\"");
  for (const auto& [spec, expected] : std::vector<std::pair<std::string, std::string>>{
           {"heading", "expected PART@FRAME"},
           {"torso@2", "unknown state corruption 'torso'"},
           {"heading@x", "the frame 'x'"},
           {"heading@0", "not among the tracked frames 0..3 after the first"},
           {"left_arm@4", "not among the tracked frames 0..3"}}) {
    options.out = dir / "never";
    options.corrupt = spec;
    ExpectContains(ErrorOf<InvalidInputError>([&] { RunTrackingPipeline(options); }), expected);
    EXPECT_FALSE(fs::exists(dir / "never")) << spec;
  }
}

TEST(TrackingPipelineTest, NegativeOrNonFiniteInitialStddevIsAClearError) {
  const fs::path dir = testing::MakeTempDir();
  TrackingPipelineOptions options = FastOptions(Capture2(), dir / "result");
  options.sigma.root_rotation = -1.0;
  ExpectContains(ErrorOf<InvalidInputError>([&] { RunTrackingPipeline(options); }),
                 "initial root rotation stddev -1 is not finite and >= 0");
  options.sigma = {};
  options.sigma.translation = std::numeric_limits<double>::quiet_NaN();
  ExpectContains(ErrorOf<InvalidInputError>([&] { RunTrackingPipeline(options); }),
                 "initial translation stddev nan");
  EXPECT_FALSE(fs::exists(dir / "result"));
}

TEST(TrackingPipelineTest, ExistingOutputNeedsOverwrite) {
  const fs::path dir = testing::MakeTempDir();
  fs::create_directories(dir / "result");
  WriteFileAtomically(dir / "result" / "old.txt", [](std::ostream& out) { out << "old"; });
  TrackingPipelineOptions options = FastOptions(Capture2(), dir / "result");
  options.frames = "1";
  ExpectContains(ErrorOf<InvalidInputError>([&] { RunTrackingPipeline(options); }), "--overwrite");
  EXPECT_TRUE(fs::exists(dir / "result" / "old.txt"));
  options.overwrite = true;
  RunTrackingPipeline(options);
  EXPECT_FALSE(fs::exists(dir / "result" / "old.txt"));
  EXPECT_EQ(ReadTrackingResultInfo(dir / "result").frame_count, 1);
}

TEST(TrackingPipelineTest, FrameWithEveryViewEmptyKeepsThePreviousPoseFlaggedLost) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path capture = testing::CopyTestCapture(Capture2(), dir, "capture");
  const Capture opened = Capture::Open(capture);
  for (int c = 0; c < opened.NumCameras(); ++c) {
    const fs::path mask_path = opened.FramePath(opened.manifest().ground_truth_masks, c, 2);
    GrayImage empty = ReadImageGray(mask_path);
    empty.Fill(0);
    WritePng(mask_path, empty);
  }
  TrackingPipelineOptions options = FastOptions(capture, dir / "result");
  options.frames = "4";
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  const TrackingPipelineSummary result = RunTrackingPipeline(options);
  const std::string logged =
      ::testing::internal::GetCapturedStdout() + ::testing::internal::GetCapturedStderr();
  ExpectContains(logged, "frame 2: every view's mask is empty");
  EXPECT_EQ(result.frames, 4);
  EXPECT_EQ(result.empty_views, opened.NumCameras());
  const TrackingResult read = ReadTrackingResult(dir / "result");
  EXPECT_TRUE(read.info.complete);
  EXPECT_EQ(read.states[2], read.states[1]);  // the previous pose, kept
  EXPECT_TRUE(read.log[2].lost);
  EXPECT_EQ(read.log[2].views, 0);
  EXPECT_FALSE(read.log[3].lost);  // tracked again from frame 3's views
}

TEST(TrackingPipelineTest, FailingRunKeepsThePartialResult) {
  const fs::path dir = testing::MakeTempDir();
  // The mask of frame 2 is not a PNG any more: reading it fails part-way through the run.
  const fs::path capture = testing::CopyTestCapture(Capture2(), dir, "capture");
  const Capture opened = Capture::Open(capture);
  WriteFileAtomically(opened.FramePath(opened.manifest().ground_truth_masks, 1, 2),
                      [](std::ostream& out) { out << "not a png"; });
  TrackingPipelineOptions options = FastOptions(capture, dir / "result");
  options.frames = "5";
  EXPECT_ANY_THROW(RunTrackingPipeline(options));
  const TrackingResult partial = ReadTrackingResult(dir / "result");
  EXPECT_FALSE(partial.info.complete);
  EXPECT_EQ(partial.frames, (std::vector<int>{0, 1}));
  EXPECT_EQ(partial.log.size(), 2u);
  EXPECT_FALSE(fs::exists(dir / "result.partial"));

  // An exception from the progress callback (e.g. an interrupt) likewise.
  TrackingPipelineOptions interrupted = FastOptions(Capture2(), dir / "interrupted");
  interrupted.frames = "4";
  EXPECT_THROW(RunTrackingPipeline(interrupted,
                            [](const TrackingProgress& p) {
                              if (p.done == 3) throw IoError("stopped by the test");
                            }),
               IoError);
  const TrackingResult stopped = ReadTrackingResult(dir / "interrupted");
  EXPECT_FALSE(stopped.info.complete);
  EXPECT_EQ(stopped.info.frame_count, 3);
  // The frames it kept are the frames a complete run computes (same seed).
  interrupted.out = dir / "complete";
  RunTrackingPipeline(interrupted);
  const TrackingResult complete = ReadTrackingResult(dir / "complete");
  for (int k = 0; k < 3; ++k) EXPECT_EQ(stopped.states[k], complete.states[k]);
}

// --no-ground-truth reads nothing under ground_truth/: with every ground-truth file replaced by
// garbage it still tracks (from the automatic first pose), while a run that reads the truth fails
// on the first of them; what would need the truth is refused by name before anything is written;
// `eval` scores the result afterwards.
TEST(TrackingPipelineTest, NoGroundTruthReadsNothingOfTheTruthAndRefusesWhatNeedsIt) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path capture = dir / "capture";
  fs::copy(Capture2(), capture, fs::copy_options::recursive);
  for (const char* name : {"joints.json", "motion.bvh", "body.glb"}) {
    ASSERT_TRUE(fs::exists(capture / "ground_truth" / name)) << name;
    std::ofstream(capture / "ground_truth" / name, std::ios::trunc) << "not a ground-truth file";
  }
  TrackingPipelineOptions options = FastOptions(capture, dir / "result");
  options.masks = "segment";
  options.frames = "3:4";
  options.annealing.particles = 30;
  options.init = "";
  options.body = "cylinders";     // cheap to render: the start search is ~20,000 evaluations
  options.skeleton = "humanoid";  // the actor's proportions, not read from the capture
  options.auto_start.headings = 4;
  options.auto_start.limb_rounds = 1;
  options.auto_start.anneal_passes = 1;
  // Reading the truth fails on the garbage (so the run below could fail if it read any).
  {
    TrackingPipelineOptions reading = options;
    reading.out = dir / "reading";
    EXPECT_THROW(RunTrackingPipeline(reading), Error);
    EXPECT_FALSE(fs::exists(dir / "reading"));
  }
  options.no_ground_truth = true;
  const TrackingPipelineSummary summary = RunTrackingPipeline(options);
  EXPECT_EQ(summary.frames, 2);
  EXPECT_EQ(summary.init, "auto");  // the default without ground truth
  EXPECT_GT(summary.init_evaluations, 0);
  EXPECT_FALSE(summary.mean_joint_error_m.has_value());
  const TrackingResult read = ReadTrackingResult(dir / "result");
  EXPECT_EQ(read.info.provenance.at("ground_truth"), "not read");
  ExpectContains(read.info.options_json, "\"no_ground_truth\":true");

  // Refused, naming the flag, with nothing written.
  const auto refused = [&](TrackingPipelineOptions bad, const std::string& part) {
    bad.out = dir / "refused";
    ExpectContains(ErrorOf<InvalidInputError>([&] { RunTrackingPipeline(bad); }), part);
    EXPECT_FALSE(fs::exists(dir / "refused"));
  };
  TrackingPipelineOptions bad = options;
  bad.init = "truth";
  refused(bad, "--init truth");
  bad = options;
  bad.masks = "truth";
  refused(bad, "--masks truth");
  bad = options;
  bad.skeleton = "";
  refused(bad, "--skeleton");
  bad = options;
  bad.skeleton = "";
  bad.body = (capture / "ground_truth" / "body.glb").string();
  refused(bad, "ground_truth folder");

  // eval afterwards, against the intact capture's truth: the result is scored.
  EvalPipelineOptions eval;
  eval.capture = Capture2();
  eval.result = dir / "result";
  eval.plots = false;
  eval.out = dir / "eval";
  const EvalPipelineSummary scored = RunEvalPipeline(eval);
  EXPECT_EQ(scored.evaluation.frames.size(), 2u);
  EXPECT_TRUE(std::isfinite(scored.evaluation.summary.mpjpe_mm)) << scored.evaluation.summary.mpjpe_mm;
  std::printf("no-ground-truth start on the test capture: %s\n", scored.evaluation.OneLine().c_str());
}

// The body fit's settings for tests: 2 fit frames, one step size, a small first-pose search.
BodyFitSettings SmallFit() {
  BodyFitSettings fit;
  fit.skin = "cylinders";
  fit.span_s = 0.05;  // frames 3 and 6 of the 60 Hz capture
  fit.fit.frames = 2;
  fit.fit.steps = {0.08};
  fit.fit.sweeps = 1;
  fit.fit.start.headings = 2;
  fit.fit.start.limb_rounds = 1;
  fit.fit.start.anneal_passes = 0;
  return fit;
}

TEST(TrackingPipelineTest, BodyAutoIsTheDefaultWithoutTruthAndStartsFromTheFitsPose) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path capture = dir / "capture";
  fs::copy(Capture2(), capture, fs::copy_options::recursive);
  for (const char* name : {"joints.json", "motion.bvh", "body.glb"})
    std::ofstream(capture / "ground_truth" / name, std::ios::trunc) << "not a ground-truth file";
  TrackingPipelineOptions options = FastOptions(capture, dir / "result");
  options.masks = "segment";
  options.frames = "3:5";
  options.init = "";
  options.body = "";  // the default: auto without ground truth
  options.no_ground_truth = true;
  options.body_fit = SmallFit();
  const TrackingPipelineSummary summary = RunTrackingPipeline(options);
  ASSERT_TRUE(summary.body_fit.has_value());
  EXPECT_EQ(summary.body_fit->frames, (std::vector<int>{3, 5}));
  EXPECT_EQ(summary.init, "auto");
  EXPECT_EQ(summary.init_evaluations, summary.body_fit->start.evaluations);
  ExpectContains(summary.body, "auto: cylinders on the humanoid skeleton");
  ExpectContains(summary.body_fit_table, "stature");
  ExpectContains(summary.ToString(), "body fitted to frames 3, 5");
  EXPECT_EQ(summary.frames, 3);
  const TrackingResult read = ReadTrackingResult(dir / "result");
  ExpectContains(read.info.provenance.at("body_fit_factors"), "overall");
  ExpectContains(read.info.options_json, "\"body_fit\"");
  // The result's body is the fitted one, and the first tracked frame starts at the fit's pose
  // of that frame (no second search): its energy is at most the fit's.
  EXPECT_EQ(read.body.skin.vertices, summary.body_fit->body.skin.vertices);
  EXPECT_LE(read.log.front().energy, summary.body_fit->start.energy + 0.05);
  // Same bytes again (a seeded fit).
  TrackingPipelineOptions again = options;
  again.out = dir / "again";
  again.annealing.threads = 2;
  RunTrackingPipeline(again);
  EXPECT_EQ(ReadFileToString(dir / "again" / "state.csv"), ReadFileToString(dir / "result" / "state.csv"));
  // eval scores the fitted body against the intact capture, segment by segment.
  EvalPipelineOptions eval;
  eval.capture = Capture2();
  eval.result = dir / "result";
  eval.plots = false;
  const EvalPipelineSummary scored = RunEvalPipeline(eval);
  EXPECT_EQ(scored.evaluation.segments.size(), 11u);
  std::printf("body auto on the test capture: %s\n%s\n", scored.evaluation.OneLine().c_str(),
              summary.body_fit_table.c_str());
}

}  // namespace
}  // namespace markerless
