// The segmentation pipeline (`markerless segment`, the demo, the experiment): foreground masks of
// every frame and camera of a capture (segment/capture_segmenter.h), written into the capture or
// another folder, optionally evaluated against the capture's ground-truth masks.
//
// Output: masks/<camera>/NNNNNN.png (0 / 255, 8-bit gray) inside the capture, with capture.json's
// "masks" entry set to them (the folder is staged and renamed, then the manifest is rewritten
// atomically, so a failure leaves the previous masks and manifest); or, with --out DIR,
// DIR/<camera>/NNNNNN.png (staged, renamed at the end) and the capture left untouched. Existing
// masks (the capture's, or DIR) are replaced only with overwrite.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "markerless/segment/capture_segmenter.h"
#include "markerless/segment/mask_metrics.h"

namespace markerless {

struct SegmentPipelineOptions {
  std::filesystem::path capture;   // the capture folder
  std::filesystem::path out;       // empty: into the capture; else this folder (DIR/<camera>/...)
  bool overwrite = false;          // replace existing masks (the capture's, or the --out folder)
  bool eval = false;               // compare with ground_truth/masks (the capture must have them)
  std::string colour_mode = "auto";  // auto | colour | gray
  CaptureSegmenterOptions segmenter;  // model, threshold, clean-up, threads

  // False (with the reason in *why) for an empty capture, an unknown colour mode or bad
  // segmenter options.
  bool Check(std::string* why = nullptr) const;
};

struct SegmentPipelineSummary {
  CaptureSegmentSummary summary;
  std::filesystem::path masks_dir;     // where the masks are (DIR or CAPTURE/masks)
  std::vector<MaskMetrics> camera_metrics;  // per camera, with eval
  MaskMetrics overall;                 // all cameras, with eval
  // The eval table: one row per camera and one overall (precision, recall, F1, IoU); "" without eval.
  std::string EvalTable() const;
  // One line: the segmenter's summary and where the masks are.
  std::string ToString() const;
};

// Opens the capture, learns, segments every frame and writes the masks (see the file comment).
// InvalidInputError for bad options, a capture without background frames (or too few for its
// periods), --eval on a capture without ground-truth masks, existing masks without overwrite.
SegmentPipelineSummary RunSegmentPipeline(
    const SegmentPipelineOptions& options,
    const std::function<void(int done, int total)>& progress = {});

}  // namespace markerless
