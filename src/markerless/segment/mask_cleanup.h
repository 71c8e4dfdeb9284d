// Clean-up of raw foreground masks (GrayImage, 255 = foreground; every other value, including a
// shadow mark, is background). The output is 0 / 255.
//
// Steps, in order (radii in pixels, areas as fractions of the image area W * H):
//   1. opening with a disc of opening_radius (removes specks and lines thinner than 2r + 1);
//   2. closing with a disc of closing_radius (bridges small gaps, e.g. a torn sleeve);
//   3. 8-connected components: blobs smaller than min_blob_area_fraction are removed; of the rest
//      the largest is kept, and every other blob whose area is >= keep_fraction_of_largest of the
//      largest (a detached arm, a second person);
//   4. hole filling: 4-connected background regions that do not touch the image border and whose
//      area is <= max_hole_area_fraction are set (a shirt the colour of the wall); larger enclosed
//      regions (the gap between an arm on the hip and the body) stay background.
// Empty and nearly all-foreground results are flagged in the stats, so the caller can warn naming
// camera and frame (MaskCleanupStats::Warning) instead of passing a useless mask on silently.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "markerless/image/image.h"

namespace markerless {

struct MaskCleanupOptions {
  int opening_radius = 1;                  // [pixels] disc opening (0: off)
  int closing_radius = 2;                  // [pixels] disc closing (0: off)
  double min_blob_area_fraction = 0.0005;  // remove blobs smaller than this fraction of W * H
  double keep_fraction_of_largest = 0.1;   // keep blobs >= this fraction of the largest (1: largest only)
  bool fill_holes = true;                  // fill enclosed background regions (step 4)
  double max_hole_area_fraction = 0.002;   // largest hole filled, fraction of W * H (1: every hole)
  double all_foreground_fraction = 0.9;    // results above this foreground fraction are flagged
  bool Check(std::string* why = nullptr) const;
};

struct MaskCleanupStats {
  std::int64_t pixels = 0;          // W * H
  std::int64_t input_foreground = 0;
  std::int64_t output_foreground = 0;
  std::int64_t pixels_removed = 0;  // foreground -> background
  std::int64_t pixels_added = 0;    // background -> foreground (closing, hole filling)
  int blobs_found = 0;              // after morphology
  int blobs_kept = 0;
  int blobs_removed = 0;
  int holes_filled = 0;
  bool empty = false;               // no foreground left
  bool all_foreground = false;      // foreground fraction > all_foreground_fraction
  double ForegroundFraction() const { return pixels > 0 ? double(output_foreground) / pixels : 0; }
  // One warning line naming the camera and frame when the result is empty or all foreground;
  // nullopt for a normal mask.
  std::optional<std::string> Warning(std::string_view camera, int frame) const;
};

// Holds the structuring elements and scratch images: after the first mask of a size, cleaning
// allocates nothing of its own. Not thread-safe; one per thread.
class MaskCleaner {
 public:
  explicit MaskCleaner(MaskCleanupOptions options = {});  // InvalidInputError on bad options
  ~MaskCleaner();
  MaskCleaner(MaskCleaner&&) noexcept;
  MaskCleaner& operator=(MaskCleaner&&) noexcept;

  // Cleans *mask in place (InvalidInputError when it is inconsistent).
  MaskCleanupStats Clean(GrayImage* mask);
  const MaskCleanupOptions& options() const { return options_; }

 private:
  struct Scratch;
  // Closing, blob selection and hole filling inside the box [x0, x0 + w) x [y0, y0 + h).
  void CleanBox(int x0, int y0, int w, int h, MaskCleanupStats* stats);
  MaskCleanupOptions options_;
  std::unique_ptr<Scratch> scratch_;
};

// One-off convenience: MaskCleaner(options).Clean(mask).
MaskCleanupStats CleanMask(GrayImage* mask, const MaskCleanupOptions& options = {});

}  // namespace markerless
