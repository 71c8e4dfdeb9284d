// `markerless eval CAPTURE RESULT [--out DIR]`: joint-position and body-orientation errors of a
// tracking result (track/tracking_result.h) against the capture's ground-truth joints
// (io/capture.h), over the 15 HumanEva joints (eval/evaluation.h has the definitions).
// RunEval (eval_command.cc) maps flags onto EvalCommandOptions; RunEvalImpl does the work and is
// what tests call.
//
// Reads RESULT/result.json (first_frame, frame_count, frame_rate_hz, joints file) and
// RESULT/joints.json (frame k = capture frame first_frame + k). Writes, each file atomically, into
// DIR (default RESULT/eval, created when missing, files replaced):
//   summary.json           overall figures (eval/evaluation.h WriteEvaluationSummary)
//   per_frame.csv          per-frame and per-joint errors (WriteEvaluationCsv)
//   error_position.png     mpjpe and root-aligned error against frame (gnuplot; eval/plots.h)
//   error_orientation.png  torso orientation error against frame
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "markerless/eval/evaluation.h"
#include "markerless/eval/plots.h"
#include "markerless/track/tracking_result.h"

namespace markerless {

struct EvalCommandOptions {
  std::filesystem::path capture;  // the capture folder (must have ground-truth joints)
  std::filesystem::path result;   // the tracking result folder (result.json, joints.json)
  std::filesystem::path out;      // empty: RESULT/eval
  bool plots = true;              // write the two PNG plots (needs gnuplot)
  EvaluationOptions evaluation;   // threshold for "frames over 100 mm"
  PlotOptions plot;               // size, gnuplot program, terminal
};

struct EvalCommandResult {
  TrackingResultInfo info;         // result.json
  Evaluation evaluation;
  std::filesystem::path out_dir;   // where the files went
  std::vector<std::filesystem::path> files;  // summary.json, per_frame.csv[, the two PNGs]
};

// See the file comment. InvalidInputError naming the files for: a capture without ground-truth
// joints; no tracked frame; result frames outside the capture's frames (different lengths); a
// result frame rate different from the capture's; a joints file whose frame count differs from
// result.json's frame_count; joint names that do not include the 15 evaluation joints (in either
// file). IoError / ParseError from reading the inputs; IoError when gnuplot is missing or fails
// (summary.json and per_frame.csv are written before the plots).
EvalCommandResult RunEvalImpl(const EvalCommandOptions& options);

}  // namespace markerless
