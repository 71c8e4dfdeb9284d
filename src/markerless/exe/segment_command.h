// `markerless segment`: foreground masks of every frame and camera of a capture
// (segment/capture_segmenter.h), written into the capture or another folder, optionally evaluated
// against the capture's ground-truth masks. RunSegment (segment_command.cc) maps flags onto
// SegmentCommandOptions; RunSegmentImpl does the work and is what tests call.
//
// Output: masks/<camera>/NNNNNN.png (0 / 255, 8-bit gray) inside the capture, with capture.json's
// "masks" entry set to them (the folder is staged and renamed, then the manifest is rewritten
// atomically, so a failure leaves the previous masks and manifest); or, with --out DIR,
// DIR/<camera>/NNNNNN.png (staged, renamed at the end) and the capture left untouched.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "markerless/segment/capture_segmenter.h"
#include "markerless/segment/mask_metrics.h"

namespace markerless {

struct SegmentCommandOptions {
  std::filesystem::path capture;   // the capture folder
  std::filesystem::path out;       // empty: into the capture; else this folder (DIR/<camera>/...)
  bool overwrite = false;          // replace an existing --out folder (masks in the capture always are)
  bool eval = false;               // compare with ground_truth/masks (the capture must have them)
  std::string colour_mode = "auto";  // auto | colour | gray
  CaptureSegmenterOptions segmenter;
};

struct SegmentCommandResult {
  CaptureSegmentSummary summary;
  std::filesystem::path masks_dir;     // where the masks are (DIR or CAPTURE/masks)
  std::vector<MaskMetrics> camera_metrics;  // per camera, with eval
  MaskMetrics overall;                 // all cameras, with eval
  // The eval table: one row per camera and one overall (precision, recall, F1, IoU); "" without eval.
  std::string EvalTable() const;
};

// Opens the capture, learns, segments every frame and writes the masks (see the file comment).
// InvalidInputError for bad options, a capture without background frames (or too few for its
// periods), --eval on a capture without ground-truth masks, an existing --out without overwrite.
SegmentCommandResult RunSegmentImpl(const SegmentCommandOptions& options,
                                    const std::function<void(int done, int total)>& progress = {});

}  // namespace markerless
