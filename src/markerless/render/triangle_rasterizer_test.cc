#include "markerless/render/triangle_rasterizer.h"

#include <gtest/gtest.h>

#include <vector>

#include "markerless/util/random.h"

namespace markerless {
namespace {

struct Hit {
  int x, y;
  double w[3];
};

std::vector<Hit> Rasterize(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                           const Eigen::Vector2d& c, int width, int height) {
  std::vector<Hit> hits;
  RasterizeTriangle(a, b, c, width, height, [&](int x, int y, double wa, double wb, double wc) {
    hits.push_back({x, y, {wa, wb, wc}});
  });
  return hits;
}

// Signed distance-like edge test in doubles, for checks away from the edges.
double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
  return (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x());
}

// A jittered grid mesh tiling the rectangle [10, 50] x [8, 38] (corners at pixel centres), with
// random diagonals and windings, some vertices snapped onto pixel centres: every pixel centre
// inside is covered exactly once; on the rectangle's top and left sides it is covered (top-left
// rule), on its right and bottom sides it is not.
TEST(TriangleRasterizer, SharedEdgesCoverEachPixelExactlyOnce) {
  RandomStream random(31);
  constexpr int kWidth = 64, kHeight = 48, kNx = 8, kNy = 6;
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Eigen::Vector2d> grid((kNx + 1) * (kNy + 1));
    for (int j = 0; j <= kNy; ++j) {
      for (int i = 0; i <= kNx; ++i) {
        Eigen::Vector2d p(10.0 + 5.0 * i, 8.0 + 5.0 * j);
        const bool interior_x = i > 0 && i<kNx, interior_y = j> 0 && j < kNy;
        if (interior_x) p.x() += random.Uniform(-1.5, 1.5);
        if (interior_y) p.y() += random.Uniform(-1.5, 1.5);
        if (random.Uniform() < 0.3) p = p.array().round();  // exactly on a pixel centre
        grid[j * (kNx + 1) + i] = p;
      }
    }
    std::vector<int> count(kWidth * kHeight, 0);
    auto add = [&](int ia, int ib, int ic) {
      if (random.Uniform() < 0.5) std::swap(ib, ic);  // either winding
      RasterizeTriangle(grid[ia], grid[ib], grid[ic], kWidth, kHeight,
                        [&](int x, int y, double, double, double) { ++count[y * kWidth + x]; });
    };
    for (int j = 0; j < kNy; ++j) {
      for (int i = 0; i < kNx; ++i) {
        const int v00 = j * (kNx + 1) + i, v10 = v00 + 1, v01 = v00 + kNx + 1, v11 = v01 + 1;
        if (random.Uniform() < 0.5) {
          add(v00, v10, v11);
          add(v00, v11, v01);
        } else {
          add(v00, v10, v01);
          add(v10, v11, v01);
        }
      }
    }
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        const int expected = (x >= 10 && x < 50 && y >= 8 && y < 38) ? 1 : 0;
        ASSERT_EQ(count[y * kWidth + x], expected)
            << "trial " << trial << " pixel " << x << "," << y;
      }
    }
  }
}

TEST(TriangleRasterizer, CoversExactlyThePixelCentresInside) {
  RandomStream random(32);
  constexpr int kWidth = 80, kHeight = 60;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector2d a(random.Uniform(-20, 100), random.Uniform(-20, 80));
    const Eigen::Vector2d b(random.Uniform(-20, 100), random.Uniform(-20, 80));
    const Eigen::Vector2d c(random.Uniform(-20, 100), random.Uniform(-20, 80));
    std::vector<char> covered(kWidth * kHeight, 0);
    for (const Hit& hit : Rasterize(a, b, c, kWidth, kHeight)) {
      ASSERT_EQ(covered[hit.y * kWidth + hit.x], 0) << "pixel visited twice";
      covered[hit.y * kWidth + hit.x] = 1;
      // Weights sum to 1 and reproduce the pixel centre (vertices snap by <= 1/512 pixel).
      EXPECT_NEAR(hit.w[0] + hit.w[1] + hit.w[2], 1.0, 1e-12);
      const Eigen::Vector2d p = hit.w[0] * a + hit.w[1] * b + hit.w[2] * c;
      EXPECT_LT((p - Eigen::Vector2d(hit.x, hit.y)).norm(), 0.01);
      for (double w : hit.w) EXPECT_GT(w, -0.01);
    }
    const double area = Cross(a, b, c);
    const double sign = area > 0 ? 1.0 : -1.0;
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        const Eigen::Vector2d p(x, y);
        // Distances of the centre from the three edge lines, positive inside.
        const double d0 = sign * Cross(b, c, p) / (c - b).norm();
        const double d1 = sign * Cross(c, a, p) / (a - c).norm();
        const double d2 = sign * Cross(a, b, p) / (b - a).norm();
        const double nearest = std::min({std::abs(d0), std::abs(d1), std::abs(d2)});
        if (nearest < 0.01 || std::abs(area) < 1e-6) continue;  // too close to call
        const bool inside = d0 > 0 && d1 > 0 && d2 > 0;
        ASSERT_EQ(covered[y * kWidth + x] != 0, inside)
            << "trial " << trial << " " << x << "," << y;
      }
    }
  }
}

TEST(TriangleRasterizer, WindingDoesNotMatter) {
  RandomStream random(33);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector2d a(random.Uniform(0, 40), random.Uniform(0, 30));
    const Eigen::Vector2d b(random.Uniform(0, 40), random.Uniform(0, 30));
    const Eigen::Vector2d c(random.Uniform(0, 40), random.Uniform(0, 30));
    const std::vector<Hit> forward = Rasterize(a, b, c, 40, 30);
    const std::vector<Hit> reverse = Rasterize(a, c, b, 40, 30);
    ASSERT_EQ(forward.size(), reverse.size());
    for (std::size_t i = 0; i < forward.size(); ++i) {
      EXPECT_EQ(forward[i].x, reverse[i].x);
      EXPECT_EQ(forward[i].y, reverse[i].y);
      EXPECT_NEAR(forward[i].w[0], reverse[i].w[0], 1e-12);
      EXPECT_NEAR(forward[i].w[1], reverse[i].w[2], 1e-12);  // b and c trade places
      EXPECT_NEAR(forward[i].w[2], reverse[i].w[1], 1e-12);
    }
  }
}

TEST(TriangleRasterizer, DegenerateHugeAndNonFiniteTriangles) {
  EXPECT_TRUE(Rasterize({1, 1}, {5, 5}, {9, 9}, 20, 20).empty());  // collinear
  EXPECT_TRUE(Rasterize({3, 3}, {3, 3}, {3, 3}, 20, 20).empty());
  const double nan = std::nan("");
  EXPECT_FALSE(RasterizeTriangle({nan, 0}, {5, 5}, {0, 9}, 20, 20,
                                 [](int, int, double, double, double) { FAIL(); }));
  EXPECT_FALSE(RasterizeTriangle({1e7, 0}, {5, 5}, {0, 9}, 20, 20,
                                 [](int, int, double, double, double) { FAIL(); }));
  // A triangle far larger than the image (but inside the fixed-point range) covers every pixel
  // once, without overflow.
  const std::vector<Hit> all = Rasterize({-2e6, -2e6}, {2e6, -2e6}, {0, 2e6}, 31, 17);
  EXPECT_EQ(all.size(), 31u * 17u);
  // Off-image triangles visit nothing.
  EXPECT_TRUE(Rasterize({-50, -50}, {-10, -50}, {-30, -10}, 20, 20).empty());
}

}  // namespace
}  // namespace markerless
