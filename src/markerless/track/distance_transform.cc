#include "markerless/track/distance_transform.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace markerless {
namespace {

constexpr float kInfinity = std::numeric_limits<float>::infinity();

// 1D squared distance transform of sampled f (Felzenszwalb & Huttenlocher):
//   d(q) = min_p (q - p)^2 + f(p),
// the lower envelope of the parabolas rooted at (p, f(p)). Entries with f = +inf are left out of
// the envelope; d = +inf everywhere when all are. Reads f[0..n), writes d[0..n) with `stride`.
void SquaredDistance1d(const float* f, int n, float* d, std::ptrdiff_t stride, int* v, float* z) {
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (f[q] == kInfinity) continue;
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -kInfinity;
      z[1] = kInfinity;
      continue;
    }
    // Intersection of the parabolas at q and v[k]:
    //   s = ((f(q) + q^2) - (f(v) + v^2)) / (2 q - 2 v)   (double: exact enough for ties).
    double s = 0;
    while (true) {
      const int p = v[k];
      s = ((static_cast<double>(f[q]) + static_cast<double>(q) * q) -
           (static_cast<double>(f[p]) + static_cast<double>(p) * p)) /
          (2.0 * (q - p));
      if (k > 0 && s <= z[k]) {
        --k;
      } else {
        break;
      }
    }
    ++k;
    v[k] = q;
    z[k] = static_cast<float>(s);
    z[k + 1] = kInfinity;
  }
  if (k < 0) {
    for (int q = 0; q < n; ++q) d[q * stride] = kInfinity;
    return;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < static_cast<float>(q)) ++k;
    const float dq = static_cast<float>(q - v[k]);
    d[q * stride] = dq * dq + f[v[k]];
  }
}

}  // namespace

void SquaredDistanceToSetPixels(const BitMask& sites, std::vector<float>* squared_distance,
                                DistanceTransformScratch* scratch) {
  DistanceTransformScratch local;
  if (scratch == nullptr) scratch = &local;
  const int width = sites.width();
  const int height = sites.height();
  const std::size_t num_pixels = static_cast<std::size_t>(width) * height;
  squared_distance->resize(num_pixels);
  if (num_pixels == 0) return;

  // Column pass as two scans over rows (row-major friendly): g(x, y) = distance along the column
  // to the nearest site (+inf without one), then squared.
  std::vector<float>& g = scratch->column;
  g.resize(num_pixels);
  for (int y = 0; y < height; ++y) {
    const std::uint64_t* row = sites.Row(y);
    float* out = g.data() + static_cast<std::size_t>(y) * width;
    const float* above = y > 0 ? out - width : nullptr;
    for (int x = 0; x < width; ++x) {
      if ((row[x >> 6] >> (x & 63)) & 1u) {
        out[x] = 0.0f;
      } else {
        out[x] = above ? above[x] + 1.0f : kInfinity;
      }
    }
  }
  for (int y = height - 2; y >= 0; --y) {
    float* out = g.data() + static_cast<std::size_t>(y) * width;
    const float* below = out + width;
    for (int x = 0; x < width; ++x) out[x] = std::min(out[x], below[x] + 1.0f);
  }
  for (float& value : g) value *= value;  // inf stays inf

  // Row pass: exact 1D transform of each row of g.
  scratch->hull_index.resize(width);
  scratch->hull_start.resize(static_cast<std::size_t>(width) + 1);
  for (int y = 0; y < height; ++y) {
    const std::size_t offset = static_cast<std::size_t>(y) * width;
    SquaredDistance1d(g.data() + offset, width, squared_distance->data() + offset, 1,
                      scratch->hull_index.data(), scratch->hull_start.data());
  }
}

void DistanceToSetPixels(const BitMask& sites, std::vector<float>* distance,
                         DistanceTransformScratch* scratch) {
  SquaredDistanceToSetPixels(sites, distance, scratch);
  for (float& value : *distance) value = std::sqrt(value);
}

}  // namespace markerless
