#include "markerless/segment/mask_cleanup.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "markerless/util/error.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

void FillRect(GrayImage* mask, int x0, int y0, int x1, int y1, std::uint8_t value = 255) {
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x)
      if (mask->Contains(x, y)) mask->at(x, y) = value;
}

void FillEllipse(GrayImage* mask, double cx, double cy, double rx, double ry) {
  for (int y = 0; y < mask->height; ++y)
    for (int x = 0; x < mask->width; ++x)
      if ((x - cx) * (x - cx) / (rx * rx) + (y - cy) * (y - cy) / (ry * ry) <= 1) mask->at(x, y) = 255;
}

std::int64_t Count(const GrayImage& mask, int x0, int y0, int x1, int y1) {
  std::int64_t n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) n += mask.at(x, y) == 255;
  return n;
}

// A stick person: torso, head, legs, and a left arm bent to the hip, which encloses a large gap.
GrayImage Person() {
  GrayImage mask(200, 160, 0);
  FillEllipse(&mask, 100, 30, 12, 14);      // head
  FillRect(&mask, 85, 44, 115, 105);         // torso
  FillRect(&mask, 86, 105, 97, 155);         // legs, 7 px apart
  FillRect(&mask, 104, 105, 115, 155);
  FillRect(&mask, 60, 48, 85, 56);           // upper arm out to the left
  FillRect(&mask, 60, 48, 68, 95);           // forearm down
  FillRect(&mask, 60, 88, 85, 96);           // hand back to the hip: encloses [68,85)x[56,88)
  return mask;
}

TEST(MaskCleanupTest, RemovesSpecksFillsHolesKeepsPerson) {
  const GrayImage person = Person();
  GrayImage mask = person;
  RandomStream random(1);
  // Specks: isolated pixels and 2x2 squares away from the person.
  int specks = 0;
  for (int i = 0; i < 60; ++i) {
    const int x = i % 2 == 0 ? static_cast<int>(random.Index(40)) : 180 + static_cast<int>(random.Index(18));
    const int y = static_cast<int>(random.Index(150));
    FillRect(&mask, x, y, x + 1 + (i % 3 == 0), y + 1 + (i % 3 == 0));
    ++specks;
  }
  // Small holes in the torso (colour of the wall) and a few missing pixels in a leg.
  // Too wide for the closing (radius 2), small enough to fill (<= 64 px).
  FillRect(&mask, 92, 58, 99, 65, 0);
  FillRect(&mask, 104, 76, 110, 84, 0);
  FillRect(&mask, 90, 130, 92, 131, 0);
  // A small separate blob (a ball: area 36 > min area 16, < 10% of the person) and a large
  // detached one (a second part, > 10% of the person).
  FillRect(&mask, 150, 20, 156, 26);
  GrayImage truth = person;
  FillRect(&mask, 140, 100, 175, 150);
  FillRect(&truth, 140, 100, 175, 150);

  const MaskCleanupStats stats = CleanMask(&mask);
  EXPECT_FALSE(stats.empty);
  EXPECT_FALSE(stats.all_foreground);
  EXPECT_FALSE(stats.Warning("cam1", 3).has_value());
  EXPECT_EQ(stats.blobs_kept, 2);
  EXPECT_GE(stats.blobs_removed, 1);  // the ball (the specks are gone after the opening)
  EXPECT_GE(stats.holes_filled, 2);
  EXPECT_GT(stats.pixels_removed, specks);
  EXPECT_GT(stats.pixels_added, 49 + 48);
  EXPECT_EQ(Count(mask, 150, 20, 156, 26), 0);  // the ball
  EXPECT_EQ(Count(mask, 92, 58, 99, 65), 49);  // holes filled
  EXPECT_EQ(Count(mask, 104, 76, 110, 84), 48);
  EXPECT_EQ(Count(mask, 90, 130, 92, 131), 2);
  EXPECT_EQ(Count(mask, 70, 58, 83, 86), 0);  // the large enclosed gap (416 px) stays open
  std::int64_t disagree = 0, outside = 0;
  for (int y = 0; y < 160; ++y) {
    for (int x = 0; x < 200; ++x) {
      const bool m = mask.at(x, y) == 255, t = truth.at(x, y) == 255;
      disagree += m != t;
      if (m && !t) {
        // Closing only adds pixels within its radius (2) of the person: no speck survives.
        ASSERT_GT(Count(truth, std::max(x - 2, 0), std::max(y - 2, 0), std::min(x + 3, 200),
                        std::min(y + 3, 160)), 0) << x << "," << y;
        ++outside;
      }
      ASSERT_TRUE(mask.at(x, y) == 0 || mask.at(x, y) == 255);
    }
  }
  // Only corner rounding of the rectangles by the opening/closing differs.
  EXPECT_LT(disagree, 0.01 * Count(truth, 0, 0, 200, 160));
  EXPECT_LT(outside, 60);  // concave corners filled by the closing
  EXPECT_EQ(stats.output_foreground, Count(mask, 0, 0, 200, 160));
}

// The result does not depend on where the content sits (the work happens in its bounding box).
TEST(MaskCleanupTest, TranslationInvariantAwayFromTheBorder) {
  RandomStream random(3);
  GrayImage small(90, 70, 0);
  FillEllipse(&small, 45, 35, 25, 28);
  FillRect(&small, 38, 30, 46, 38, 0);  // a hole too wide for the closing
  FillRect(&small, 10, 5, 16, 11);      // a small blob
  for (std::uint8_t& v : small.data)
    if (random.Uniform() < 0.03) v = static_cast<std::uint8_t>(255 - v);  // salt and pepper
  GrayImage large(300, 200, 0);
  const int dx = 123, dy = 57;
  for (int y = 0; y < 70; ++y)
    for (int x = 0; x < 90; ++x) large.at(x + dx, y + dy) = small.at(x, y);
  GrayImage padded(96, 76, 0);  // 3 px of background around the content
  for (int y = 0; y < 70; ++y)
    for (int x = 0; x < 90; ++x) padded.at(x + 3, y + 3) = small.at(x, y);
  MaskCleanupOptions options;
  options.min_blob_area_fraction = 0;
  options.max_hole_area_fraction = 1.0;
  const MaskCleanupStats a = CleanMask(&large, options);
  const MaskCleanupStats b = CleanMask(&padded, options);
  EXPECT_EQ(a.output_foreground, b.output_foreground);
  EXPECT_EQ(a.holes_filled, b.holes_filled);
  EXPECT_GT(a.holes_filled, 0);
  for (int y = 0; y < 76; ++y)
    for (int x = 0; x < 96; ++x) ASSERT_EQ(large.at(x + dx - 3, y + dy - 3), padded.at(x, y)) << x << "," << y;
}

TEST(MaskCleanupTest, BlobAtTheBorderKeepsItsSizeAndOpenNotchesStay) {
  GrayImage mask(80, 60, 0);
  FillRect(&mask, 0, 0, 30, 60);     // touches three borders
  FillRect(&mask, 50, 0, 80, 40);    // a C shape open to the top border...
  FillRect(&mask, 60, 0, 70, 20, 0); // ...whose notch touches the border: not a hole
  const GrayImage before = mask;
  MaskCleanupOptions options;
  options.max_hole_area_fraction = 1.0;  // would fill any enclosed region
  options.keep_fraction_of_largest = 0;
  const MaskCleanupStats stats = CleanMask(&mask, options);
  EXPECT_EQ(Count(mask, 0, 0, 30, 60), 30 * 60);
  EXPECT_EQ(Count(mask, 62, 0, 68, 18), 0);  // (the closing rounds the notch's inner corners)
  EXPECT_EQ(stats.holes_filled, 0);
  EXPECT_EQ(stats.blobs_kept, 2);
}

TEST(MaskCleanupTest, KeepRulesAndShadowValues) {
  GrayImage mask(100, 50, 0);
  FillRect(&mask, 5, 5, 45, 45);    // 1600 px
  FillRect(&mask, 60, 10, 80, 30);  // 400 px = 25% of the largest
  FillRect(&mask, 85, 5, 95, 45, 128);  // a shadow mark: background
  MaskCleanupOptions options;
  options.keep_fraction_of_largest = 0.2;
  GrayImage both = mask;
  EXPECT_EQ(CleanMask(&both, options).blobs_kept, 2);
  EXPECT_EQ(Count(both, 60, 10, 80, 30), 400 - 4);  // the 3x3 cross opening cuts the corners
  EXPECT_EQ(Count(both, 85, 5, 95, 45), 0);
  EXPECT_EQ(both.at(90, 20), 0);
  options.keep_fraction_of_largest = 1.0;  // largest only
  GrayImage largest = mask;
  const MaskCleanupStats stats = CleanMask(&largest, options);
  EXPECT_EQ(stats.blobs_kept, 1);
  EXPECT_EQ(stats.blobs_removed, 1);
  EXPECT_EQ(Count(largest, 60, 10, 80, 30), 0);
  EXPECT_EQ(Count(largest, 5, 5, 45, 45), 1600 - 4);
}

TEST(MaskCleanupTest, AllStepsOffIsBinarisation) {
  GrayImage mask(64, 48);
  RandomStream random(5);
  for (std::uint8_t& v : mask.data) v = random.Uniform() < 0.4 ? 255 : static_cast<std::uint8_t>(random.Index(255));
  MaskCleanupOptions options;
  options.opening_radius = 0;
  options.closing_radius = 0;
  options.min_blob_area_fraction = 0;
  options.keep_fraction_of_largest = 0;
  options.fill_holes = false;
  GrayImage cleaned = mask;
  MaskCleaner cleaner(options);
  const MaskCleanupStats stats = cleaner.Clean(&cleaned);
  for (std::size_t p = 0; p < mask.data.size(); ++p)
    ASSERT_EQ(cleaned.data[p], mask.data[p] == 255 ? 255 : 0) << p;
  EXPECT_EQ(stats.pixels_added, 0);
  EXPECT_EQ(stats.pixels_removed, 0);
  EXPECT_EQ(stats.blobs_removed, 0);
  // The cleaner is reusable: same input, same output and stats.
  GrayImage again = mask;
  const MaskCleanupStats second = cleaner.Clean(&again);
  EXPECT_EQ(again, cleaned);
  EXPECT_EQ(second.output_foreground, stats.output_foreground);
}

TEST(MaskCleanupTest, EmptyAndAllForegroundAreFlaggedWithCameraAndFrame) {
  GrayImage mask(40, 30, 0);
  FillRect(&mask, 3, 3, 4, 4);  // one speck, removed
  MaskCleanupStats stats = CleanMask(&mask);
  EXPECT_TRUE(stats.empty);
  ASSERT_TRUE(stats.Warning("cam2", 17).has_value());
  EXPECT_THAT(*stats.Warning("cam2", 17), AllOf(HasSubstr("cam2"), HasSubstr("frame 17"), HasSubstr("empty")));
  GrayImage full(40, 30, 255);
  stats = CleanMask(&full);
  EXPECT_TRUE(stats.all_foreground);
  EXPECT_FALSE(stats.empty);
  ASSERT_TRUE(stats.Warning("cam3", 4).has_value());
  EXPECT_THAT(*stats.Warning("cam3", 4), AllOf(HasSubstr("cam3"), HasSubstr("frame 4"), HasSubstr("100.0%")));
}

TEST(MaskCleanupTest, BadInput) {
  MaskCleanupOptions options;
  options.opening_radius = -1;
  EXPECT_THROW(MaskCleaner{options}, InvalidInputError);
  options = {};
  options.keep_fraction_of_largest = 2;
  EXPECT_THROW(MaskCleaner{options}, InvalidInputError);
  options = {};
  options.all_foreground_fraction = 0;
  EXPECT_THROW(MaskCleaner{options}, InvalidInputError);
  GrayImage broken(10, 10);
  broken.data.pop_back();
  EXPECT_THROW(CleanMask(&broken), InvalidInputError);
  GrayImage empty;
  EXPECT_TRUE(CleanMask(&empty).empty);
}

}  // namespace
}  // namespace markerless
