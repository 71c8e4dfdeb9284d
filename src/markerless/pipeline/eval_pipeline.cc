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

// A result can only be scored against a truth of the same person: when the segments
// (SegmentLength) are off by more than 25 % in the median, the skeleton is clearly another
// person's (or another size altogether), and the joint errors would measure that, not the
// tracking. A body whose proportions were estimated (fit-body, track --body auto) passes even
// with a joint the silhouettes hardly show misplaced (the hip joints inside the pelvis: up to
// 45 % on the hip width); its errors are reported per segment in the summary instead.
void RequireSamePerson(const std::vector<SegmentLength>& segments, const std::string& truth_name,
                       const std::string& estimate_name) {
  std::vector<const SegmentLength*> compared;
  for (const SegmentLength& segment : segments)
    if (std::isfinite(segment.truth_m) && std::isfinite(segment.estimate_m) && segment.truth_m > 0)
      compared.push_back(&segment);
  if (compared.empty()) return;
  std::sort(compared.begin(), compared.end(), [](const SegmentLength* a, const SegmentLength* b) {
    return std::abs(a->ErrorFraction()) < std::abs(b->ErrorFraction());
  });
  const SegmentLength& median = *compared[compared.size() / 2];
  const SegmentLength& worst = *compared.back();
  MARKERLESS_REQUIRE(
      std::abs(median.ErrorFraction()) <= 0.25,
      "the result's body is not the person of the ground truth: half of its limb and torso "
      "segments are off by more than {:.0f} % (e.g. {} is {:.0f} mm long in {} but {:.0f} mm in "
      "{}); track with a body of this person's proportions (e.g. --body auto, fitted to the "
      "silhouettes)",
      100.0 * std::abs(median.ErrorFraction()), worst.Name(), worst.estimate_m * 1e3,
      estimate_name, worst.truth_m * 1e3, truth_name);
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

  const std::vector<SegmentLength> segments =
      CompareSegmentLengths(*truth, estimate, truth_file.string(), estimate_file.string());
  RequireSamePerson(segments, truth_file.string(), estimate_file.string());
  out.evaluation = EvaluateJoints(*truth, estimate, info.first_frame, options.evaluation,
                                  truth_file.string(), estimate_file.string());
  out.evaluation.segments = segments;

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
