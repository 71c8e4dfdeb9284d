#include "markerless/segment/mask_metrics.h"

#include <fmt/format.h>

#include "markerless/util/error.h"

namespace markerless {

void MaskMetrics::Add(const GrayImage& predicted, const GrayImage& truth, const std::string& what) {
  const std::string prefix = what.empty() ? std::string() : what + ": ";
  MARKERLESS_CHECK(predicted.IsConsistent() && truth.IsConsistent(),
                   "{}inconsistent mask image (data size does not match width x height)", prefix);
  MARKERLESS_CHECK(predicted.width == truth.width && predicted.height == truth.height,
                   "{}mask is {}x{} but the ground truth is {}x{}", prefix, predicted.width,
                   predicted.height, truth.width, truth.height);
  std::int64_t tp = 0, fp = 0, fn = 0;
  const std::size_t n = predicted.data.size();
  const std::uint8_t* p = predicted.data.data();
  const std::uint8_t* t = truth.data.data();
  for (std::size_t i = 0; i < n; ++i) {
    const int m = p[i] == 255, g = t[i] >= 128;
    tp += m & g;
    fp += m & (g ^ 1);
    fn += (m ^ 1) & g;
  }
  true_positives += tp;
  false_positives += fp;
  false_negatives += fn;
  true_negatives += static_cast<std::int64_t>(n) - tp - fp - fn;
  ++frames;
}

void MaskMetrics::Merge(const MaskMetrics& other) {
  true_positives += other.true_positives;
  false_positives += other.false_positives;
  false_negatives += other.false_negatives;
  true_negatives += other.true_negatives;
  frames += other.frames;
}

double MaskMetrics::Precision() const {
  const std::int64_t predicted = true_positives + false_positives;
  return predicted == 0 ? 1.0 : double(true_positives) / double(predicted);
}

double MaskMetrics::Recall() const {
  const std::int64_t truth = true_positives + false_negatives;
  return truth == 0 ? 1.0 : double(true_positives) / double(truth);
}

double MaskMetrics::F1() const {
  const std::int64_t denominator = 2 * true_positives + false_positives + false_negatives;
  return denominator == 0 ? 1.0 : 2.0 * double(true_positives) / double(denominator);
}

double MaskMetrics::Iou() const {
  const std::int64_t denominator = true_positives + false_positives + false_negatives;
  return denominator == 0 ? 1.0 : double(true_positives) / double(denominator);
}

std::string MaskMetrics::ToString() const {
  return fmt::format("P={:.3f} R={:.3f} F1={:.3f} IoU={:.3f}", Precision(), Recall(), F1(), Iou());
}

MaskMetrics CompareMasks(const GrayImage& predicted, const GrayImage& truth, const std::string& what) {
  MaskMetrics metrics;
  metrics.Add(predicted, truth, what);
  return metrics;
}

}  // namespace markerless
