// Quality of a foreground mask against a ground-truth mask, accumulated over frames.
//
// A predicted pixel is foreground when its value is 255 (as MaskCleaner and BackgroundModel
// write it; a shadow mark or any other value is background); a ground-truth pixel is foreground
// when its value is >= 128 (ground-truth masks are 0 / 255). With the pixel counts
//   TP = predicted and true, FP = predicted not true, FN = true not predicted, TN = neither,
//   precision = TP / (TP + FP), recall = TP / (TP + FN),
//   F1 = 2 TP / (2 TP + FP + FN) (harmonic mean of precision and recall), IoU = TP / (TP + FP + FN).
// Counts are summed over frames (pixel-weighted, not a mean of per-frame ratios). Conventions
// for empty denominators: precision = 1 when nothing is predicted, recall = 1 when nothing is
// true, F1 = IoU = 1 when both masks are empty everywhere (nothing to find, nothing found).
#pragma once

#include <cstdint>
#include <string>

#include "markerless/image/image.h"

namespace markerless {

struct MaskMetrics {
  std::int64_t true_positives = 0;
  std::int64_t false_positives = 0;
  std::int64_t false_negatives = 0;
  std::int64_t true_negatives = 0;
  int frames = 0;

  // Adds one frame. InvalidInputError when the sizes differ or an image is inconsistent;
  // `what` (e.g. "camera cam2 frame 17") names the pair in the message.
  void Add(const GrayImage& predicted, const GrayImage& truth, const std::string& what = "");
  void Merge(const MaskMetrics& other);

  std::int64_t Pixels() const {
    return true_positives + false_positives + false_negatives + true_negatives;
  }
  double Precision() const;
  double Recall() const;
  double F1() const;
  double Iou() const;
  // "P=0.981 R=0.962 F1=0.971 IoU=0.944".
  std::string ToString() const;
};

// The metrics of one frame pair.
MaskMetrics CompareMasks(const GrayImage& predicted, const GrayImage& truth,
                         const std::string& what = "");

}  // namespace markerless
