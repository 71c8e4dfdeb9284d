#include "markerless/segment/mask_cleanup.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "markerless/util/error.h"

namespace markerless {

bool MaskCleanupOptions::Check(std::string* why) const {
  auto fail = [&](std::string message) {
    if (why != nullptr) *why = std::move(message);
    return false;
  };
  if (opening_radius < 0 || closing_radius < 0)
    return fail(fmt::format("opening_radius {} and closing_radius {} must be >= 0", opening_radius,
                            closing_radius));
  auto fraction = [](double v) { return v >= 0 && v <= 1; };
  if (!fraction(min_blob_area_fraction))
    return fail(fmt::format("min_blob_area_fraction {} must be in [0, 1]", min_blob_area_fraction));
  if (!fraction(keep_fraction_of_largest))
    return fail(fmt::format("keep_fraction_of_largest {} must be in [0, 1]", keep_fraction_of_largest));
  if (!fraction(max_hole_area_fraction))
    return fail(fmt::format("max_hole_area_fraction {} must be in [0, 1]", max_hole_area_fraction));
  if (!(all_foreground_fraction > 0 && all_foreground_fraction <= 1))
    return fail(fmt::format("all_foreground_fraction {} must be in (0, 1]", all_foreground_fraction));
  return true;
}

std::optional<std::string> MaskCleanupStats::Warning(std::string_view camera, int frame) const {
  if (empty) {
    return fmt::format("camera '{}' frame {}: the segmentation mask is empty after clean-up "
                       "({} foreground pixels before)",
                       camera, frame, input_foreground);
  }
  if (all_foreground) {
    return fmt::format("camera '{}' frame {}: the segmentation mask is {:.1f}% foreground; the "
                       "background model does not fit this frame (lighting change, moved camera?)",
                       camera, frame, 100.0 * ForegroundFraction());
  }
  return std::nullopt;
}

struct MaskCleaner::Scratch {
  cv::Mat open_kernel, close_kernel;
  cv::Mat binary, labels;
  std::vector<int> area;           // per label
  std::vector<std::uint8_t> keep;  // per label
};


namespace {
// (*area)[l] = number of pixels with label l, for l in [0, count).
void CountAreas(const cv::Mat& labels, int count, std::vector<int>* area) {
  area->assign(count, 0);
  for (int y = 0; y < labels.rows; ++y) {
    const int* label = labels.ptr<int>(y);
    for (int x = 0; x < labels.cols; ++x) ++(*area)[label[x]];
  }
}

cv::Mat Disc(int radius) {
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
}
}  // namespace

MaskCleaner::MaskCleaner(MaskCleanupOptions options)
    : options_(options), scratch_(std::make_unique<Scratch>()) {
  std::string why;
  if (!options_.Check(&why)) MARKERLESS_THROW(InvalidInputError, "mask clean-up: {}", why);
  if (options_.opening_radius > 0) scratch_->open_kernel = Disc(options_.opening_radius);
  if (options_.closing_radius > 0) scratch_->close_kernel = Disc(options_.closing_radius);
}

MaskCleaner::~MaskCleaner() = default;
MaskCleaner::MaskCleaner(MaskCleaner&&) noexcept = default;
MaskCleaner& MaskCleaner::operator=(MaskCleaner&&) noexcept = default;

void MaskCleaner::CleanBox(int x0, int y0, int w, int h, MaskCleanupStats* stats) {
  Scratch& s = *scratch_;
  const cv::Rect roi(x0, y0, w, h);
  cv::Mat binary = s.binary(roi);
  if (options_.closing_radius > 0) cv::morphologyEx(binary, binary, cv::MORPH_CLOSE, s.close_kernel);
  s.labels.create(s.binary.rows, s.binary.cols, CV_32S);  // full size once: no reallocation
  cv::Mat label_image = s.labels(roi);
  const int width = roi.width, height = roi.height;
  // Blobs: 8-connected; label 0 is the background. (Areas are counted here: OpenCV's
  // connectedComponentsWithStats is several times slower than the labelling itself.)
  const int labels = cv::connectedComponents(binary, label_image, 8, CV_32S);
  CountAreas(label_image, labels, &s.area);
  stats->blobs_found = labels - 1;
  const double image_area = static_cast<double>(stats->pixels);
  int largest = 0;
  for (int l = 1; l < labels; ++l) largest = std::max(largest, s.area[l]);
  s.keep.assign(labels, 0);
  for (int l = 1; l < labels; ++l) {
    const int area = s.area[l];
    const bool big_enough = area >= options_.min_blob_area_fraction * image_area;
    const bool near_largest = area == largest || area >= options_.keep_fraction_of_largest * largest;
    s.keep[l] = big_enough && near_largest;
    stats->blobs_kept += s.keep[l];
  }
  stats->blobs_removed = stats->blobs_found - stats->blobs_kept;
  for (int y = 0; y < height; ++y) {
    const int* label = label_image.ptr<int>(y);
    std::uint8_t* out = binary.ptr<std::uint8_t>(y);
    for (int x = 0; x < width; ++x) out[x] = s.keep[label[x]] ? 255 : 0;
  }

  if (options_.fill_holes && stats->blobs_kept > 0) {
    // Holes: 4-connected background regions (the complement of 8-connected blobs) that do not
    // touch the box border (= the image border or the outside). Label 0 = the foreground.
    cv::bitwise_not(binary, binary);
    const int regions = cv::connectedComponents(binary, label_image, 4, CV_32S);
    CountAreas(label_image, regions, &s.area);
    s.keep.assign(regions, 1);  // here: 1 = fill
    s.keep[0] = 1;
    for (int x = 0; x < width; ++x) {
      s.keep[label_image.ptr<int>(0)[x]] = 0;
      s.keep[label_image.ptr<int>(height - 1)[x]] = 0;
    }
    for (int y = 0; y < height; ++y) {
      s.keep[label_image.ptr<int>(y)[0]] = 0;
      s.keep[label_image.ptr<int>(y)[width - 1]] = 0;
    }
    const double max_hole = options_.max_hole_area_fraction * image_area;
    for (int l = 1; l < regions; ++l) {
      s.keep[l] = s.keep[l] && s.area[l] <= max_hole;
      stats->holes_filled += s.keep[l];
    }
    s.keep[0] = 1;
    for (int y = 0; y < height; ++y) {
      const int* label = label_image.ptr<int>(y);
      std::uint8_t* out = binary.ptr<std::uint8_t>(y);
      for (int x = 0; x < width; ++x) out[x] = s.keep[label[x]] ? 255 : 0;
    }
  }
}

MaskCleanupStats MaskCleaner::Clean(GrayImage* mask) {
  MARKERLESS_CHECK(mask != nullptr && mask->IsConsistent(), "mask clean-up: inconsistent mask");
  MaskCleanupStats stats;
  stats.pixels = static_cast<std::int64_t>(mask->NumPixels());
  if (mask->empty()) {
    stats.empty = true;
    return stats;
  }
  Scratch& s = *scratch_;
  cv::Mat image(mask->height, mask->width, CV_8UC1, mask->data.data());
  for (std::uint8_t v : mask->data) stats.input_foreground += v == 255;
  cv::compare(image, 255, s.binary, cv::CMP_EQ);  // 255 where foreground, else 0
  // Default border: neutral for erosion and dilation, so blobs touching the edge keep their size.
  if (options_.opening_radius > 0) cv::morphologyEx(s.binary, s.binary, cv::MORPH_OPEN, s.open_kernel);
  // Everything after the opening happens in the bounding box of what is left, grown by the
  // closing radius + 1: outside it the mask is 0 and stays 0, and its outer ring stays
  // background, so a region touching the box border is connected to the outside (not a hole).
  const int width = mask->width, height = mask->height;
  const cv::Rect box = cv::boundingRect(s.binary);
  if (box.area() > 0) {
    const int margin = options_.closing_radius + 1;
    const cv::Rect roi = (box + cv::Size(2 * margin, 2 * margin) - cv::Point(margin, margin)) &
                         cv::Rect(0, 0, width, height);
    CleanBox(roi.x, roi.y, roi.width, roi.height, &stats);
  }

  for (int y = 0; y < mask->height; ++y) {
    const std::uint8_t* in = s.binary.ptr<std::uint8_t>(y);
    std::uint8_t* out = mask->data.data() + static_cast<std::size_t>(y) * mask->width;
    for (int x = 0; x < mask->width; ++x) {
      const bool was = out[x] == 255, now = in[x] == 255;
      stats.pixels_removed += was && !now;
      stats.pixels_added += !was && now;
      stats.output_foreground += now;
      out[x] = in[x];
    }
  }
  stats.empty = stats.output_foreground == 0;
  stats.all_foreground =
      stats.output_foreground > options_.all_foreground_fraction * static_cast<double>(stats.pixels);
  return stats;
}

MaskCleanupStats CleanMask(GrayImage* mask, const MaskCleanupOptions& options) {
  return MaskCleaner(options).Clean(mask);
}

}  // namespace markerless
