// The evaluation pipeline (`markerless eval CAPTURE RESULT`, the demo, the experiment):
// joint-position and body-orientation errors of a tracking result (io/tracking_result.h) against
// the capture's ground-truth joints (io/capture.h), over the 15 HumanEva joints
// (eval/evaluation.h has the definitions).
//
// Reads RESULT/result.json (first_frame, frame_count, frame_rate_hz, joints file) and
// RESULT/joints.json (frame k = capture frame first_frame + k). Writes into DIR (default
// RESULT/eval; staged in DIR.partial and renamed at the end; an existing DIR is replaced only
// with overwrite):
//   summary.json           overall figures and the bone-length error of each limb and torso
//                          segment (eval/evaluation.h WriteEvaluationSummary, SegmentLength)
//   per_frame.csv          per-frame and per-joint errors (WriteEvaluationCsv)
//   error_position.png     mpjpe and root-aligned error against frame (gnuplot; eval/plots.h)
//   error_orientation.png  torso orientation error against frame
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "markerless/eval/evaluation.h"
#include "markerless/eval/plots.h"
#include "markerless/io/tracking_result.h"

namespace markerless {

struct EvalPipelineOptions {
  std::filesystem::path capture;  // the capture folder (must have ground-truth joints)
  std::filesystem::path result;   // the tracking result folder (result.json, joints.json)
  std::filesystem::path out;      // empty: RESULT/eval
  bool overwrite = false;         // replace an existing output folder
  bool plots = true;              // write the two PNG plots (needs gnuplot)
  EvaluationOptions evaluation;   // threshold for "frames over 100 mm"
  PlotOptions plot;               // size, gnuplot program, terminal

  // False (with the reason in *why) for an empty capture or result, bad evaluation options, or
  // bad plot options when plots are on.
  bool Check(std::string* why = nullptr) const;
};

struct EvalPipelineSummary {
  TrackingResultInfo info;         // result.json
  Evaluation evaluation;
  std::filesystem::path out_dir;   // where the files went
  std::vector<std::filesystem::path> files;  // summary.json, per_frame.csv[, the two PNGs]
};

// See the file comment. InvalidInputError naming the files for: a capture without ground-truth
// joints; no tracked frame; result frames outside the capture's frames (different lengths); a
// result frame rate different from the capture's; a joints file whose frame count differs from
// result.json's frame_count; joint names that do not include the 15 evaluation joints (in either
// file); a result of another person (half of the 11 segments off by more than 25 %, e.g. a body
// of another size; a fitted body's differences are reported per segment instead); an existing
// output folder without overwrite. IoError / ParseError from reading the
// inputs; IoError when gnuplot is missing or fails (nothing is then written).
EvalPipelineSummary RunEvalPipeline(const EvalPipelineOptions& options);

}  // namespace markerless
