#include "markerless/eval/evaluation.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <ostream>

#include "markerless/geometry/rotation.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"

namespace markerless {

namespace {

using Json = nlohmann::ordered_json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kMetresToMm = 1000.0;
constexpr int kPelvis = static_cast<int>(EvalJoint::kPelvis);
constexpr int kThorax = static_cast<int>(EvalJoint::kThorax);
constexpr int kLeftHip = static_cast<int>(EvalJoint::kLeftHip);
constexpr int kRightHip = static_cast<int>(EvalJoint::kRightHip);

// Mean and population standard deviation sqrt((1/n) sum (x - mean)^2) of the finite values.
struct Moments {
  int count = 0;
  double mean = 0, stddev = 0, max = 0;
  int argmax = -1;
};
Moments ComputeMoments(const std::vector<double>& values) {
  Moments m;
  double sum = 0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) continue;
    sum += values[i];
    if (m.argmax < 0 || values[i] > m.max) {
      m.max = values[i];
      m.argmax = static_cast<int>(i);
    }
    ++m.count;
  }
  if (m.count == 0) return m;
  m.mean = sum / m.count;
  double squares = 0;
  for (double v : values)
    if (std::isfinite(v)) squares += (v - m.mean) * (v - m.mean);
  m.stddev = std::sqrt(squares / m.count);
  return m;
}

// Why a truth frame cannot be evaluated ("" when it can).
std::string TruthFrameProblem(const std::vector<Eigen::Vector3d>& frame, std::size_t num_names,
                              const std::array<int, kNumEvalJoints>& index) {
  if (frame.size() != num_names)
    return fmt::format("ground truth has {} joints, {} names", frame.size(), num_names);
  for (int j = 0; j < kNumEvalJoints; ++j)
    if (!frame[index[j]].allFinite())
      return fmt::format("ground-truth joint {} is not finite", EvalJointNames()[j]);
  return "";
}

Json NumberOrNull(double value) { return std::isfinite(value) ? Json(value) : Json(nullptr); }

// Shortest round-trip text of a finite value, "" otherwise (CSV).
std::string CsvNumber(double value) {
  return std::isfinite(value) ? fmt::format("{}", value) : std::string();
}

}  // namespace

const std::array<std::string, kNumEvalJoints>& EvalJointNames() {
  static const std::array<std::string, kNumEvalJoints> kNames = [] {
    std::array<std::string, kNumEvalJoints> names;
    for (int j = 0; j < kNumEvalJoints; ++j) names[j] = EvalJointName(static_cast<EvalJoint>(j));
    return names;
  }();
  return kNames;
}

std::array<int, kNumEvalJoints> FindEvalJoints(const std::vector<std::string>& names,
                                               std::string_view what) {
  std::array<int, kNumEvalJoints> index{};
  std::vector<std::string> missing;
  for (int j = 0; j < kNumEvalJoints; ++j) {
    const auto it = std::find(names.begin(), names.end(), EvalJointNames()[j]);
    if (it == names.end()) {
      missing.push_back(EvalJointNames()[j]);
    } else {
      index[j] = static_cast<int>(it - names.begin());
    }
  }
  if (!missing.empty()) {
    MARKERLESS_THROW(InvalidInputError,
                     "{}: joint names do not match the HumanEva evaluation joints: missing {} "
                     "(found {})",
                     what, fmt::join(missing, ", "), fmt::join(names, ", "));
  }
  return index;
}

std::optional<Eigen::Matrix3d> TorsoFrame(const Eigen::Vector3d& pelvis,
                                          const Eigen::Vector3d& thorax,
                                          const Eigen::Vector3d& l_hip,
                                          const Eigen::Vector3d& r_hip) {
  constexpr double kMinLength = 1e-9;  // [m]
  const Eigen::Vector3d up_raw = thorax - pelvis;
  const double up_norm = up_raw.norm();
  if (!std::isfinite(up_norm) || up_norm < kMinLength) return std::nullopt;
  const Eigen::Vector3d up = up_raw / up_norm;
  const Eigen::Vector3d hips = l_hip - r_hip;
  const Eigen::Vector3d left_raw = hips - hips.dot(up) * up;  // Gram-Schmidt against up
  const double left_norm = left_raw.norm();
  if (!std::isfinite(left_norm) || left_norm < kMinLength) return std::nullopt;
  const Eigen::Vector3d left = left_raw / left_norm;
  Eigen::Matrix3d world_from_torso;
  world_from_torso.col(0) = left.cross(up);  // forward
  world_from_torso.col(1) = left;
  world_from_torso.col(2) = up;
  return world_from_torso;
}

bool EvaluationOptions::Check(std::string* why) const {
  if (!(std::isfinite(threshold_mm) && threshold_mm > 0)) {
    if (why) *why = fmt::format("evaluation threshold_mm {} must be positive", threshold_mm);
    return false;
  }
  return true;
}

std::string Evaluation::OneLine() const {
  const EvaluationSummary& s = summary;
  std::string line = fmt::format(
      "mpjpe {:.1f} mm (std {:.1f}), root-aligned {:.1f} mm, orientation {:.1f} deg, "
      "{}/{} frames > {:g} mm",
      s.mpjpe_mm, s.mpjpe_std_mm, s.root_aligned_mm, s.orientation_deg, s.frames_over_threshold,
      s.frames, s.threshold_mm);
  if (s.frames_excluded > 0) line += fmt::format(", {} excluded", s.frames_excluded);
  return line;
}

std::string SegmentLength::Name() const {
  return fmt::format("{}-{}", EvalJointName(from), EvalJointName(to));
}

std::vector<SegmentLength> CompareSegmentLengths(const GroundTruthJoints& truth,
                                                 const GroundTruthJoints& estimate,
                                                 std::string_view truth_name,
                                                 std::string_view estimate_name) {
  const std::array<int, kNumEvalJoints> t = FindEvalJoints(truth.joint_names, truth_name);
  const std::array<int, kNumEvalJoints> e = FindEvalJoints(estimate.joint_names, estimate_name);
  using J = EvalJoint;
  constexpr std::array<std::pair<J, J>, 11> kSegments = {{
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
  std::vector<SegmentLength> segments;
  for (const auto& [a, b] : kSegments) {
    SegmentLength segment;
    segment.from = a;
    segment.to = b;
    segment.truth_m = median_length(truth, t[static_cast<int>(a)], t[static_cast<int>(b)]);
    segment.estimate_m = median_length(estimate, e[static_cast<int>(a)], e[static_cast<int>(b)]);
    segments.push_back(segment);
  }
  return segments;
}

std::string Evaluation::Table() const {
  const EvaluationSummary& s = summary;
  std::string table = fmt::format("{:<14} {:>10}\n", "joint", "error [mm]");
  for (int j = 0; j < kNumEvalJoints; ++j)
    table += fmt::format("{:<14} {:>10.1f}\n", EvalJointNames()[j], s.per_joint_mm[j]);
  table += fmt::format("{:<14} {:>10.1f}  (std {:.1f}, median {:.1f}, max {:.1f} at frame {})\n",
                       "mean", s.mpjpe_mm, s.mpjpe_std_mm, s.median_mpjpe_mm,
                       s.max_frame_error_mm, s.max_error_frame);
  table += fmt::format("{:<14} {:>10.1f}  (std {:.1f})\n", "root-aligned", s.root_aligned_mm,
                       s.root_aligned_std_mm);
  table += fmt::format("{:<14} {:>10.1f}  deg (std {:.1f}, max {:.1f})\n", "orientation",
                       s.orientation_deg, s.orientation_std_deg, s.max_orientation_deg);
  table += fmt::format("frames {} evaluated, {} excluded, {} over {:g} mm ({:.1f}%)\n", s.frames,
                       s.frames_excluded, s.frames_over_threshold, s.threshold_mm,
                       100.0 * s.fraction_over_threshold);
  if (!segments.empty()) {
    // Names up to "l_shoulder-r_shoulder" (21 characters).
    table += fmt::format("{:<22} {:>10} {:>10} {:>8}\n", "segment", "result mm", "truth mm", "error");
    for (const SegmentLength& segment : segments)
      table += fmt::format("{:<22} {:>10.0f} {:>10.0f} {:>7.1f}%\n", segment.Name(),
                           segment.estimate_m * 1e3, segment.truth_m * 1e3,
                           100.0 * segment.ErrorFraction());
  }
  return table;
}

Evaluation EvaluateJoints(const GroundTruthJoints& truth, const GroundTruthJoints& estimate,
                          int first_frame, const EvaluationOptions& options,
                          std::string_view truth_name, std::string_view estimate_name) {
  if (std::string why; !options.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  const std::array<int, kNumEvalJoints> truth_index = FindEvalJoints(truth.joint_names, truth_name);
  const std::array<int, kNumEvalJoints> estimate_index =
      FindEvalJoints(estimate.joint_names, estimate_name);
  const int count = estimate.NumFrames();
  MARKERLESS_CHECK(count > 0, "{}: has no frame", estimate_name);
  if (first_frame < 0 || first_frame + count > truth.NumFrames()) {
    MARKERLESS_THROW(InvalidInputError,
                     "{} covers frames {}..{} but {} has frames 0..{}: the result and the capture "
                     "have different lengths",
                     estimate_name, first_frame, first_frame + count - 1, truth_name,
                     truth.NumFrames() - 1);
  }

  Evaluation evaluation;
  evaluation.frames.resize(count);
  for (int k = 0; k < count; ++k) {
    FrameEvaluation& out = evaluation.frames[k];
    out.frame = first_frame + k;
    const std::vector<Eigen::Vector3d>& e = estimate.positions[k];
    MARKERLESS_CHECK(e.size() == estimate.joint_names.size(),
                     "{}: frame {} has {} joints, {} names", estimate_name, out.frame, e.size(),
                     estimate.joint_names.size());
    for (int j = 0; j < kNumEvalJoints; ++j)
      MARKERLESS_CHECK(e[estimate_index[j]].allFinite(), "{}: frame {} joint {} is not finite",
                       estimate_name, out.frame, EvalJointNames()[j]);

    const std::vector<Eigen::Vector3d>& t = truth.positions[out.frame];
    out.excluded_reason = TruthFrameProblem(t, truth.joint_names.size(), truth_index);
    if (!out.excluded_reason.empty()) {
      out.evaluated = false;
      out.joint_mm.fill(kNaN);
      out.mpjpe_mm = out.root_aligned_mm = out.orientation_deg = kNaN;
      continue;
    }
    out.evaluated = true;
    auto E = [&](int j) -> const Eigen::Vector3d& { return e[estimate_index[j]]; };
    auto T = [&](int j) -> const Eigen::Vector3d& { return t[truth_index[j]]; };
    // d_j = 1000 |e_j - t_j|;  ra_j = 1000 |(e_j - e_p) - (t_j - t_p)|.
    double sum = 0, sum_aligned = 0;
    for (int j = 0; j < kNumEvalJoints; ++j) {
      out.joint_mm[j] = kMetresToMm * (E(j) - T(j)).norm();
      sum += out.joint_mm[j];
      sum_aligned += kMetresToMm * ((E(j) - E(kPelvis)) - (T(j) - T(kPelvis))).norm();
    }
    out.mpjpe_mm = sum / kNumEvalJoints;
    out.root_aligned_mm = sum_aligned / kNumEvalJoints;
    // theta = angle of R_t^T R_e (RotationAngleBetween: |Log(a^T b)|) [deg].
    const auto torso_e = TorsoFrame(E(kPelvis), E(kThorax), E(kLeftHip), E(kRightHip));
    const auto torso_t = TorsoFrame(T(kPelvis), T(kThorax), T(kLeftHip), T(kRightHip));
    out.orientation_deg = (torso_e && torso_t)
                              ? RotationAngleBetween(*torso_t, *torso_e) * 180.0 / std::numbers::pi
                              : kNaN;
  }
  SummariseEvaluation(&evaluation, options.threshold_mm);
  return evaluation;
}

void SummariseEvaluation(Evaluation* evaluation, double threshold_mm) {
  EvaluationSummary s;
  s.threshold_mm = threshold_mm;
  const std::vector<FrameEvaluation>& frames = evaluation->frames;
  std::vector<double> mpjpe, aligned, orientation;
  std::array<double, kNumEvalJoints> joint_sum{};
  for (const FrameEvaluation& f : frames) {
    if (!f.evaluated) {
      ++s.frames_excluded;
      mpjpe.push_back(kNaN);  // keep indices aligned with frames for the argmax
      aligned.push_back(kNaN);
      orientation.push_back(kNaN);
      continue;
    }
    ++s.frames;
    mpjpe.push_back(f.mpjpe_mm);
    aligned.push_back(f.root_aligned_mm);
    orientation.push_back(f.orientation_deg);
    if (!std::isfinite(f.orientation_deg)) ++s.orientation_undefined;
    if (f.mpjpe_mm > threshold_mm) ++s.frames_over_threshold;
    for (int j = 0; j < kNumEvalJoints; ++j) joint_sum[j] += f.joint_mm[j];
  }
  const Moments m = ComputeMoments(mpjpe);
  const Moments a = ComputeMoments(aligned);
  const Moments o = ComputeMoments(orientation);
  s.mpjpe_mm = m.mean;
  s.mpjpe_std_mm = m.stddev;
  s.max_frame_error_mm = m.max;
  s.max_error_frame = m.argmax >= 0 ? frames[m.argmax].frame : -1;
  s.root_aligned_mm = a.mean;
  s.root_aligned_std_mm = a.stddev;
  s.orientation_deg = o.mean;
  s.orientation_std_deg = o.stddev;
  s.max_orientation_deg = o.max;
  if (s.frames > 0) {
    s.fraction_over_threshold = static_cast<double>(s.frames_over_threshold) / s.frames;
    for (int j = 0; j < kNumEvalJoints; ++j) s.per_joint_mm[j] = joint_sum[j] / s.frames;
    // Median: middle value (mean of the two middle values for an even count).
    std::vector<double> sorted;
    for (double v : mpjpe)
      if (std::isfinite(v)) sorted.push_back(v);
    std::sort(sorted.begin(), sorted.end());
    const std::size_t n = sorted.size();
    s.median_mpjpe_mm = n % 2 == 1 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
  }
  evaluation->summary = s;
}

void WriteEvaluationSummary(const std::filesystem::path& path, const Evaluation& evaluation,
                            const std::vector<std::pair<std::string, std::string>>& inputs) {
  const EvaluationSummary& s = evaluation.summary;
  const bool any = s.frames > 0;
  Json root;
  root["format"] = "markerless-evaluation";
  root["format_version"] = 1;
  root["mpjpe_mm"] = any ? NumberOrNull(s.mpjpe_mm) : Json(nullptr);
  root["mpjpe_std_mm"] = any ? NumberOrNull(s.mpjpe_std_mm) : Json(nullptr);
  root["median_mpjpe_mm"] = any ? NumberOrNull(s.median_mpjpe_mm) : Json(nullptr);
  root["mpjpe_root_aligned_mm"] = any ? NumberOrNull(s.root_aligned_mm) : Json(nullptr);
  root["mpjpe_root_aligned_std_mm"] = any ? NumberOrNull(s.root_aligned_std_mm) : Json(nullptr);
  const bool any_orientation = s.frames > s.orientation_undefined;
  root["orientation_error_deg"] = any_orientation ? NumberOrNull(s.orientation_deg) : Json(nullptr);
  root["orientation_error_std_deg"] =
      any_orientation ? NumberOrNull(s.orientation_std_deg) : Json(nullptr);
  root["max_orientation_error_deg"] =
      any_orientation ? NumberOrNull(s.max_orientation_deg) : Json(nullptr);
  root["orientation_undefined_frames"] = s.orientation_undefined;
  root["frames"] = s.frames;
  root["frames_excluded"] = s.frames_excluded;
  // frames_over_100mm is always over 100 mm (the name says so); the chosen threshold has its own
  // keys.
  int over_100mm = 0;
  for (const FrameEvaluation& f : evaluation.frames)
    if (f.evaluated && f.mpjpe_mm > 100.0) ++over_100mm;
  root["frames_over_100mm"] = over_100mm;
  root["fraction_over_100mm"] = s.frames > 0 ? static_cast<double>(over_100mm) / s.frames : 0.0;
  root["threshold_mm"] = s.threshold_mm;
  root["frames_over_threshold"] = s.frames_over_threshold;
  root["fraction_over_threshold"] = s.fraction_over_threshold;
  root["max_frame_error_mm"] = any ? NumberOrNull(s.max_frame_error_mm) : Json(nullptr);
  root["max_error_frame"] = any ? Json(s.max_error_frame) : Json(nullptr);
  root["first_frame"] = evaluation.frames.empty() ? Json(nullptr) : Json(evaluation.frames.front().frame);
  root["last_frame"] = evaluation.frames.empty() ? Json(nullptr) : Json(evaluation.frames.back().frame);
  Json per_joint = Json::object();
  for (int j = 0; j < kNumEvalJoints; ++j)
    per_joint[EvalJointNames()[j]] = any ? NumberOrNull(s.per_joint_mm[j]) : Json(nullptr);
  root["per_joint_mm"] = per_joint;
  Json excluded = Json::array();
  for (const FrameEvaluation& f : evaluation.frames)
    if (!f.evaluated) excluded.push_back(Json{{"frame", f.frame}, {"reason", f.excluded_reason}});
  root["excluded"] = excluded;
  Json segments = Json::array();
  double max_segment_error = -1;
  for (const SegmentLength& segment : evaluation.segments) {
    const double error = segment.ErrorFraction();
    segments.push_back(Json{{"segment", segment.Name()},
                            {"result_mm", NumberOrNull(segment.estimate_m * 1e3)},
                            {"truth_mm", NumberOrNull(segment.truth_m * 1e3)},
                            {"error_mm", NumberOrNull((segment.estimate_m - segment.truth_m) * 1e3)},
                            {"error_percent", NumberOrNull(100.0 * error)}});
    if (std::isfinite(error)) max_segment_error = std::max(max_segment_error, std::abs(error));
  }
  root["segment_lengths"] = segments;
  root["max_segment_error_percent"] =
      max_segment_error >= 0 ? Json(100.0 * max_segment_error) : Json(nullptr);
  Json input_json = Json::object();
  for (const auto& [key, value] : inputs) input_json[key] = value;
  root["inputs"] = input_json;
  const std::string text = root.dump(2) + "\n";
  WriteFileAtomically(path, [&](std::ostream& out) { out << text; });
}

void WriteEvaluationCsv(const std::filesystem::path& path, const Evaluation& evaluation) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "frame,evaluated,mpjpe_mm,root_aligned_mm,orientation_deg";
    for (const std::string& name : EvalJointNames()) out << ',' << name << "_mm";
    out << '\n';
    for (const FrameEvaluation& f : evaluation.frames) {
      out << f.frame << ',' << (f.evaluated ? 1 : 0) << ',' << CsvNumber(f.mpjpe_mm) << ','
          << CsvNumber(f.root_aligned_mm) << ',' << CsvNumber(f.orientation_deg);
      for (double d : f.joint_mm) out << ',' << CsvNumber(d);
      out << '\n';
    }
  });
}

}  // namespace markerless
