#include "markerless/pipeline/eval_pipeline.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <system_error>
#include <utility>

#include "markerless/io/capture.h"
#include "markerless/util/error.h"
#include "markerless/util/staged_directory.h"
#include "markerless/util/require.h"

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
    MARKERLESS_REQUIRE(
        std::abs(estimate_length - truth_length) <= std::max(0.030, 0.2 * truth_length),
        "the result's skeleton does not match the ground truth's: segment {}-{} is {:.0f} mm in "
        "{} but {:.0f} mm in {} (track with a body of the subject's proportions)",
        EvalJointName(a), EvalJointName(b), estimate_length * 1e3, estimate_name,
        truth_length * 1e3, truth_name);
  }
}

}  // namespace

bool EvalPipelineOptions::Check(std::string* why) const {
  const auto fail = [why](std::string message) {
    if (why) *why = std::move(message);
    return false;
  };
  if (capture.empty()) return fail("no capture folder given");
  if (result.empty()) return fail("no result folder given");
  std::string reason;
  if (!evaluation.Check(&reason)) return fail(reason);
  if (plots && !plot.Check(&reason)) return fail(reason);
  return true;
}

EvalPipelineSummary RunEvalPipeline(const EvalPipelineOptions& options) {
  if (std::string why; !options.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  // Cheap checks first: the output folder, then the inputs.
  const fs::path out_dir = options.out.empty() ? options.result / "eval" : options.out;
  if (fs::exists(out_dir) && !options.overwrite)
    MARKERLESS_THROW(InvalidInputError, "{} exists; pass --overwrite to replace it",
                     out_dir.string());

  EvalPipelineSummary out;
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
  MARKERLESS_REQUIRE(!info.joints_file.empty(), "{}: names no joints file", result_json.string());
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

  out.out_dir = out_dir;
  StagedDirectory staged(out_dir, options.overwrite);
  const std::vector<std::pair<std::string, std::string>> inputs = {
      {"capture", capture.dir().string()},
      {"ground_truth_joints", truth_file.string()},
      {"result", options.result.string()},
      {"result_joints", estimate_file.string()},
      {"result_complete", info.complete ? "true" : "false"},
  };
  WriteEvaluationSummary(staged.staging() / "summary.json", out.evaluation, inputs);
  WriteEvaluationCsv(staged.staging() / "per_frame.csv", out.evaluation);
  std::vector<std::string> names = {"summary.json", "per_frame.csv"};
  if (options.plots) {
    const std::string label = fs::absolute(options.result).lexically_normal().filename().string();
    for (const fs::path& png :
         WriteErrorPlots(out.evaluation, staged.staging(), label, options.plot))
      names.push_back(png.filename().string());
  }
  staged.Commit();
  for (const std::string& name : names) out.files.push_back(out_dir / name);
  return out;
}

}  // namespace markerless
