// Rasterising one 2D triangle with exact, watertight coverage.
//
// Pixel-centre convention (camera.h): pixel (x, y) has its centre at (x, y). A pixel is covered
// when its centre lies inside the triangle; a centre exactly on an edge belongs to the triangle
// only for a "top" edge (horizontal, the interior below it) or a "left" edge (the interior to its
// right): the top-left fill rule, so that triangles sharing an edge cover each pixel exactly once.
//
// Vertices are snapped to a fixed-point grid of 1/256 pixel and the edge functions are evaluated
// in 64-bit integers, so the fill rule holds exactly (no floating-point ties). With
// E_ab(p) = (b - a) x (p - a) = (bx - ax)(py - ay) - (by - ay)(px - ax), the screen-space
// barycentric coordinates of p are (E_bc(p), E_ca(p), E_ab(p)) / E_ab(c).
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

namespace markerless {

inline constexpr int kRasterSubpixelBits = 8;
// Vertices farther than this from the origin [pixels] are rejected (keeps products in int64).
inline constexpr double kRasterMaxCoordinate = 1 << 21;

// Calls visit(x, y, w_a, w_b, w_c) for every pixel of the width x height image whose centre the
// triangle (a, b, c) covers, with the screen-space barycentric weights of a, b and c (they sum
// to 1). Either winding; degenerate triangles cover nothing. Returns false (visiting nothing)
// when a vertex is not finite or beyond kRasterMaxCoordinate.
template <typename Visit>
bool RasterizeTriangle(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                       int width, int height, Visit&& visit) {
  for (const Eigen::Vector2d* p : {&a, &b, &c}) {
    if (!(std::abs(p->x()) <= kRasterMaxCoordinate && std::abs(p->y()) <= kRasterMaxCoordinate))
      return false;
  }
  constexpr double kScale = 1 << kRasterSubpixelBits;
  using I = std::int64_t;
  I x[3] = {std::llround(a.x() * kScale), std::llround(b.x() * kScale),
            std::llround(c.x() * kScale)};
  I y[3] = {std::llround(a.y() * kScale), std::llround(b.y() * kScale),
            std::llround(c.y() * kScale)};
  // Orient so that the interior has positive edge functions (swap b and c if needed).
  I area = (x[1] - x[0]) * (y[2] - y[0]) - (y[1] - y[0]) * (x[2] - x[0]);
  if (area == 0) return true;
  const bool swapped = area < 0;
  if (swapped) {
    std::swap(x[1], x[2]);
    std::swap(y[1], y[2]);
    area = -area;
  }
  // Pixel-centre bounding box, clamped to the image.
  const double scale_inverse = 1.0 / kScale;
  const int x_begin =
      std::max(0, static_cast<int>(std::ceil(std::min({x[0], x[1], x[2]}) * scale_inverse)));
  const int x_end = std::min(
      width - 1, static_cast<int>(std::floor(std::max({x[0], x[1], x[2]}) * scale_inverse)));
  const int y_begin =
      std::max(0, static_cast<int>(std::ceil(std::min({y[0], y[1], y[2]}) * scale_inverse)));
  const int y_end = std::min(
      height - 1, static_cast<int>(std::floor(std::max({y[0], y[1], y[2]}) * scale_inverse)));
  if (x_begin > x_end || y_begin > y_end) return true;

  // Edge k runs from vertex (k + 1) % 3 to (k + 2) % 3 (opposite vertex k), so its function is
  // vertex k's barycentric numerator. Its value steps by -dy per unit x and +dx per unit y.
  I dx[3], dy[3], row[3];
  bool top_left[3];
  const I px0 = static_cast<I>(x_begin) << kRasterSubpixelBits;
  const I py0 = static_cast<I>(y_begin) << kRasterSubpixelBits;
  for (int k = 0; k < 3; ++k) {
    const int from = (k + 1) % 3, to = (k + 2) % 3;
    dx[k] = x[to] - x[from];
    dy[k] = y[to] - y[from];
    // With positive interior and y down: top edge has dy == 0, dx > 0; left edge has dy < 0.
    top_left[k] = dy[k] < 0 || (dy[k] == 0 && dx[k] > 0);
    row[k] = dx[k] * (py0 - y[from]) - dy[k] * (px0 - x[from]);
  }
  const double area_inverse = 1.0 / static_cast<double>(area);
  const I step = I{1} << kRasterSubpixelBits;
  for (int py = y_begin; py <= y_end; ++py) {
    I e[3] = {row[0], row[1], row[2]};
    for (int px = x_begin; px <= x_end; ++px) {
      if ((e[0] > 0 || (e[0] == 0 && top_left[0])) && (e[1] > 0 || (e[1] == 0 && top_left[1])) &&
          (e[2] > 0 || (e[2] == 0 && top_left[2]))) {
        const double w0 = e[0] * area_inverse, w1 = e[1] * area_inverse;
        const double w2 = 1.0 - w0 - w1;
        if (swapped) {
          visit(px, py, w0, w2, w1);
        } else {
          visit(px, py, w0, w1, w2);
        }
      }
      for (int k = 0; k < 3; ++k) e[k] -= dy[k] * step;
    }
    for (int k = 0; k < 3; ++k) row[k] += dx[k] * step;
  }
  return true;
}

}  // namespace markerless
