#include "markerless/track/distance_transform.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "markerless/util/allocation_counter.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

BitMask RandomMask(int width, int height, double density, RandomStream* random) {
  BitMask mask(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (random->Uniform() < density) mask.Set(x, y);
  return mask;
}

// Brute force: min over set pixels of dx^2 + dy^2 (+inf without any).
std::vector<float> BruteForceSquared(const BitMask& sites) {
  const int w = sites.width(), h = sites.height();
  std::vector<float> out(static_cast<std::size_t>(w) * h, std::numeric_limits<float>::infinity());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int sy = 0; sy < h; ++sy)
        for (int sx = 0; sx < w; ++sx)
          if (sites.Get(sx, sy)) {
            const float d = static_cast<float>((x - sx) * (x - sx) + (y - sy) * (y - sy));
            out[y * w + x] = std::min(out[y * w + x], d);
          }
  return out;
}

TEST(DistanceTransformTest, MatchesBruteForceOnRandomMasks) {
  RandomStream random(7);
  DistanceTransformScratch scratch;  // reused across sizes on purpose
  const int sizes[][2] = {{1, 1}, {1, 9}, {9, 1}, {17, 13}, {63, 5}, {64, 7}, {65, 31}, {130, 12}};
  for (const auto& size : sizes) {
    for (double density : {0.0005, 0.01, 0.1, 0.5, 1.0}) {
      const BitMask sites = RandomMask(size[0], size[1], density, &random);
      const std::vector<float> expected = BruteForceSquared(sites);
      std::vector<float> squared, distance;
      SquaredDistanceToSetPixels(sites, &squared, &scratch);
      DistanceToSetPixels(sites, &distance, density < 0.05 ? nullptr : &scratch);
      ASSERT_EQ(squared.size(), expected.size());
      ASSERT_EQ(distance.size(), expected.size());
      for (std::size_t i = 0; i < expected.size(); ++i) {
        ASSERT_EQ(squared[i], expected[i]) << size[0] << "x" << size[1] << " density " << density
                                           << " pixel " << i;
        if (std::isinf(expected[i])) {
          ASSERT_TRUE(std::isinf(distance[i]));
        } else {
          ASSERT_FLOAT_EQ(distance[i], std::sqrt(expected[i]));
        }
      }
    }
  }
}

TEST(DistanceTransformTest, EmptySitesGiveInfinityEverywhere) {
  const BitMask sites(20, 10);
  std::vector<float> distance;
  DistanceToSetPixels(sites, &distance);
  ASSERT_EQ(distance.size(), 200u);
  for (float d : distance) EXPECT_EQ(d, std::numeric_limits<float>::infinity());
  BitMask none;
  DistanceToSetPixels(none, &distance);
  EXPECT_TRUE(distance.empty());
}

TEST(DistanceTransformTest, SingleSiteIsEuclidean) {
  BitMask sites(40, 30);
  sites.Set(31, 4);
  std::vector<float> distance;
  DistanceToSetPixels(sites, &distance);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x)
      EXPECT_FLOAT_EQ(distance[y * 40 + x], std::hypot(x - 31.0f, y - 4.0f)) << x << "," << y;
}

TEST(DistanceTransformTest, NoAllocationOnceWarm) {
  RandomStream random(3);
  const BitMask sites = RandomMask(160, 120, 0.02, &random);
  DistanceTransformScratch scratch;
  std::vector<float> distance;
  DistanceToSetPixels(sites, &distance, &scratch);
  const BitMask smaller = RandomMask(100, 80, 0.02, &random);
  const testing::AllocationCountScope scope;
  DistanceToSetPixels(sites, &distance, &scratch);
  DistanceToSetPixels(smaller, &distance, &scratch);
  EXPECT_EQ(scope.count(), 0);
}

}  // namespace
}  // namespace markerless
