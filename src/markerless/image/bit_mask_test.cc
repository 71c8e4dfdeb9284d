#include "markerless/image/bit_mask.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <deque>
#include <string>
#include <utility>
#include <vector>

#include "markerless/util/allocation_counter.h"
#include "markerless/util/error.h"
#include "markerless/util/random.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

// --- Masks ------------------------------------------------------------------------------------

BitMask RandomMask(int width, int height, double density, RandomStream* random) {
  BitMask mask(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (random->Uniform() < density) mask.Set(x, y);
  return mask;
}

bool PaddingIsZero(const BitMask& mask) {
  if (mask.empty()) return true;
  const std::uint64_t last = mask.LastWordMask();
  for (int y = 0; y < mask.height(); ++y)
    if (mask.Row(y)[mask.words_per_row() - 1] & ~last) return false;
  return true;
}

const int kWidths[] = {1, 5, 63, 64, 65, 127, 128, 130, 200};

TEST(BitMaskTest, GetSetCountAndSetOperationsMatchNaiveLoops) {
  RandomStream random(11);
  for (int width : kWidths) {
    for (int height : {1, 3, 17}) {
      const BitMask a = RandomMask(width, height, 0.4, &random);
      const BitMask b = RandomMask(width, height, 0.6, &random);
      std::int64_t count = 0, xor_count = 0, and_count = 0, and_not = 0;
      for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
          count += a.Get(x, y);
          xor_count += a.Get(x, y) != b.Get(x, y);
          and_count += a.Get(x, y) && b.Get(x, y);
          and_not += a.Get(x, y) && !b.Get(x, y);
        }
      }
      EXPECT_EQ(a.Count(), count) << width << "x" << height;
      EXPECT_EQ(CountXor(a, b), xor_count);
      EXPECT_EQ(CountAnd(a, b), and_count);
      EXPECT_EQ(CountAndNot(a, b), and_not);
      EXPECT_EQ(CountXor(a, a), 0);
      BitMask c = b;
      OrInto(a, &c);
      EXPECT_TRUE(PaddingIsZero(a) && PaddingIsZero(b) && PaddingIsZero(c));
      for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) ASSERT_EQ(c.Get(x, y), a.Get(x, y) || b.Get(x, y));
      EXPECT_EQ(a.words_per_row(), (width + 63) / 64);
      EXPECT_EQ(a == b, xor_count == 0);
      EXPECT_TRUE(a == BitMask(a));
      EXPECT_FALSE(a == BitMask(width + 1, height));
    }
  }
}

TEST(BitMaskTest, SetClearAndResizeKeepThePaddingZeroAndReuseCapacity) {
  BitMask mask(70, 4);
  EXPECT_EQ(mask.Count(), 0);
  mask.Set(69, 3);
  mask.Set(0, 0);
  mask.Set(64, 1);
  EXPECT_EQ(mask.Count(), 3);
  EXPECT_TRUE(mask.Get(69, 3) && mask.Get(0, 0) && mask.Get(64, 1) && !mask.Get(68, 3));
  mask.Set(69, 3, false);
  EXPECT_EQ(mask.Count(), 2);
  EXPECT_EQ(mask.Row(1)[1], 1u);
  mask.Clear();
  EXPECT_EQ(mask.Count(), 0);
  EXPECT_EQ(mask.LastWordMask(), (std::uint64_t{1} << 6) - 1);
  EXPECT_EQ(BitMask(128, 1).LastWordMask(), ~std::uint64_t{0});
  mask.Set(3, 3);
  {
    const testing::AllocationCountScope scope;
    mask.Resize(60, 5);  // 5 words <= 8 held: no allocation, cleared
    EXPECT_EQ(scope.count(), 0);
  }
  EXPECT_EQ(mask.width(), 60);
  EXPECT_EQ(mask.height(), 5);
  EXPECT_EQ(mask.Count(), 0);
  EXPECT_TRUE(BitMask().empty());
  EXPECT_TRUE(BitMask(0, 5).empty());
  EXPECT_THROW(BitMask(-1, 2), InvalidInputError);
}

TEST(BitMaskTest, SizeMismatchIsAnError) {
  const BitMask a(10, 10), b(11, 10);
  EXPECT_THROW(CountXor(a, b), InvalidInputError);
  EXPECT_THROW(CountAnd(a, b), InvalidInputError);
  EXPECT_THROW(CountAndNot(a, b), InvalidInputError);
  BitMask c(10, 11);
  EXPECT_THROW(OrInto(a, &c), InvalidInputError);
  try {
    CountXor(a, b);
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("10x10 vs 11x10"), std::string::npos) << e.what();
  }
}

TEST(BitMaskTest, GrayConversionsRoundTrip) {
  RandomStream random(3);
  const BitMask mask = RandomMask(77, 9, 0.5, &random);
  const GrayImage gray = MaskToGray(mask);
  ASSERT_EQ(gray.width, 77);
  ASSERT_EQ(gray.height, 9);
  for (int y = 0; y < 9; ++y)
    for (int x = 0; x < 77; ++x) ASSERT_EQ(gray.at(x, y), mask.Get(x, y) ? 255 : 0);
  EXPECT_TRUE(MaskFromGray(gray) == mask);
  GrayImage ramp(256, 1);
  for (int x = 0; x < 256; ++x) ramp.at(x, 0) = static_cast<std::uint8_t>(x);
  const BitMask thresholded = MaskFromGray(ramp, 200);
  for (int x = 0; x < 256; ++x) EXPECT_EQ(thresholded.Get(x, 0), x >= 200);
  EXPECT_TRUE(PaddingIsZero(thresholded));
  EXPECT_EQ(MaskToString(MaskFromGray(GrayImage(3, 2, 255))), "###\n###\n");
}

TEST(BitMaskTest, DownsampleMatchesNaiveBoxCounts) {
  RandomStream random(5);
  for (int width : {1, 7, 64, 65, 130, 200}) {
    for (int height : {1, 6, 13}) {
      const BitMask mask = RandomMask(width, height, 0.5, &random);
      for (int factor : {1, 2, 3, 4, 5, 8, 70}) {
        const BitMask coarse = DownsampleMask(mask, factor);
        ASSERT_EQ(coarse.width(), (width + factor - 1) / factor);
        ASSERT_EQ(coarse.height(), (height + factor - 1) / factor);
        EXPECT_TRUE(PaddingIsZero(coarse));
        for (int cy = 0; cy < coarse.height(); ++cy) {
          for (int cx = 0; cx < coarse.width(); ++cx) {
            int set = 0, total = 0;
            for (int y = cy * factor; y < std::min(height, (cy + 1) * factor); ++y) {
              for (int x = cx * factor; x < std::min(width, (cx + 1) * factor); ++x) {
                set += mask.Get(x, y);
                ++total;
              }
            }
            ASSERT_EQ(coarse.Get(cx, cy), 2 * set >= total)
                << width << "x" << height << " factor " << factor << " at " << cx << "," << cy;
          }
        }
      }
      EXPECT_TRUE(DownsampleMask(mask, 1) == mask);
    }
  }
  EXPECT_THROW(DownsampleMask(BitMask(4, 4), 0), InvalidInputError);
}

// --- Hole filling and contours against a breadth-first flood fill -----------------------------

BitMask NaiveFillHoles(const BitMask& mask) {
  const int w = mask.width(), h = mask.height();
  std::vector<char> outside(static_cast<std::size_t>(w) * h, 0);
  std::deque<std::pair<int, int>> queue;
  auto push = [&](int x, int y) {
    if (x < 0 || y < 0 || x >= w || y >= h || mask.Get(x, y) || outside[y * w + x]) return;
    outside[y * w + x] = 1;
    queue.emplace_back(x, y);
  };
  for (int x = 0; x < w; ++x) {
    push(x, 0);
    push(x, h - 1);
  }
  for (int y = 0; y < h; ++y) {
    push(0, y);
    push(w - 1, y);
  }
  while (!queue.empty()) {
    const auto [x, y] = queue.front();
    queue.pop_front();
    push(x - 1, y);
    push(x + 1, y);
    push(x, y - 1);
    push(x, y + 1);
  }
  BitMask filled(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) filled.Set(x, y, !outside[y * w + x]);
  return filled;
}

BitMask NaiveContour(const BitMask& mask) {
  const BitMask filled = NaiveFillHoles(mask);
  const int w = mask.width(), h = mask.height();
  auto in = [&](int x, int y) { return x >= 0 && y >= 0 && x < w && y < h && filled.Get(x, y); };
  BitMask contour(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (in(x, y) && !(in(x - 1, y) && in(x + 1, y) && in(x, y - 1) && in(x, y + 1)))
        contour.Set(x, y);
    }
  }
  return contour;
}

TEST(ContourTest, FillHolesAndContourMatchNaiveFloodFillOnRandomMasks) {
  RandomStream random(17);
  for (int width : kWidths) {
    for (int height : {1, 2, 9, 40}) {
      for (double density : {0.3, 0.55, 0.7}) {
        const BitMask mask = RandomMask(width, height, density, &random);
        BitMask filled, contour;
        FillHoles(mask, &filled);
        ExtractOuterContour(mask, &contour);
        ASSERT_TRUE(filled == NaiveFillHoles(mask))
            << width << "x" << height << "\n" << MaskToString(mask) << "\n" << MaskToString(filled);
        ASSERT_TRUE(contour == NaiveContour(mask)) << width << "x" << height;
        EXPECT_EQ(CountAndNot(contour, mask), 0);  // contour is a subset of the mask
        EXPECT_EQ(CountAndNot(mask, filled), 0);
        EXPECT_TRUE(PaddingIsZero(filled) && PaddingIsZero(contour));
      }
    }
  }
}

TEST(ContourTest, RingHasOnlyItsOuterContour) {
  // A ring (annulus) of radii 8 and 20 centred at (40, 30) of a 130 x 60 mask.
  BitMask ring(130, 60);
  auto radius = [](int x, int y) { return std::hypot(x - 70.0, y - 30.0); };
  for (int y = 0; y < 60; ++y)
    for (int x = 0; x < 130; ++x)
      if (radius(x, y) >= 8.0 && radius(x, y) <= 20.0) ring.Set(x, y);
  BitMask filled, contour;
  FillHoles(ring, &filled);
  ExtractOuterContour(ring, &contour);
  for (int y = 0; y < 60; ++y) {
    for (int x = 0; x < 130; ++x) {
      EXPECT_EQ(filled.Get(x, y), radius(x, y) <= 20.0);
      // No inner contour: nothing near the hole's edge.
      if (radius(x, y) < 17.0) {
        EXPECT_FALSE(contour.Get(x, y)) << x << "," << y;
      }
      if (contour.Get(x, y)) {
        EXPECT_GT(radius(x, y), 19.0);
      }
    }
  }
  EXPECT_GT(contour.Count(), 100);  // about 2 pi 20
  EXPECT_TRUE(contour == NaiveContour(ring));
}

TEST(ContourTest, RectanglesSpiralsAndBorders) {
  // A filled rectangle: its contour is its 1-pixel frame.
  BitMask box(100, 50);
  for (int y = 10; y < 30; ++y)
    for (int x = 60; x < 90; ++x) box.Set(x, y);
  BitMask contour;
  ExtractOuterContour(box, &contour);
  EXPECT_EQ(contour.Count(), 2 * 30 + 2 * 18);
  // The whole image set: every border pixel is contour.
  BitMask full(70, 5);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 70; ++x) full.Set(x, y);
  ExtractOuterContour(full, &contour);
  EXPECT_EQ(contour.Count(), 2 * 70 + 2 * 3);
  // Concentric square walls with one gap each, alternately in the top and the bottom side: the
  // corridors wind up and down to the centre, so nothing is a hole, and the sweeps need several
  // rounds to flood them. Closing the innermost gap makes the centre a hole.
  for (bool close_centre : {false, true}) {
    const int n = 67;
    BitMask maze(n, n);
    int innermost_gap_x = -1, innermost_gap_y = -1;
    for (int r = 0;; ++r) {
      const int lo = 2 + 2 * r, hi = n - 3 - 2 * r;
      if (hi - lo < 4) break;
      for (int k = lo; k <= hi; ++k) {
        maze.Set(k, lo);
        maze.Set(k, hi);
        maze.Set(lo, k);
        maze.Set(hi, k);
      }
      const int gap_x = r % 2 ? hi - 1 : lo + 1, gap_y = r % 2 ? hi : lo;
      maze.Set(gap_x, gap_y, false);
      innermost_gap_x = gap_x;
      innermost_gap_y = gap_y;
    }
    if (close_centre) maze.Set(innermost_gap_x, innermost_gap_y);
    BitMask filled;
    FillHoles(maze, &filled);
    const BitMask expected = NaiveFillHoles(maze);
    EXPECT_TRUE(filled == expected) << MaskToString(maze);
    EXPECT_EQ(filled == maze, !close_centre);
    ExtractOuterContour(maze, &contour);
    EXPECT_TRUE(contour == NaiveContour(maze));
    EXPECT_THROW(ExtractOuterContour(maze, &maze), InvalidInputError);
    EXPECT_THROW(FillHoles(maze, &maze), InvalidInputError);
  }
  // Empty masks.
  BitMask empty;
  ExtractOuterContour(empty, &contour);
  EXPECT_TRUE(contour.empty());
}

TEST(ContourTest, NoAllocationOnceTheOutputIsLargeEnough) {
  RandomStream random(2);
  const BitMask mask = RandomMask(640, 480, 0.5, &random);
  BitMask contour;
  ExtractOuterContour(mask, &contour);
  const testing::AllocationCountScope scope;
  ExtractOuterContour(mask, &contour);
  EXPECT_EQ(scope.count(), 0);
}

}  // namespace
}  // namespace markerless
