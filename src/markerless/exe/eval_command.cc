#include "markerless/exe/eval_command.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <cstdio>
#include <system_error>

#include "markerless/exe/commands.h"
#include "markerless/io/capture.h"
#include "markerless/util/error.h"

namespace markerless {

namespace fs = std::filesystem;

namespace {

// The same folder? (Both canonicalised where they exist; plain comparison otherwise.)
bool SameFolder(const fs::path& a, const fs::path& b) {
  std::error_code error_a, error_b;
  const fs::path ca = fs::weakly_canonical(a, error_a);
  const fs::path cb = fs::weakly_canonical(b, error_b);
  if (error_a || error_b) return a == b;
  return ca == cb;
}

}  // namespace

namespace {

// The result must come from a body with the subject's proportions: the median length over frames
// of each limb and torso segment between evaluation joints (a rigid skeleton keeps them constant)
// must agree with the ground truth's within max(30 mm, 20 %). Otherwise the errors would measure
// a different skeleton, not the tracking: InvalidInputError naming the segment and both lengths.
void CheckSameBoneLengths(const GroundTruthJoints& truth, const GroundTruthJoints& estimate,
                          const std::string& truth_name, const std::string& estimate_name) {
  const std::array<int, kNumEvalJoints> t = FindEvalJoints(truth.joint_names, truth_name);
  const std::array<int, kNumEvalJoints> e = FindEvalJoints(estimate.joint_names, estimate_name);
  using J = EvalJoint;
  const std::array<std::pair<J, J>, 11> segments = {{
      {J::kPelvis, J::kThorax},          {J::kLeftHip, J::kRightHip},
      {J::kLeftShoulder, J::kRightShoulder}, {J::kLeftHip, J::kLeftKnee},
      {J::kLeftKnee, J::kLeftAnkle},     {J::kRightHip, J::kRightKnee},
      {J::kRightKnee, J::kRightAnkle},   {J::kLeftShoulder, J::kLeftElbow},
      {J::kLeftElbow, J::kLeftWrist},    {J::kRightShoulder, J::kRightElbow},
      {J::kRightElbow, J::kRightWrist}}};
  const auto median_length = [](const GroundTruthJoints& joints, int a, int b) {
    std::vector<double> lengths;
    for (const std::vector<Eigen::Vector3d>& frame : joints.positions) {
      if (a >= static_cast<int>(frame.size()) || b >= static_cast<int>(frame.size())) continue;
      const double length = (frame[a] - frame[b]).norm();
      if (std::isfinite(length)) lengths.push_back(length);
    }
    if (lengths.empty()) return std::numeric_limits<double>::quiet_NaN();
    std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
    return lengths[lengths.size() / 2];
  };
  for (const auto& [a, b] : segments) {
    const int ia = static_cast<int>(a), ib = static_cast<int>(b);
    const double truth_length = median_length(truth, t[ia], t[ib]);
    const double estimate_length = median_length(estimate, e[ia], e[ib]);
    if (!std::isfinite(truth_length) || !std::isfinite(estimate_length)) continue;
    MARKERLESS_CHECK(
        std::abs(estimate_length - truth_length) <= std::max(0.030, 0.2 * truth_length),
        "the result's skeleton does not match the ground truth's: segment {}-{} is {:.0f} mm in "
        "{} but {:.0f} mm in {} (track with a body of the subject's proportions)",
        EvalJointName(a), EvalJointName(b), estimate_length * 1e3, estimate_name,
        truth_length * 1e3, truth_name);
  }
}

}  // namespace

EvalCommandResult RunEvalImpl(const EvalCommandOptions& options) {
  MARKERLESS_CHECK(!options.capture.empty(), "no capture folder given");
  MARKERLESS_CHECK(!options.result.empty(), "no result folder given");
  if (std::string why; !options.evaluation.Check(&why))
    MARKERLESS_THROW(InvalidInputError, "{}", why);
  if (std::string why; options.plots && !options.plot.Check(&why))
    MARKERLESS_THROW(InvalidInputError, "{}", why);

  EvalCommandResult out;
  out.info = ReadTrackingResultInfo(options.result);
  const TrackingResultInfo& info = out.info;
  const fs::path result_json = options.result / kTrackingResultFile;
  const Capture capture = Capture::Open(options.capture);
  const fs::path capture_json = capture.dir() / kCaptureManifestFile;
  if (!info.capture.empty() && !SameFolder(info.capture, capture.dir())) {
    spdlog::warn("{} was tracked on capture {}, evaluating against {}", result_json.string(),
                 info.capture.string(), capture.dir().string());
  }
  if (!info.complete)
    spdlog::warn("{}: tracking stopped early; evaluating the {} frames it tracked",
                 result_json.string(), info.frame_count);

  // Ground truth.
  const std::optional<GroundTruthJoints> truth = capture.ReadGroundTruthJoints();
  if (!truth) {
    MARKERLESS_THROW(InvalidInputError,
                     "capture {} has no ground-truth joints (no \"ground_truth\": {{\"joints\": "
                     "...}} in {}); eval needs them",
                     capture.dir().string(), capture_json.string());
  }
  const fs::path truth_file = capture.dir() / capture.manifest().ground_truth_joints;

  // Result frames against the capture's.
  if (info.frame_count <= 0)
    MARKERLESS_THROW(InvalidInputError, "{}: frame_count is 0: nothing was tracked",
                     result_json.string());
  const int last_frame = info.first_frame + info.frame_count - 1;
  if (last_frame >= capture.NumFrames()) {
    MARKERLESS_THROW(InvalidInputError,
                     "result and capture have different lengths: {} covers frames {}..{}, but "
                     "capture {} has {} frames (0..{}; {})",
                     result_json.string(), info.first_frame, last_frame, capture.dir().string(),
                     capture.NumFrames(), capture.NumFrames() - 1, capture_json.string());
  }
  const double capture_rate = capture.manifest().frame_rate_hz;
  if (std::abs(info.frame_rate_hz - capture_rate) > 1e-6 * capture_rate) {
    MARKERLESS_THROW(InvalidInputError,
                     "result and capture have different frame rates: {} says {} Hz, {} says {} Hz",
                     result_json.string(), info.frame_rate_hz, capture_json.string(),
                     capture_rate);
  }

  // Estimate.
  MARKERLESS_CHECK(!info.joints_file.empty(), "{}: names no joints file", result_json.string());
  const fs::path estimate_file = info.Path(info.joints_file);
  const GroundTruthJoints estimate = ReadGroundTruthJoints(estimate_file);
  if (estimate.NumFrames() != info.frame_count) {
    MARKERLESS_THROW(InvalidInputError, "{} has {} frames but {} says frame_count {}",
                     estimate_file.string(), estimate.NumFrames(), result_json.string(),
                     info.frame_count);
  }

  CheckSameBoneLengths(*truth, estimate, truth_file.string(), estimate_file.string());
  out.evaluation = EvaluateJoints(*truth, estimate, info.first_frame, options.evaluation,
                                  truth_file.string(), estimate_file.string());

  out.out_dir = options.out.empty() ? options.result / "eval" : options.out;
  fs::create_directories(out.out_dir);
  const std::vector<std::pair<std::string, std::string>> inputs = {
      {"capture", capture.dir().string()},
      {"ground_truth_joints", truth_file.string()},
      {"result", options.result.string()},
      {"result_joints", estimate_file.string()},
      {"result_complete", info.complete ? "true" : "false"},
  };
  out.files.push_back(out.out_dir / "summary.json");
  WriteEvaluationSummary(out.files.back(), out.evaluation, inputs);
  out.files.push_back(out.out_dir / "per_frame.csv");
  WriteEvaluationCsv(out.files.back(), out.evaluation);
  // No plot of an earlier evaluation may stay beside these numbers.
  for (const char* name : {"error_position.png", "error_orientation.png"}) {
    std::error_code ignored;
    fs::remove(out.out_dir / name, ignored);
  }
  if (options.plots) {
    const std::string label = fs::absolute(options.result).lexically_normal().filename().string();
    for (fs::path& png : WriteErrorPlots(out.evaluation, out.out_dir, label, options.plot))
      out.files.push_back(std::move(png));
  }
  return out;
}

int RunEval(int argc, char** argv) {
  CLI::App app(
      "Evaluate a tracking result against the capture's ground-truth joints over the 15 HumanEva\n"
      "joints: mean joint position error [mm] per frame and overall, per-joint errors, the\n"
      "root-aligned error (pelvis translated onto the truth's), the torso orientation error\n"
      "[deg] (angle of the relative rotation of the torso frames: up = thorax - pelvis, left =\n"
      "l_hip - r_hip made orthogonal to up) and the frames over 100 mm. Frames whose ground truth\n"
      "is missing or invalid are excluded and counted. Writes DIR/summary.json, DIR/per_frame.csv,\n"
      "DIR/error_position.png and DIR/error_orientation.png (drawn with gnuplot).",
      "markerless eval");
  EvalCommandOptions options;
  app.add_option("capture", options.capture, "Capture folder with ground-truth joints")
      ->required();
  app.add_option("result", options.result, "Tracking result folder (markerless track --out)")
      ->required();
  app.add_option("--out,-o", options.out, "Output folder (default RESULT/eval)");
  app.add_option("--threshold", options.evaluation.threshold_mm,
                 "Frames whose mean joint error exceeds this count as failures [mm]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  bool no_plots = false;
  app.add_flag("--no-plots", no_plots, "Do not draw the PNG plots (no gnuplot needed)");
  app.add_option("--plot-width", options.plot.width, "Plot width [px]")
      ->check(CLI::Range(64, 16384))
      ->capture_default_str();
  app.add_option("--plot-height", options.plot.height, "Plot height [px]")
      ->check(CLI::Range(64, 16384))
      ->capture_default_str();
  app.add_option("--gnuplot", options.plot.gnuplot, "The gnuplot program (name on PATH or path)")
      ->capture_default_str();
  bool quiet = false;
  app.add_flag("--quiet,-q", quiet, "Print only the one-line summary");
  app.footer(
      "Examples:\n"
      "  markerless eval walk_capture walk_result\n"
      "  markerless eval walk_capture walk_result --out report/eval --threshold 50");
  CLI11_PARSE(app, argc, argv);
  options.plots = !no_plots;

  const EvalCommandResult result = RunEvalImpl(options);
  if (!quiet) std::printf("%s", result.evaluation.Table().c_str());
  std::printf("eval %s: %s\n", options.result.string().c_str(),
              result.evaluation.OneLine().c_str());
  if (!quiet) {
    std::printf("wrote");
    for (const fs::path& file : result.files) std::printf(" %s", file.string().c_str());
    std::printf("\n");
  }
  return 0;
}

}  // namespace markerless
