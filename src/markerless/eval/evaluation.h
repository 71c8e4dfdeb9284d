// Joint-position and body-orientation errors of a tracked motion against ground truth, over the 15
// HumanEva evaluation joints (body/joint_map.h EvalJointName), and the files `markerless eval`
// writes (summary.json, per_frame.csv).
//
// Units: joint positions arrive in metres (io/capture.h GroundTruthJoints, world frame); every
// error here is in millimetres [mm] and every angle in degrees [deg]. Frame indices are capture
// frame indices (0-based). Joints are matched BY NAME in both joint lists, never by position.
//
// Per frame f (with truth t_j and estimate e_j, j over the 15 evaluation joints, p = pelvis):
//   joint error      d_j        = 1000 |e_j - t_j|
//   position error   mpjpe(f)   = (1/15) sum_j d_j
//   root-aligned     ra(f)      = (1/15) sum_j 1000 |(e_j - e_p) - (t_j - t_p)|   (pelvis term 0)
//   orientation      theta(f)   = angle of R_t^T R_e [deg], R = TorsoFrame(...) of each pose
// Overall: means over the evaluated frames, per-frame standard deviations (population, 1/n),
// per-joint means, the worst frame, and the count of frames with mpjpe(f) > threshold (100 mm).
// A frame whose ground truth is missing or invalid (wrong joint count, a non-finite evaluation
// joint) is excluded: counted in frames_excluded, in no mean. A frame whose torso frame is
// degenerate in either pose (e.g. thorax on the pelvis) keeps its position errors but has no
// orientation error (NaN; counted in orientation_undefined, not in the orientation mean).
#pragma once

#include <Eigen/Core>

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "markerless/body/joint_map.h"
#include "markerless/io/capture.h"

namespace markerless {

// The 15 evaluation joint names in EvalJoint order ("pelvis", "thorax", "head", ...).
const std::array<std::string, kNumEvalJoints>& EvalJointNames();

// Index in `names` of each evaluation joint (EvalJoint order). InvalidInputError naming `what`
// (e.g. the file) and every missing name, and listing the names found.
std::array<int, kNumEvalJoints> FindEvalJoints(const std::vector<std::string>& names,
                                               std::string_view what);

// The torso frame world_from_torso of a pose, columns (forward, left, up), right-handed:
//   up      = normalise(thorax - pelvis)
//   left    = normalise(h - (h . up) up),  h = l_hip - r_hip   (Gram-Schmidt against up)
//   forward = left x up
// nullopt when |thorax - pelvis| or the orthogonalised |h| is below 1e-9 m (or not finite).
std::optional<Eigen::Matrix3d> TorsoFrame(const Eigen::Vector3d& pelvis,
                                          const Eigen::Vector3d& thorax,
                                          const Eigen::Vector3d& l_hip,
                                          const Eigen::Vector3d& r_hip);

struct EvaluationOptions {
  double threshold_mm = 100.0;  // a frame "fails" when its mpjpe exceeds this [mm], > 0
  bool Check(std::string* why = nullptr) const;
};

struct FrameEvaluation {
  int frame = 0;                 // capture frame index
  bool evaluated = false;        // false: ground truth missing / invalid, frame excluded
  std::string excluded_reason;   // why, when !evaluated
  std::array<double, kNumEvalJoints> joint_mm{};  // d_j [mm] (EvalJoint order); NaN if excluded
  double mpjpe_mm = 0;           // NaN if excluded
  double root_aligned_mm = 0;    // NaN if excluded
  double orientation_deg = 0;    // NaN if excluded or a torso frame is degenerate
};

struct EvaluationSummary {
  int frames = 0;                 // evaluated frames
  int frames_excluded = 0;        // frames without valid ground truth
  int frames_over_threshold = 0;  // evaluated frames with mpjpe > threshold_mm
  double threshold_mm = 100.0;
  double fraction_over_threshold = 0;  // frames_over_threshold / frames (0 when no frame)
  double mpjpe_mm = 0;            // mean of mpjpe(f) [mm]
  double mpjpe_std_mm = 0;        // population std of mpjpe(f)
  double median_mpjpe_mm = 0;
  double root_aligned_mm = 0;     // mean of ra(f)
  double root_aligned_std_mm = 0;
  double orientation_deg = 0;     // mean of theta(f) over frames where it is defined
  double orientation_std_deg = 0;
  double max_orientation_deg = 0;
  int orientation_undefined = 0;  // evaluated frames with a degenerate torso frame
  double max_frame_error_mm = 0;  // max over frames of mpjpe(f)
  int max_error_frame = -1;       // its capture frame index (-1 when no frame)
  std::array<double, kNumEvalJoints> per_joint_mm{};  // mean of d_j per joint [mm]
};

// One of the 11 limb and torso segments between evaluation joints (pelvis-thorax, the hip and
// shoulder widths, and each upper / lower leg and arm): its median length over the frames in
// the estimate and in the truth [m] (a rigid skeleton keeps it constant). Their difference is
// the bone-length error of a body whose proportions were estimated (fit-body), not tracking error.
struct SegmentLength {
  EvalJoint from = EvalJoint::kPelvis, to = EvalJoint::kThorax;
  double estimate_m = 0, truth_m = 0;   // NaN where a side has no finite frame
  std::string Name() const;             // e.g. "l_hip-l_knee"
  double ErrorFraction() const { return (estimate_m - truth_m) / truth_m; }  // signed
};

// The segment lengths of an estimate against the truth (see SegmentLength). InvalidInputError as
// FindEvalJoints.
std::vector<SegmentLength> CompareSegmentLengths(const GroundTruthJoints& truth,
                                                 const GroundTruthJoints& estimate,
                                                 std::string_view truth_name = "ground truth",
                                                 std::string_view estimate_name = "estimate");

struct Evaluation {
  std::vector<FrameEvaluation> frames;  // one per estimate frame, in order
  EvaluationSummary summary;
  std::vector<SegmentLength> segments;  // CompareSegmentLengths over the evaluated files
  // "mpjpe 42.1 mm (std 3.2), root-aligned 30.2 mm, orientation 4.1 deg, 0/50 frames > 100 mm"
  std::string OneLine() const;
  // A per-joint table (joint, mean mm) followed by the overall figures, for the terminal.
  std::string Table() const;
};

// Evaluates estimate frame k against truth frame first_frame + k (k < estimate.NumFrames()).
// InvalidInputError, naming truth_name / estimate_name, for bad options, an evaluation joint
// missing from either name list, estimate frames outside [0, truth.NumFrames()), an estimate
// frame with the wrong joint count or a non-finite evaluation joint (a tracker bug, not missing
// truth), or no estimate frame. A truth frame that is invalid is excluded, not an error.
Evaluation EvaluateJoints(const GroundTruthJoints& truth, const GroundTruthJoints& estimate,
                          int first_frame, const EvaluationOptions& options = {},
                          std::string_view truth_name = "ground truth",
                          std::string_view estimate_name = "estimate");

// Recomputes evaluation->summary from evaluation->frames (what EvaluateJoints does last).
void SummariseEvaluation(Evaluation* evaluation, double threshold_mm);

// summary.json:
//   {"format": "markerless-evaluation", "format_version": 1, "mpjpe_mm", "mpjpe_std_mm",
//    "median_mpjpe_mm", "mpjpe_root_aligned_mm", "mpjpe_root_aligned_std_mm",
//    "orientation_error_deg", "orientation_error_std_deg", "max_orientation_error_deg",
//    "orientation_undefined_frames", "frames", "frames_excluded", "frames_over_100mm" (always
//    100 mm), "fraction_over_100mm", "threshold_mm", "frames_over_threshold",
//    "fraction_over_threshold", "max_frame_error_mm",
//    "max_error_frame", "first_frame", "last_frame", "per_joint_mm": {name: mm},
//    "excluded": [{"frame", "reason"}], "segment_lengths": [{"segment", "result_mm", "truth_mm",
//    "error_mm", "error_percent"}], "max_segment_error_percent" (|error|, null without segments),
//    "inputs": {key: value, ...}}
// NaN / undefined values are written as null. `inputs` (e.g. capture, result paths) is copied
// verbatim. Atomic.
void WriteEvaluationSummary(const std::filesystem::path& path, const Evaluation& evaluation,
                            const std::vector<std::pair<std::string, std::string>>& inputs = {});

// per_frame.csv: header "frame,evaluated,mpjpe_mm,root_aligned_mm,orientation_deg,<joint>_mm..."
// (15 joint columns, EvalJoint order), one row per frame; an excluded frame has evaluated 0 and
// empty error fields, an undefined orientation an empty field. Atomic.
void WriteEvaluationCsv(const std::filesystem::path& path, const Evaluation& evaluation);

}  // namespace markerless
