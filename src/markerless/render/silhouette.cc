#include "markerless/render/silhouette.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <iterator>
#include <limits>
#include <numbers>
#include <unordered_map>
#include <utility>

#if defined(__SSE2__) && !defined(MARKERLESS_SILHOUETTE_SCALAR)
#include <emmintrin.h>
#define MARKERLESS_SILHOUETTE_SSE2 1
#else
#define MARKERLESS_SILHOUETTE_SSE2 0
#endif
// An AVX2 triangle selection, picked at run time (the build targets baseline x86-64).
#if MARKERLESS_SILHOUETTE_SSE2 && defined(__x86_64__) && defined(__GNUC__) && \
    !defined(MARKERLESS_SILHOUETTE_NO_AVX2)
#include <immintrin.h>
#define MARKERLESS_SILHOUETTE_AVX2 1
#else
#define MARKERLESS_SILHOUETTE_AVX2 0
#endif

#include "markerless/util/cpu_dispatch.h"
#include "markerless/util/error.h"

namespace markerless {

namespace {

using U64 = std::uint64_t;
using I64 = std::int64_t;

// Sets pixels x0..x1 (inclusive, 0 <= x0 <= x1 < width) of a mask row.
inline void FillSpan(U64* row, int x0, int x1) {
  const int w0 = x0 >> 6, w1 = x1 >> 6;
  const U64 first = ~U64{0} << (x0 & 63);
  const U64 last = ~U64{0} >> (63 - (x1 & 63));
  if (w0 == w1) {
    row[w0] |= first & last;
    return;
  }
  row[w0] |= first;
  for (int w = w0 + 1; w < w1; ++w) row[w] = ~U64{0};
  row[w1] |= last;
}

// ---------------------------------------------------------------------------------------------
// Renderer constants.
constexpr int kSubpixelBits = 14;  // fixed point: 1/16384 px
constexpr I64 kOne = I64{1} << kSubpixelBits;
constexpr int kMaxImageSize = 16384;
// Projected coordinates beyond this [px] are clipped in the image plane (the guard band keeps
// pinhole projections within 2 * 16384 px; strong pincushion lenses can reach further). With it,
// fixed-point coordinates stay below 2^30 and edge functions below 2^62.
constexpr double kMaxPixelCoordinate = 40000.0;
constexpr std::int32_t kOutside = std::numeric_limits<std::int32_t>::min();
// Bounding boxes narrower than this [px] are rasterised pixel by pixel, wider ones by spans.
constexpr int kSmallSpan = 16;

// Clip codes per vertex. Bits 0..4 are the exact planes 0..4 of clip_planes_ (near, x >= x_min,
// x <= x_max, y >= y_min, y <= y_max); the others only route a triangle to the clipping path.
constexpr std::uint32_t kClipNear = 1u << 0;
constexpr std::uint32_t kClipExactPlanes = 0x1Fu;
constexpr std::uint32_t kClipDisc = 1u << 5;  // maybe outside the distortion 16-gon
constexpr std::uint32_t kClipFar = 1u << 6;   // projects beyond kMaxPixelCoordinate
constexpr int kNumExactPlanes = 5;

// The same in single precision (vectorises): u * 2^14 is exact; below 2^23 adding 0.5 is exact,
// above it the float is already a whole number.
inline std::int32_t SnapToFixedFloat(float u) {
  const float f = u * static_cast<float>(kOne);
  const float rounded = std::abs(f) < 8388608.0f ? f + std::copysign(0.5f, f) : f;
  return static_cast<std::int32_t>(rounded);
}

inline std::int32_t SnapToFixed(double u) {
  const double f = u * static_cast<double>(kOne);
  return static_cast<std::int32_t>(f >= 0.0 ? f + 0.5 : f - 0.5);  // round half away from zero
}

struct ProjectionParameters {
  float r[9], t[3];  // cam_from_world
  float near, x_min, x_max, y_min, y_max;  // clip planes (normalised guard band)
  float fx, fy, cx, cy, limit;
  float distortion[5];  // k1 k2 p1 p2 k3
  float disc2;          // squared inradius of the distortion 16-gon
  std::int32_t width, height;  // image size [px], for the pixel-centre boxes
};
struct ProjectionResult {
  std::uint32_t any_code = 0;  // OR of all clip codes
  bool finite = true;
};

// Per-vertex outputs of the projection (arrays of n, or 2n for fixed and pixels).
struct ProjectionOutput {
  std::int32_t* fixed;   // x, y [1/16384 px]; x = kOutside (y = 0) for a vertex with a clip code
  std::uint32_t* codes;  // kClip* bits
  float* pixels;         // u, v [px]
  // The vertex's pixel-centre box as four int16 (see PackedBox): {ceil x clamped to [0, W],
  // ceil y clamped to [0, H], -(floor x clamped to [-1, W - 1]), -(floor y clamped to
  // [-1, H - 1])}. Meaningless for a vertex with a clip code.
  std::uint64_t* boxes;
};

// A triangle's pixel-centre box [x_begin, x_end] x [y_begin, y_end] clamped to the image is the
// lane-wise minimum of its vertices' packed boxes: ceil(min x) = min ceil x, floor(max x) =
// -min(-floor x), and clamping commutes with min / max. Empty iff x_begin > x_end or
// y_begin > y_end.
inline std::uint64_t PackBox(std::int32_t fixed_x, std::int32_t fixed_y, std::int32_t width,
                             std::int32_t height) {
  constexpr std::int32_t kRound = (1 << kSubpixelBits) - 1;  // ceil by shifting
  const std::int32_t x_ceil = std::clamp((fixed_x + kRound) >> kSubpixelBits, 0, width);
  const std::int32_t y_ceil = std::clamp((fixed_y + kRound) >> kSubpixelBits, 0, height);
  const std::int32_t x_floor = std::clamp(fixed_x >> kSubpixelBits, -1, width - 1);
  const std::int32_t y_floor = std::clamp(fixed_y >> kSubpixelBits, -1, height - 1);
  auto lane = [](std::int32_t v) { return static_cast<std::uint64_t>(static_cast<std::uint16_t>(v)); };
  return lane(x_ceil) | lane(y_ceil) << 16 | lane(-x_floor) << 32 | lane(-y_floor) << 48;
}
struct PixelBox {
  int x_begin, x_end, y_begin, y_end;
};
inline PixelBox UnpackBox(std::uint64_t box) {
  auto lane = [box](int k) { return static_cast<int>(static_cast<std::int16_t>(box >> (16 * k))); };
  return {lane(0), -lane(2), lane(1), -lane(3)};
}

// Projects vertices [begin, end) (x y z consecutive floats) with camera.h's model in single
// precision, one at a time.
template <bool kDistorted>
ProjectionResult ProjectScalar(const ProjectionParameters& p, const float* in, std::size_t begin,
                               std::size_t end, const ProjectionOutput& out) {
  std::uint32_t any = 0;
  std::uint32_t finite = 1;
  const float k1 = p.distortion[0], k2 = p.distortion[1], p1 = p.distortion[2],
              p2 = p.distortion[3], k3 = p.distortion[4];
  constexpr float kMax = std::numeric_limits<float>::max();
  for (std::size_t i = begin; i < end; ++i) {
    const float wx = in[3 * i], wy = in[3 * i + 1], wz = in[3 * i + 2];
    finite &= static_cast<std::uint32_t>(std::abs(wx) <= kMax) &
              static_cast<std::uint32_t>(std::abs(wy) <= kMax) &
              static_cast<std::uint32_t>(std::abs(wz) <= kMax);
    const float x = p.r[0] * wx + p.r[1] * wy + p.r[2] * wz + p.t[0];
    const float y = p.r[3] * wx + p.r[4] * wy + p.r[5] * wz + p.t[1];
    const float z = p.r[6] * wx + p.r[7] * wy + p.r[8] * wz + p.t[2];
    const std::uint32_t behind = static_cast<std::uint32_t>(!(z >= p.near));
    std::uint32_t code = behind | (static_cast<std::uint32_t>(x < p.x_min * z) << 1) |
                         (static_cast<std::uint32_t>(x > p.x_max * z) << 2) |
                         (static_cast<std::uint32_t>(y < p.y_min * z) << 3) |
                         (static_cast<std::uint32_t>(y > p.y_max * z) << 4);
    const float iz = 1.0f / std::max(z, p.near);  // garbage (unused) behind the near plane
    float xd = x * iz, yd = y * iz;
    if constexpr (kDistorted) {
      const float xn = xd, yn = yd;
      const float r2 = xn * xn + yn * yn;
      const float radial = 1.0f + r2 * (k1 + r2 * (k2 + r2 * k3));
      xd = xn * radial + 2.0f * p1 * xn * yn + p2 * (r2 + 2.0f * xn * xn);
      yd = yn * radial + p1 * (r2 + 2.0f * yn * yn) + 2.0f * p2 * xn * yn;
      code |= (static_cast<std::uint32_t>(!(r2 <= p.disc2)) | behind) * kClipDisc;
    }
    const float u = p.fx * xd + p.cx, v = p.fy * yd + p.cy;
    code |= (static_cast<std::uint32_t>(!(std::abs(u) <= p.limit)) |
             static_cast<std::uint32_t>(!(std::abs(v) <= p.limit))) *
            kClipFar;
    out.pixels[2 * i] = u;
    out.pixels[2 * i + 1] = v;
    // Round half away from zero to 1/16384 px (as SnapToFixed); 0 for clipped vertices, whose
    // u, v may be anything.
    const std::int32_t iu = SnapToFixedFloat(code == 0 ? u : 0.0f);
    const std::int32_t iv = SnapToFixedFloat(code == 0 ? v : 0.0f);
    out.fixed[2 * i] = code == 0 ? iu : kOutside;
    out.fixed[2 * i + 1] = iv;
    out.boxes[i] = PackBox(iu, iv, p.width, p.height);
    out.codes[i] = code;
    any |= code;
  }
  return {any, finite != 0};
}

#if MARKERLESS_SILHOUETTE_SSE2
// The same, four vertices at a time with SSE2 (baseline on x86-64): the same single-precision
// operations in the same order, so the results are bit-identical to ProjectScalar.
template <bool kDistorted>
ProjectionResult ProjectSse2(const ProjectionParameters& p, const float* in, std::size_t n,
                             const ProjectionOutput& out) {
  const std::size_t n4 = n & ~std::size_t{3};
  auto splat = [](float f) { return _mm_set1_ps(f); };
  const __m128 r0 = splat(p.r[0]), r1 = splat(p.r[1]), r2 = splat(p.r[2]), r3 = splat(p.r[3]),
               r4 = splat(p.r[4]), r5 = splat(p.r[5]), r6 = splat(p.r[6]), r7 = splat(p.r[7]),
               r8 = splat(p.r[8]), t0 = splat(p.t[0]), t1 = splat(p.t[1]), t2 = splat(p.t[2]);
  const __m128 near = splat(p.near), x_min = splat(p.x_min), x_max = splat(p.x_max),
               y_min = splat(p.y_min), y_max = splat(p.y_max);
  const __m128 fx = splat(p.fx), fy = splat(p.fy), cx = splat(p.cx), cy = splat(p.cy),
               limit = splat(p.limit);
  const __m128 k1 = splat(p.distortion[0]), k2 = splat(p.distortion[1]),
               k3 = splat(p.distortion[4]), p1 = splat(p.distortion[2]),
               p2 = splat(p.distortion[3]), two_p1 = splat(2.0f * p.distortion[2]),
               two_p2 = splat(2.0f * p.distortion[3]), disc2 = splat(p.disc2);
  const __m128 one = splat(1.0f), two = splat(2.0f), half = splat(0.5f),
               scale = splat(static_cast<float>(kOne)), exact = splat(8388608.0f),
               max_float = splat(std::numeric_limits<float>::max());
  const __m128 sign_bit = _mm_castsi128_ps(_mm_set1_epi32(static_cast<int>(0x80000000u)));
  const __m128i bit1 = _mm_set1_epi32(1 << 1), bit2 = _mm_set1_epi32(1 << 2),
                bit3 = _mm_set1_epi32(1 << 3), bit4 = _mm_set1_epi32(1 << 4),
                near_bit = _mm_set1_epi32(static_cast<int>(kClipNear)),
                disc_bit = _mm_set1_epi32(static_cast<int>(kClipDisc)),
                far_bit = _mm_set1_epi32(static_cast<int>(kClipFar)),
                outside = _mm_set1_epi32(kOutside), round = _mm_set1_epi32((1 << kSubpixelBits) - 1);
  // Box clamps, lanes {x0..x3, y0..y3} after packing to int16.
  const __m128i ceil_high = _mm_setr_epi16(
      static_cast<short>(p.width), static_cast<short>(p.width), static_cast<short>(p.width),
      static_cast<short>(p.width), static_cast<short>(p.height), static_cast<short>(p.height),
      static_cast<short>(p.height), static_cast<short>(p.height));
  const __m128i floor_high = _mm_sub_epi16(ceil_high, _mm_set1_epi16(1));
  const __m128i zero = _mm_setzero_si128(), minus_one = _mm_set1_epi16(-1);
  __m128 bad = _mm_setzero_ps();
  __m128i any = _mm_setzero_si128();
  auto abs = [&](__m128 v) { return _mm_andnot_ps(sign_bit, v); };
  auto snap = [&](__m128 u) {  // SnapToFixedFloat
    const __m128 f = _mm_mul_ps(u, scale);
    const __m128 rounded = _mm_add_ps(f, _mm_or_ps(_mm_and_ps(f, sign_bit), half));
    const __m128 small = _mm_cmplt_ps(abs(f), exact);
    return _mm_cvttps_epi32(_mm_or_ps(_mm_and_ps(small, rounded), _mm_andnot_ps(small, f)));
  };
  for (std::size_t i = 0; i < n4; i += 4) {
    // x0 y0 z0 x1 | y1 z1 x2 y2 | z2 x3 y3 z3 -> X, Y, Z.
    const __m128 a = _mm_loadu_ps(in + 3 * i), b = _mm_loadu_ps(in + 3 * i + 4),
                 c = _mm_loadu_ps(in + 3 * i + 8);
    bad = _mm_or_ps(bad, _mm_cmpnle_ps(abs(a), max_float));
    bad = _mm_or_ps(bad, _mm_cmpnle_ps(abs(b), max_float));
    bad = _mm_or_ps(bad, _mm_cmpnle_ps(abs(c), max_float));
    const __m128 x2y2z2x3 = _mm_shuffle_ps(b, c, _MM_SHUFFLE(1, 0, 3, 2));
    const __m128 y0z0y1z1 = _mm_shuffle_ps(a, b, _MM_SHUFFLE(1, 0, 2, 1));
    const __m128 x2y2y3z3 = _mm_shuffle_ps(b, c, _MM_SHUFFLE(3, 2, 3, 2));
    const __m128 z2z3z2z3 = _mm_shuffle_ps(c, c, _MM_SHUFFLE(3, 0, 3, 0));
    const __m128 wx = _mm_shuffle_ps(a, x2y2z2x3, _MM_SHUFFLE(3, 0, 3, 0));
    const __m128 wy = _mm_shuffle_ps(y0z0y1z1, x2y2y3z3, _MM_SHUFFLE(2, 1, 2, 0));
    const __m128 wz = _mm_shuffle_ps(y0z0y1z1, z2z3z2z3, _MM_SHUFFLE(1, 0, 3, 1));
    auto row = [&](__m128 ra, __m128 rb, __m128 rc, __m128 t) {
      return _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(ra, wx), _mm_mul_ps(rb, wy)),
                                   _mm_mul_ps(rc, wz)),
                        t);
    };
    const __m128 x = row(r0, r1, r2, t0), y = row(r3, r4, r5, t1), z = row(r6, r7, r8, t2);
    const __m128i behind = _mm_castps_si128(_mm_cmpnge_ps(z, near));
    __m128i code = _mm_or_si128(
        _mm_or_si128(_mm_and_si128(behind, near_bit),
                     _mm_and_si128(_mm_castps_si128(_mm_cmplt_ps(x, _mm_mul_ps(x_min, z))), bit1)),
        _mm_or_si128(
            _mm_or_si128(
                _mm_and_si128(_mm_castps_si128(_mm_cmpgt_ps(x, _mm_mul_ps(x_max, z))), bit2),
                _mm_and_si128(_mm_castps_si128(_mm_cmplt_ps(y, _mm_mul_ps(y_min, z))), bit3)),
            _mm_and_si128(_mm_castps_si128(_mm_cmpgt_ps(y, _mm_mul_ps(y_max, z))), bit4)));
    const __m128 iz = _mm_div_ps(one, _mm_max_ps(near, z));  // std::max(z, near) unless NaN
    __m128 xd = _mm_mul_ps(x, iz), yd = _mm_mul_ps(y, iz);
    if constexpr (kDistorted) {
      const __m128 xn = xd, yn = yd;
      const __m128 rr = _mm_add_ps(_mm_mul_ps(xn, xn), _mm_mul_ps(yn, yn));
      const __m128 radial = _mm_add_ps(
          one, _mm_mul_ps(rr, _mm_add_ps(k1, _mm_mul_ps(rr, _mm_add_ps(k2, _mm_mul_ps(rr, k3))))));
      // xn radial + 2 p1 xn yn + p2 (r2 + 2 xn xn), evaluated left to right as in ProjectScalar.
      xd = _mm_add_ps(
          _mm_add_ps(_mm_mul_ps(xn, radial), _mm_mul_ps(_mm_mul_ps(two_p1, xn), yn)),
          _mm_mul_ps(p2, _mm_add_ps(rr, _mm_mul_ps(_mm_mul_ps(two, xn), xn))));
      yd = _mm_add_ps(
          _mm_add_ps(_mm_mul_ps(yn, radial),
                     _mm_mul_ps(p1, _mm_add_ps(rr, _mm_mul_ps(_mm_mul_ps(two, yn), yn)))),
          _mm_mul_ps(_mm_mul_ps(two_p2, xn), yn));
      const __m128i outside_disc = _mm_castps_si128(_mm_cmpnle_ps(rr, disc2));
      code = _mm_or_si128(code, _mm_and_si128(_mm_or_si128(outside_disc, behind), disc_bit));
    }
    const __m128 u = _mm_add_ps(_mm_mul_ps(fx, xd), cx), v = _mm_add_ps(_mm_mul_ps(fy, yd), cy);
    const __m128 far = _mm_or_ps(_mm_cmpnle_ps(abs(u), limit), _mm_cmpnle_ps(abs(v), limit));
    code = _mm_or_si128(code, _mm_and_si128(_mm_castps_si128(far), far_bit));
    any = _mm_or_si128(any, code);
    _mm_storeu_ps(out.pixels + 2 * i, _mm_unpacklo_ps(u, v));
    _mm_storeu_ps(out.pixels + 2 * i + 4, _mm_unpackhi_ps(u, v));
    const __m128 clear = _mm_castsi128_ps(_mm_cmpeq_epi32(code, zero));  // all ones: no code
    const __m128i iu = snap(_mm_and_ps(clear, u)), iv = snap(_mm_and_ps(clear, v));
    const __m128i fixed_x = _mm_or_si128(_mm_and_si128(_mm_castps_si128(clear), iu),
                                         _mm_andnot_si128(_mm_castps_si128(clear), outside));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out.fixed + 2 * i), _mm_unpacklo_epi32(fixed_x, iv));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out.fixed + 2 * i + 4),
                     _mm_unpackhi_epi32(fixed_x, iv));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out.codes + i), code);
    // PackBox: int16 saturation keeps the order, then clamp.
    const __m128i ceils = _mm_packs_epi32(_mm_srai_epi32(_mm_add_epi32(iu, round), kSubpixelBits),
                                          _mm_srai_epi32(_mm_add_epi32(iv, round), kSubpixelBits));
    const __m128i floors = _mm_packs_epi32(_mm_srai_epi32(iu, kSubpixelBits),
                                           _mm_srai_epi32(iv, kSubpixelBits));
    const __m128i ceil_clamped = _mm_min_epi16(_mm_max_epi16(ceils, zero), ceil_high);
    const __m128i floor_negated =
        _mm_sub_epi16(zero, _mm_min_epi16(_mm_max_epi16(floors, minus_one), floor_high));
    // {cx0..cx3, cy0..cy3}, {-fx0.., -fy0..} -> per vertex {cx, cy, -fx, -fy}.
    const __m128i ceil_xy = _mm_unpacklo_epi16(ceil_clamped, _mm_unpackhi_epi64(ceil_clamped, ceil_clamped));
    const __m128i floor_xy = _mm_unpacklo_epi16(floor_negated, _mm_unpackhi_epi64(floor_negated, floor_negated));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out.boxes + i), _mm_unpacklo_epi32(ceil_xy, floor_xy));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out.boxes + i + 2), _mm_unpackhi_epi32(ceil_xy, floor_xy));
  }
  ProjectionResult rest = ProjectScalar<kDistorted>(p, in, n4, n, out);
  alignas(16) std::uint32_t lanes[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(lanes), any);
  rest.any_code |= lanes[0] | lanes[1] | lanes[2] | lanes[3];
  rest.finite = rest.finite && _mm_movemask_ps(bad) == 0;
  return rest;
}
#endif

#if MARKERLESS_SILHOUETTE_AVX2
#define MARKERLESS_AVX2_INLINE inline __attribute__((target("avx2,popcnt"), always_inline))
std::atomic<bool> avx2_allowed{true};  // silhouette_internal::AllowAvx2ForTesting
bool HasAvx2() {
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("popcnt");
  return has && avx2_allowed.load(std::memory_order_relaxed);
}

// The packed boxes (PackBox) of four vertices from their fixed-point x and y: ProjectSse2's code.
MARKERLESS_AVX2_INLINE void StoreBoxes4(__m128i iu, __m128i iv, __m128i ceil_high,
                                        __m128i floor_high, std::uint64_t* boxes) {
  const __m128i zero = _mm_setzero_si128(), minus_one = _mm_set1_epi16(-1),
                round = _mm_set1_epi32((1 << kSubpixelBits) - 1);
  const __m128i ceils = _mm_packs_epi32(_mm_srai_epi32(_mm_add_epi32(iu, round), kSubpixelBits),
                                        _mm_srai_epi32(_mm_add_epi32(iv, round), kSubpixelBits));
  const __m128i floors = _mm_packs_epi32(_mm_srai_epi32(iu, kSubpixelBits),
                                         _mm_srai_epi32(iv, kSubpixelBits));
  const __m128i ceil_clamped = _mm_min_epi16(_mm_max_epi16(ceils, zero), ceil_high);
  const __m128i floor_negated =
      _mm_sub_epi16(zero, _mm_min_epi16(_mm_max_epi16(floors, minus_one), floor_high));
  const __m128i ceil_xy = _mm_unpacklo_epi16(ceil_clamped, _mm_unpackhi_epi64(ceil_clamped, ceil_clamped));
  const __m128i floor_xy = _mm_unpacklo_epi16(floor_negated, _mm_unpackhi_epi64(floor_negated, floor_negated));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(boxes), _mm_unpacklo_epi32(ceil_xy, floor_xy));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(boxes + 2), _mm_unpackhi_epi32(ceil_xy, floor_xy));
}

// SnapToFixedFloat, eight lanes.
MARKERLESS_AVX2_INLINE __m256i SnapAvx2(__m256 w, __m256 scale, __m256 sign_bit, __m256 half,
                                        __m256 exact) {
  const __m256 f = _mm256_mul_ps(w, scale);
  const __m256 rounded = _mm256_add_ps(f, _mm256_or_ps(_mm256_and_ps(f, sign_bit), half));
  const __m256 small = _mm256_cmp_ps(_mm256_andnot_ps(sign_bit, f), exact, _CMP_LT_OS);
  return _mm256_cvttps_epi32(_mm256_or_ps(_mm256_and_ps(small, rounded), _mm256_andnot_ps(small, f)));
}

// ProjectSse2 eight vertices at a time with AVX2 (run-time dispatch): the same single-precision
// operations in the same order (no FMA), so the results are bit-identical.
template <bool kDistorted>
__attribute__((target("avx2,popcnt"))) ProjectionResult ProjectAvx2(
    const ProjectionParameters& p, const float* in, std::size_t n, const ProjectionOutput& out) {
  const std::size_t n8 = n & ~std::size_t{7};
#define splat _mm256_set1_ps
  const __m256 r0 = splat(p.r[0]), r1 = splat(p.r[1]), r2 = splat(p.r[2]), r3 = splat(p.r[3]),
               r4 = splat(p.r[4]), r5 = splat(p.r[5]), r6 = splat(p.r[6]), r7 = splat(p.r[7]),
               r8 = splat(p.r[8]), t0 = splat(p.t[0]), t1 = splat(p.t[1]), t2 = splat(p.t[2]);
  const __m256 near = splat(p.near), x_min = splat(p.x_min), x_max = splat(p.x_max),
               y_min = splat(p.y_min), y_max = splat(p.y_max);
  const __m256 fx = splat(p.fx), fy = splat(p.fy), cx = splat(p.cx), cy = splat(p.cy),
               limit = splat(p.limit);
  const __m256 k1 = splat(p.distortion[0]), k2 = splat(p.distortion[1]),
               k3 = splat(p.distortion[4]), p1 = splat(p.distortion[2]),
               two_p1 = splat(2.0f * p.distortion[2]), two_p2 = splat(2.0f * p.distortion[3]),
               p2 = splat(p.distortion[3]), disc2 = splat(p.disc2);
  const __m256 one = splat(1.0f), two = splat(2.0f), half = splat(0.5f),
               scale = splat(static_cast<float>(kOne)), exact = splat(8388608.0f),
               max_float = splat(std::numeric_limits<float>::max());
  const __m256 sign_bit = _mm256_castsi256_ps(_mm256_set1_epi32(static_cast<int>(0x80000000u)));
  const __m256i bit1 = _mm256_set1_epi32(1 << 1), bit2 = _mm256_set1_epi32(1 << 2),
                bit3 = _mm256_set1_epi32(1 << 3), bit4 = _mm256_set1_epi32(1 << 4),
                near_bit = _mm256_set1_epi32(static_cast<int>(kClipNear)),
                disc_bit = _mm256_set1_epi32(static_cast<int>(kClipDisc)),
                far_bit = _mm256_set1_epi32(static_cast<int>(kClipFar)),
                outside = _mm256_set1_epi32(kOutside), zero = _mm256_setzero_si256();
  const __m256i perm_a = _mm256_setr_epi32(0, 3, 6, 1, 4, 7, 2, 5);
  const __m256i perm_b = _mm256_setr_epi32(1, 4, 7, 2, 5, 0, 3, 6);
  const __m256i perm_c = _mm256_setr_epi32(2, 5, 0, 3, 6, 1, 4, 7);
  const __m128i ceil_high = _mm_setr_epi16(
      static_cast<short>(p.width), static_cast<short>(p.width), static_cast<short>(p.width),
      static_cast<short>(p.width), static_cast<short>(p.height), static_cast<short>(p.height),
      static_cast<short>(p.height), static_cast<short>(p.height));
  const __m128i floor_high = _mm_sub_epi16(ceil_high, _mm_set1_epi16(1));
  __m256 bad = _mm256_setzero_ps();
  __m256i any = _mm256_setzero_si256();
  for (std::size_t i = 0; i < n8; i += 8) {
    // 8 vertices x y z interleaved -> X, Y, Z (as the triangle indices in SelectTrianglesAvx2).
    const __m256 a = _mm256_loadu_ps(in + 3 * i), b = _mm256_loadu_ps(in + 3 * i + 8),
                 c = _mm256_loadu_ps(in + 3 * i + 16);
    bad = _mm256_or_ps(bad, _mm256_cmp_ps(_mm256_andnot_ps(sign_bit, a), max_float, _CMP_NLE_UQ));
    bad = _mm256_or_ps(bad, _mm256_cmp_ps(_mm256_andnot_ps(sign_bit, b), max_float, _CMP_NLE_UQ));
    bad = _mm256_or_ps(bad, _mm256_cmp_ps(_mm256_andnot_ps(sign_bit, c), max_float, _CMP_NLE_UQ));
    const __m256 wx = _mm256_permutevar8x32_ps(
        _mm256_blend_ps(_mm256_blend_ps(a, b, 0x92), c, 0x24), perm_a);
    const __m256 wy = _mm256_permutevar8x32_ps(
        _mm256_blend_ps(_mm256_blend_ps(a, b, 0x24), c, 0x49), perm_b);
    const __m256 wz = _mm256_permutevar8x32_ps(
        _mm256_blend_ps(_mm256_blend_ps(a, b, 0x49), c, 0x92), perm_c);
    const __m256 x = _mm256_add_ps(
        _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(r0, wx), _mm256_mul_ps(r1, wy)),
                      _mm256_mul_ps(r2, wz)),
        t0);
    const __m256 y = _mm256_add_ps(
        _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(r3, wx), _mm256_mul_ps(r4, wy)),
                      _mm256_mul_ps(r5, wz)),
        t1);
    const __m256 z = _mm256_add_ps(
        _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(r6, wx), _mm256_mul_ps(r7, wy)),
                      _mm256_mul_ps(r8, wz)),
        t2);
    const __m256i behind = _mm256_castps_si256(_mm256_cmp_ps(z, near, _CMP_NGE_UQ));
#define test(m, bit) _mm256_and_si256(_mm256_castps_si256(m), bit)
    __m256i code = _mm256_or_si256(
        _mm256_or_si256(_mm256_and_si256(behind, near_bit),
                        test(_mm256_cmp_ps(x, _mm256_mul_ps(x_min, z), _CMP_LT_OS), bit1)),
        _mm256_or_si256(
            _mm256_or_si256(test(_mm256_cmp_ps(x, _mm256_mul_ps(x_max, z), _CMP_GT_OS), bit2),
                            test(_mm256_cmp_ps(y, _mm256_mul_ps(y_min, z), _CMP_LT_OS), bit3)),
            test(_mm256_cmp_ps(y, _mm256_mul_ps(y_max, z), _CMP_GT_OS), bit4)));
    const __m256 iz = _mm256_div_ps(one, _mm256_max_ps(near, z));
    __m256 xd = _mm256_mul_ps(x, iz), yd = _mm256_mul_ps(y, iz);
    if constexpr (kDistorted) {
      const __m256 xn = xd, yn = yd;
      const __m256 rr = _mm256_add_ps(_mm256_mul_ps(xn, xn), _mm256_mul_ps(yn, yn));
      const __m256 radial = _mm256_add_ps(
          one, _mm256_mul_ps(
                   rr, _mm256_add_ps(k1, _mm256_mul_ps(rr, _mm256_add_ps(k2, _mm256_mul_ps(rr, k3))))));
      xd = _mm256_add_ps(
          _mm256_add_ps(_mm256_mul_ps(xn, radial), _mm256_mul_ps(_mm256_mul_ps(two_p1, xn), yn)),
          _mm256_mul_ps(p2, _mm256_add_ps(rr, _mm256_mul_ps(_mm256_mul_ps(two, xn), xn))));
      yd = _mm256_add_ps(
          _mm256_add_ps(_mm256_mul_ps(yn, radial),
                        _mm256_mul_ps(p1, _mm256_add_ps(rr, _mm256_mul_ps(_mm256_mul_ps(two, yn), yn)))),
          _mm256_mul_ps(_mm256_mul_ps(two_p2, xn), yn));
      const __m256i outside_disc = _mm256_castps_si256(_mm256_cmp_ps(rr, disc2, _CMP_NLE_UQ));
      code = _mm256_or_si256(code, _mm256_and_si256(_mm256_or_si256(outside_disc, behind), disc_bit));
    }
    const __m256 u = _mm256_add_ps(_mm256_mul_ps(fx, xd), cx),
                 v = _mm256_add_ps(_mm256_mul_ps(fy, yd), cy);
    const __m256 far =
        _mm256_or_ps(_mm256_cmp_ps(_mm256_andnot_ps(sign_bit, u), limit, _CMP_NLE_UQ),
                     _mm256_cmp_ps(_mm256_andnot_ps(sign_bit, v), limit, _CMP_NLE_UQ));
    code = _mm256_or_si256(code, _mm256_and_si256(_mm256_castps_si256(far), far_bit));
    any = _mm256_or_si256(any, code);
    // Interleave per 128-bit lane, then reorder the halves: (u0 v0 .. u3 v3), (u4 v4 .. u7 v7).
    const __m256 uv_lo = _mm256_unpacklo_ps(u, v), uv_hi = _mm256_unpackhi_ps(u, v);
    _mm256_storeu_ps(out.pixels + 2 * i, _mm256_permute2f128_ps(uv_lo, uv_hi, 0x20));
    _mm256_storeu_ps(out.pixels + 2 * i + 8, _mm256_permute2f128_ps(uv_lo, uv_hi, 0x31));
    const __m256 clear = _mm256_castsi256_ps(_mm256_cmpeq_epi32(code, zero));
    const __m256i iu = SnapAvx2(_mm256_and_ps(clear, u), scale, sign_bit, half, exact),
                  iv = SnapAvx2(_mm256_and_ps(clear, v), scale, sign_bit, half, exact);
    const __m256i fixed_x = _mm256_or_si256(_mm256_and_si256(_mm256_castps_si256(clear), iu),
                                            _mm256_andnot_si256(_mm256_castps_si256(clear), outside));
    const __m256i xy_lo = _mm256_unpacklo_epi32(fixed_x, iv), xy_hi = _mm256_unpackhi_epi32(fixed_x, iv);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.fixed + 2 * i),
                        _mm256_permute2x128_si256(xy_lo, xy_hi, 0x20));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.fixed + 2 * i + 8),
                        _mm256_permute2x128_si256(xy_lo, xy_hi, 0x31));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.codes + i), code);
    StoreBoxes4(_mm256_castsi256_si128(iu), _mm256_castsi256_si128(iv), ceil_high, floor_high,
                out.boxes + i);
    StoreBoxes4(_mm256_extracti128_si256(iu, 1), _mm256_extracti128_si256(iv, 1), ceil_high,
                floor_high, out.boxes + i + 4);
  }
  ProjectionResult rest = ProjectSse2<kDistorted>(p, in + 3 * n8, n - n8,
                                                  {out.fixed + 2 * n8, out.codes + n8,
                                                   out.pixels + 2 * n8, out.boxes + n8});
  alignas(32) std::uint32_t lanes[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(lanes), any);
  for (std::uint32_t lane : lanes) rest.any_code |= lane;
  rest.finite = rest.finite && _mm256_movemask_ps(bad) == 0;
  return rest;
#undef splat
#undef test
}
#endif

template <bool kDistorted>
ProjectionResult ProjectKernel(const ProjectionParameters& p, const float* in, std::size_t n,
                               const ProjectionOutput& out) {
#if MARKERLESS_SILHOUETTE_AVX2
  if (HasAvx2()) return ProjectAvx2<kDistorted>(p, in, n, out);
#endif
#if MARKERLESS_SILHOUETTE_SSE2
  return ProjectSse2<kDistorted>(p, in, n, out);
#else
  return ProjectScalar<kDistorted>(p, in, 0, n, out);
#endif
}

// Smallest normalised radius where r (1 + k1 r^2 + k2 r^4 + k3 r^6) stops increasing, i.e.
// 1 + 3 k1 r^2 + 5 k2 r^4 + 7 k3 r^6 <= 0; infinity if it increases up to r = 5 (as mesh_painter).
double MonotonicDistortionRadius(const std::array<double, 5>& d) {
  for (double r = 0.0; r <= 5.0; r += 1e-3) {
    const double r2 = r * r;
    if (1.0 + r2 * (3.0 * d[0] + r2 * (5.0 * d[1] + r2 * 7.0 * d[4])) <= 0.0) return r;
  }
  return std::numeric_limits<double>::infinity();
}

inline double PlaneDistance(const Eigen::Vector4d& plane, const Eigen::Vector3d& p) {
  return plane.head<3>().dot(p) + plane.w();
}

// The point where segment [a, b] meets the plane, computed from the lexicographically smaller
// end so that both triangles sharing the edge get the same bits.
Eigen::Vector3d Intersect(const Eigen::Vector4d& plane, const Eigen::Vector3d& a,
                          const Eigen::Vector3d& b) {
  const bool a_first = std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  const Eigen::Vector3d& p = a_first ? a : b;
  const Eigen::Vector3d& q = a_first ? b : a;
  const double dp = PlaneDistance(plane, p), dq = PlaneDistance(plane, q);
  const double denominator = dp - dq;
  const double t = denominator != 0.0 ? std::clamp(dp / denominator, 0.0, 1.0) : 0.0;
  return p + t * (q - p);
}

// 2D version for the image-plane box.
Eigen::Vector2d Intersect2d(int axis, double limit, const Eigen::Vector2d& a,
                            const Eigen::Vector2d& b) {
  const bool a_first = std::lexicographical_compare(a.data(), a.data() + 2, b.data(), b.data() + 2);
  const Eigen::Vector2d& p = a_first ? a : b;
  const Eigen::Vector2d& q = a_first ? b : a;
  const double denominator = q[axis] - p[axis];
  const double t = denominator != 0.0 ? std::clamp((limit - p[axis]) / denominator, 0.0, 1.0) : 0.0;
  Eigen::Vector2d out = p + t * (q - p);
  out[axis] = limit;
  return out;
}

template <typename T>
inline T Min3(T a, T b, T c) {
  return std::min(a, std::min(b, c));
}
template <typename T>
inline T Max3(T a, T b, T c) {
  return std::max(a, std::max(b, c));
}

// The edge functions of a triangle over its pixel-centre box. Edge k runs from vertex k+1 to
// k+2 (of the triangle oriented so that its interior is positive): E(p) = dx (py - y_from) -
// dy (px - x_from), inside when E > 0, or E == 0 on a top (dy == 0, dx > 0) or left (dy < 0)
// edge (triangle_rasterizer.h). value[k] = E + [top-left edge] - 1 at the box's first pixel
// centre, so a pixel is inside iff all three values are >= 0; per pixel step in x a value
// changes by step_x = -dy * kOne, per row by step_y = dx * kOne.
struct EdgeSetup {
  I64 value[3], step_x[3], step_y[3];
  int x_begin, x_end, y_begin, y_end;
};

// Boxes of width >= kSmallSpan: per row, the span [lo, hi] from each edge's crossing (estimated
// in double precision, then made exact with the integer edge functions). Rows are filled word by
// word.
__attribute__((noinline)) void RasterizeWide(EdgeSetup edges, BitMask* mask) {
  I64* value = edges.value;
  const I64* step_x = edges.step_x;
  const I64* step_y = edges.step_y;
  for (int k = 0; k < 3; ++k) value[k] += 1;  // inside iff value > 0
  double inverse_step_x[3];
  int num_lower = 0, num_upper = 0;
  int lower[3], upper[3];  // edges bounding the span from the left (step_x > 0) / right (< 0)
  bool row_test[3] = {false, false, false};  // horizontal edges: the whole row in or out
  for (int k = 0; k < 3; ++k) {
    if (step_x[k] > 0) {
      lower[num_lower++] = k;
      inverse_step_x[k] = 1.0 / static_cast<double>(step_x[k]);
    } else if (step_x[k] < 0) {
      upper[num_upper++] = k;
      inverse_step_x[k] = -1.0 / static_cast<double>(step_x[k]);
    } else {
      row_test[k] = true;
    }
  }
  const int span_max = edges.x_end - edges.x_begin;
  for (int py = edges.y_begin; py <= edges.y_end; ++py) {
    bool empty = false;
    for (int k = 0; k < 3; ++k)
      if (row_test[k] && value[k] <= 0) empty = true;
    int lo = 0, hi = span_max;
    for (int i = 0; i < num_lower && !empty; ++i) {
      // Smallest t >= 0 with V + B t > 0 (B > 0): floor(-V / B) + 1 when V <= 0.
      const int k = lower[i];
      const I64 v = value[k], b = step_x[k];
      if (v > 0) continue;
      const double estimate = static_cast<double>(-v) * inverse_step_x[k];
      I64 t = estimate >= span_max + 2 ? span_max + 2 : static_cast<I64>(estimate) + 1;
      while (t <= span_max && v + b * t <= 0) ++t;
      while (t > 0 && v + b * (t - 1) > 0) --t;
      lo = std::max(lo, static_cast<int>(std::min<I64>(t, span_max + 1)));
    }
    for (int i = 0; i < num_upper && !empty; ++i) {
      // Largest t with V + B t > 0 (B < 0): ceil(V / -B) - 1 when V > 0, else none.
      const int k = upper[i];
      const I64 v = value[k], b = step_x[k];
      if (v <= 0) {
        empty = true;
        break;
      }
      const double estimate = static_cast<double>(v) * inverse_step_x[k];
      I64 t = estimate >= span_max + 1 ? span_max + 1 : static_cast<I64>(estimate);
      while (t >= 0 && v + b * t <= 0) --t;
      while (t < span_max && v + b * (t + 1) > 0) ++t;
      hi = std::min(hi, static_cast<int>(std::min<I64>(t, span_max)));
    }
    if (!empty && lo <= hi) FillSpan(mask->Row(py), edges.x_begin + lo, edges.x_begin + hi);
    for (int k = 0; k < 3; ++k) value[k] += step_y[k];
  }
}

// Boxes 5 to kSmallSpan pixels wide: every pixel centre of the box, row by row.
__attribute__((noinline)) void RasterizeNarrow(EdgeSetup edges, BitMask* mask) {
  const int span_max = edges.x_end - edges.x_begin;
  const int word = edges.x_begin >> 6, shift = edges.x_begin & 63;
  const bool straddles = shift + span_max >= 64;
  for (int py = edges.y_begin; py <= edges.y_end; ++py) {
    I64 e0 = edges.value[0], e1 = edges.value[1], e2 = edges.value[2];
    U64 bits = 0;
    for (int t = 0; t <= span_max; ++t) {
      bits |= (static_cast<U64>(~(e0 | e1 | e2)) >> 63) << t;
      e0 += edges.step_x[0];
      e1 += edges.step_x[1];
      e2 += edges.step_x[2];
    }
    U64* row = mask->Row(py) + word;
    row[0] |= bits << shift;
    if (straddles) row[1] |= bits >> (64 - shift);
    for (int k = 0; k < 3; ++k) edges.value[k] += edges.step_y[k];
  }
}

#if defined(__GNUC__)
#define MARKERLESS_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define MARKERLESS_ALWAYS_INLINE inline
#endif

// The three edge functions of a triangle at a pixel centre o and their steps (EdgeSetup).
struct Edges {
  I64 value[3], step_x[3], step_y[3];
};

// Sets up the edges of triangle (x0, y0), (x1, y1), (x2, y2) at pixel centre (ox, oy) (all in
// 1/16384 px, |coordinate| < 2^30, so edge functions stay below 2^62). False when the triangle
// is degenerate, or culled: cull and its image winding is clockwise in (x right, y down), i.e.
// positive area below (a back face for a counter-clockwise-from-outside mesh).
MARKERLESS_ALWAYS_INLINE bool SetUpEdges(I64 x0, I64 y0, I64 x1, I64 y1, I64 x2, I64 y2, I64 ox,
                                         I64 oy, bool cull, Edges* edges) {
  // Vertices relative to o. The edge function of edge (f, t) at o is
  // E(o) = (tx - fx)(oy - fy) - (ty - fy)(ox - fx) = fx ty - fy tx in relative coordinates, and
  // the three sum to twice the signed area.
  const I64 ax = x0 - ox, ay = y0 - oy, bx = x1 - ox, by = y1 - oy, cx = x2 - ox, cy = y2 - oy;
  const I64 cross_bc = bx * cy - by * cx, cross_ca = cx * ay - cy * ax, cross_ab = ax * by - ay * bx;
  const I64 area = cross_bc + cross_ca + cross_ab;
  if (area == 0 || (cull && area > 0)) return false;
  // For a negative area (flip = -1) the inside test is applied to ~value: with
  // value = E + [top-left] - 1 of the unoriented edge, ~value = -E - [top-left], which is >= 0
  // iff -E > 0, or -E == 0 and the reversed edge is top-left (exactly one direction of an edge
  // is). So value ^ flip is EdgeSetup's value of the oriented edge; its steps are negated.
  // An edge (dx, dy) is top-left iff its key (dy, or -dx when dy == 0) is negative.
  const I64 flip = area >> 63;
  const I64 dx[3] = {cx - bx, ax - cx, bx - ax}, dy[3] = {cy - by, ay - cy, by - ay};
  const I64 cross[3] = {cross_bc, cross_ca, cross_ab};
  // Oriented steps: step_x = -dy' kOne = dy m, step_y = dx' kOne = -dx m.
  const I64 m = ((-kOne) ^ flip) - flip;
  for (int k = 0; k < 3; ++k) {
    const I64 key = dy[k] != 0 ? dy[k] : -dx[k];
    edges->value[k] = (cross[k] + static_cast<I64>(static_cast<U64>(key) >> 63) - 1) ^ flip;
    edges->step_x[k] = dy[k] * m;
    edges->step_y[k] = -dx[k] * m;
  }
  return true;
}

// Boxes at most 4 pixels wide within one mask word (nearly all triangles of a body at tracking
// resolutions): a pixel centre is inside iff the sign bit of the three values' OR is clear.
// row: the word holding the box's first pixel; shift: its bit.
MARKERLESS_ALWAYS_INLINE void FillSmallBox(const Edges& edges, int span_max, int rows, int shift,
                                           U64* row, std::size_t words_per_row) {
  I64 r0 = edges.value[0], r1 = edges.value[1], r2 = edges.value[2];
  const I64 sy0 = edges.step_y[0], sy1 = edges.step_y[1], sy2 = edges.step_y[2];
  const I64 sx0 = edges.step_x[0], sx1 = edges.step_x[1], sx2 = edges.step_x[2];
  if (span_max == 0) {
    for (int i = 0; i < rows; ++i, row += words_per_row) {
      *row |= (static_cast<U64>(~(r0 | r1 | r2)) >> 63) << shift;
      r0 += sy0;
      r1 += sy1;
      r2 += sy2;
    }
    return;
  }
  if (span_max == 1) {
    for (int i = 0; i < rows; ++i, row += words_per_row) {
      const U64 bits = (static_cast<U64>(~(r0 | r1 | r2)) >> 63) |
                       ((static_cast<U64>(~((r0 + sx0) | (r1 + sx1) | (r2 + sx2))) >> 63) << 1);
      *row |= bits << shift;
      r0 += sy0;
      r1 += sy1;
      r2 += sy2;
    }
    return;
  }
  // 3 or 4 pixels: 4 pixel centres per row, unrolled.
  const U64 row_mask = (U64{2} << span_max) - 1;  // span_max + 1 bits
  const I64 sx0_2 = 2 * sx0, sx1_2 = 2 * sx1, sx2_2 = 2 * sx2;
  for (int i = 0; i < rows; ++i, row += words_per_row) {
    const I64 a0 = r0 + sx0, a1 = r1 + sx1, a2 = r2 + sx2;
    const U64 bits = (static_cast<U64>(~(r0 | r1 | r2)) >> 63) |
                     ((static_cast<U64>(~(a0 | a1 | a2)) >> 63) << 1) |
                     ((static_cast<U64>(~((r0 + sx0_2) | (r1 + sx1_2) | (r2 + sx2_2))) >> 63) << 2) |
                     ((static_cast<U64>(~((a0 + sx0_2) | (a1 + sx1_2) | (a2 + sx2_2))) >> 63) << 3);
    *row |= (bits & row_mask) << shift;
    r0 += sy0;
    r1 += sy1;
    r2 += sy2;
  }
}

// Fills the pixel centres of a non-empty box inside the image that the triangle covers (top-left
// rule, exact integer edge functions); any box size.
__attribute__((noinline)) void RasterizeInBox(I64 x0, I64 y0, I64 x1, I64 y1, I64 x2, I64 y2,
                                              PixelBox box, bool cull, BitMask* mask) {
  Edges e;
  if (!SetUpEdges(x0, y0, x1, y1, x2, y2, static_cast<I64>(box.x_begin) << kSubpixelBits,
                  static_cast<I64>(box.y_begin) << kSubpixelBits, cull, &e)) {
    return;
  }
  const int span_max = box.x_end - box.x_begin;
  const int shift = box.x_begin & 63;
  if (span_max <= 3 && shift + span_max < 64) {
    FillSmallBox(e, span_max, box.y_end - box.y_begin + 1, shift,
                 mask->Row(box.y_begin) + (box.x_begin >> 6),
                 static_cast<std::size_t>(mask->words_per_row()));
    return;
  }
  const EdgeSetup edges{{e.value[0], e.value[1], e.value[2]},
                        {e.step_x[0], e.step_x[1], e.step_x[2]},
                        {e.step_y[0], e.step_y[1], e.step_y[2]},
                        box.x_begin,
                        box.x_end,
                        box.y_begin,
                        box.y_end};
  if (span_max >= kSmallSpan) {
    RasterizeWide(edges, mask);
  } else {
    RasterizeNarrow(edges, mask);
  }
}

// The same for a triangle of a clipped polygon's fan: computes the box first.
inline void RasterizeFixed(I64 x0, I64 y0, I64 x1, I64 y1, I64 x2, I64 y2, bool cull, int width,
                           int height, BitMask* mask) {
  // Pixel-centre bounding box, clamped to the image (ceil / floor by arithmetic shifts).
  PixelBox box;
  box.x_begin = static_cast<int>(std::max<I64>(0, (Min3(x0, x1, x2) + kOne - 1) >> kSubpixelBits));
  box.x_end = static_cast<int>(std::min<I64>(width - 1, Max3(x0, x1, x2) >> kSubpixelBits));
  if (box.x_begin > box.x_end) return;
  box.y_begin = static_cast<int>(std::max<I64>(0, (Min3(y0, y1, y2) + kOne - 1) >> kSubpixelBits));
  box.y_end = static_cast<int>(std::min<I64>(height - 1, Max3(y0, y1, y2) >> kSubpixelBits));
  if (box.y_begin > box.y_end) return;
  RasterizeInBox(x0, y0, x1, y1, x2, y2, box, cull, mask);
}

[[noreturn]] __attribute__((noinline, cold)) void ThrowBadTriangle(std::size_t t,
                                                                   const Eigen::Vector3i& tri,
                                                                   std::size_t num_vertices) {
  MARKERLESS_THROW(InvalidInputError,
                   "silhouette: triangle {} ({}, {}, {}) indexes outside the {} vertices", t,
                   tri[0], tri[1], tri[2], num_vertices);
}

// The lane-wise minimum of three vertices' packed boxes (PackBox): the triangle's pixel-centre
// box, and whether it holds a pixel centre, without branches.
MARKERLESS_ALWAYS_INLINE std::uint64_t MinBox(const std::uint64_t* boxes, std::uint32_t a,
                                              std::uint32_t b, std::uint32_t c, bool* non_empty) {
#if MARKERLESS_SILHOUETTE_SSE2
  const __m128i m = _mm_min_epi16(
      _mm_min_epi16(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(boxes + a)),
                    _mm_loadl_epi64(reinterpret_cast<const __m128i*>(boxes + b))),
      _mm_loadl_epi64(reinterpret_cast<const __m128i*>(boxes + c)));
  const __m128i differences = _mm_add_epi16(m, _mm_shufflelo_epi16(m, _MM_SHUFFLE(1, 0, 3, 2)));
  *non_empty = (_mm_movemask_epi8(_mm_cmpgt_epi16(differences, _mm_setzero_si128())) & 0xF) == 0;
  return static_cast<std::uint64_t>(_mm_cvtsi128_si64(m));
#else
  std::uint64_t m = 0;
  for (int k = 0; k < 4; ++k) {
    auto lane = [k](std::uint64_t box) { return static_cast<std::int16_t>(box >> (16 * k)); };
    m |= static_cast<std::uint64_t>(static_cast<std::uint16_t>(
             Min3(lane(boxes[a]), lane(boxes[b]), lane(boxes[c]))))
         << (16 * k);
  }
  const PixelBox box = UnpackBox(m);
  *non_empty = (box.x_begin <= box.x_end) & (box.y_begin <= box.y_end);
  return m;
#endif
}

// Pass 1 over triangles [begin, end), without data-dependent branches (the tracker renders a
// different pose every call, so per-triangle branches would be unpredictable): a triangle whose
// vertices have no clip code is kept (its index appended to kept[]) iff its pixel-centre box is
// not empty and its exact fixed-point area is non-zero and, with cull, negative (the triangles
// that SetUpEdges would not reject); with kMayClip, a triangle with a clip code is appended to
// clip_list. Both lists are written one entry past their counts (*num_kept, *num_clip).
template <bool kMayClip>
void SelectTriangles(const Eigen::Vector3i* tris, std::size_t begin, std::size_t end,
                     const std::int32_t* fixed, const std::uint64_t* boxes,
                     const std::uint32_t* codes, bool cull, std::int32_t* kept,
                     std::size_t* num_kept, std::int32_t* clip_list, std::size_t* num_clip) {
  std::size_t kept_count = *num_kept, clip_count = *num_clip;
  // cull: keep area < 0 only; else area != 0 (area < 0 or -area < 0).
  const I64 cull_mask = cull ? 0 : -1;
  for (std::size_t t = begin; t < end; ++t) {
    const std::uint32_t a = static_cast<std::uint32_t>(tris[t][0]),
                        b = static_cast<std::uint32_t>(tris[t][1]),
                        c = static_cast<std::uint32_t>(tris[t][2]);
    bool non_empty;
    MinBox(boxes, a, b, c, &non_empty);
    const I64 ax = fixed[2 * a], ay = fixed[2 * a + 1], bx = fixed[2 * b], by = fixed[2 * b + 1],
              cx = fixed[2 * c], cy = fixed[2 * c + 1];
    // Twice the signed area, exact (|coordinates| < 2^30), = SetUpEdges' sum of the crosses
    // (wrapping unsigned arithmetic: a clipped vertex's kOutside may overflow; not kept then).
    const I64 area = static_cast<I64>(static_cast<U64>(bx - ax) * static_cast<U64>(cy - ay) -
                                      static_cast<U64>(by - ay) * static_cast<U64>(cx - ax));
    const bool facing = (area | (-area & cull_mask)) < 0;
    bool keep = non_empty & facing;
    if constexpr (kMayClip) {
      const bool clip = (codes[a] | codes[b] | codes[c]) != 0;
      clip_list[clip_count] = static_cast<std::int32_t>(t);
      clip_count += clip;
      keep &= !clip;
    }
    kept[kept_count] = static_cast<std::int32_t>(t);
    kept_count += keep;
  }
  *num_kept = kept_count;
  *num_clip = clip_count;
}

// Boxes drawn in batches by pass 2 with AVX2: within kBatchBoxes[c] pixel centres (width x
// height) and one mask word, each in the first class it fits. At tracking resolutions ~70 % of
// the kept triangles of a body fit 2 x 2 and ~20 % more 4 x 4. (More classes, such as 1 x 1 or
// 4 x 8, cost the selection more than they save.)
struct BatchBox {
  int width, height;
};
constexpr BatchBox kBatchBoxes[] = {{2, 2}, {4, 4}};
constexpr int kNumBatchClasses = static_cast<int>(std::size(kBatchBoxes));

#if MARKERLESS_SILHOUETTE_AVX2
// For a byte mask m: byte j = the index of the j-th set bit of m (list compaction).
constexpr std::array<std::uint64_t, 256> MakeCompactTable() {
  std::array<std::uint64_t, 256> table{};
  for (int m = 0; m < 256; ++m) {
    int n = 0;
    for (int bit = 0; bit < 8; ++bit)
      if ((m >> bit) & 1) table[m] |= static_cast<std::uint64_t>(bit) << (8 * n++);
  }
  return table;
}
constexpr std::array<std::uint64_t, 256> kCompactTable = MakeCompactTable();
// Bit i of a 4-bit value to bit 2i.
constexpr std::uint8_t kSpread4[16] = {0x00, 0x01, 0x04, 0x05, 0x10, 0x11, 0x14, 0x15,
                                       0x40, 0x41, 0x44, 0x45, 0x50, 0x51, 0x54, 0x55};

// (x, y) of the vertices with indices v (8 lanes) as 8 x and 8 y.
MARKERLESS_AVX2_INLINE void GatherFixedAvx2(const long long* pairs, __m256i v, __m256i split,
                                            __m256i* x, __m256i* y) {
  const __m256i lo = _mm256_permutevar8x32_epi32(
      _mm256_i32gather_epi64(pairs, _mm256_castsi256_si128(v), 8), split);
  const __m256i hi = _mm256_permutevar8x32_epi32(
      _mm256_i32gather_epi64(pairs, _mm256_extracti128_si256(v, 1), 8), split);
  *x = _mm256_permute2x128_si256(lo, hi, 0x20);
  *y = _mm256_permute2x128_si256(lo, hi, 0x31);
}
// The pixel-centre box of triangles with vertex coordinates a, b, c [1/16384 px] (int32 lanes; x
// and y alike): begin = max(0, ceil min), end = min(last, floor max) (as PackBox and MinBox).
MARKERLESS_AVX2_INLINE void PixelBoxAvx2(__m256i a, __m256i b, __m256i c, __m256i last,
                                         __m256i* begin, __m256i* end) {
  const __m256i round = _mm256_set1_epi32((1 << kSubpixelBits) - 1);  // ceil by shifting
  *begin = _mm256_max_epi32(
      _mm256_srai_epi32(_mm256_add_epi32(_mm256_min_epi32(_mm256_min_epi32(a, b), c), round),
                        kSubpixelBits),
      _mm256_setzero_si256());
  *end = _mm256_min_epi32(
      _mm256_srai_epi32(_mm256_max_epi32(_mm256_max_epi32(a, b), c), kSubpixelBits), last);
}
// Appends first + j for the set bits j of `bits` to list[*count...] (writes 8 entries).
MARKERLESS_AVX2_INLINE void AppendAvx2(std::int32_t* list, std::size_t* count, unsigned bits,
                                       __m256i first) {
  const __m256i offsets =
      _mm256_cvtepu8_epi32(_mm_cvtsi64_si128(static_cast<long long>(kCompactTable[bits])));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(list + *count), _mm256_add_epi32(first, offsets));
  *count += static_cast<std::size_t>(__builtin_popcount(bits));
}

// SelectTriangles for triangles [0, 8 * (n / 8)), eight at a time with AVX2 (the same decisions:
// the box from the vertices' fixed-point coordinates, which gives PackBox's emptiness; the area
// in exact 64-bit products; a clipped vertex recognised by fixed x == kOutside). A kept triangle
// whose box is in batch class c goes to small[c] instead of kept[] (RasterizeSmallAvx2; these
// lists too are written up to 8 entries past their counts num_small[c]). Returns the number of
// triangles handled.
template <bool kMayClip>
__attribute__((target("avx2,popcnt"))) std::size_t SelectTrianglesAvx2(
    const Eigen::Vector3i* tris, std::size_t n, const std::int32_t* fixed, int width, int height,
    bool cull, std::int32_t* kept, std::size_t* num_kept,
    std::int32_t* const small[kNumBatchClasses], std::size_t num_small[kNumBatchClasses],
    std::int32_t* clip_list, std::size_t* num_clip) {
  const std::size_t n8 = n & ~std::size_t{7};
  std::size_t kept_count = *num_kept, clip_count = *num_clip;
  const int* indices = n8 ? tris->data() : nullptr;
  const long long* pairs = reinterpret_cast<const long long*>(fixed);  // (x, y) per vertex
  const __m256i perm_a = _mm256_setr_epi32(0, 3, 6, 1, 4, 7, 2, 5);
  const __m256i perm_b = _mm256_setr_epi32(1, 4, 7, 2, 5, 0, 3, 6);
  const __m256i perm_c = _mm256_setr_epi32(2, 5, 0, 3, 6, 1, 4, 7);
  const __m256i split = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
  const __m256i x_last = _mm256_set1_epi32(width - 1), y_last = _mm256_set1_epi32(height - 1);
  const __m256i outside = _mm256_set1_epi32(kOutside);
  const __m256i word_bits = _mm256_set1_epi32(64), bit_index = _mm256_set1_epi32(63);
  for (std::size_t t = 0; t < n8; t += 8) {
    // 8 triangles' indices (a b c interleaved) -> vectors of a, b, c.
    const __m256i v0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(indices + 3 * t));
    const __m256i v1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(indices + 3 * t + 8));
    const __m256i v2 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(indices + 3 * t + 16));
    const __m256i ia = _mm256_permutevar8x32_epi32(
        _mm256_blend_epi32(_mm256_blend_epi32(v0, v1, 0x92), v2, 0x24), perm_a);
    const __m256i ib = _mm256_permutevar8x32_epi32(
        _mm256_blend_epi32(_mm256_blend_epi32(v0, v1, 0x24), v2, 0x49), perm_b);
    const __m256i ic = _mm256_permutevar8x32_epi32(
        _mm256_blend_epi32(_mm256_blend_epi32(v0, v1, 0x49), v2, 0x92), perm_c);
    __m256i ax, ay, bx, by, cx, cy;
    GatherFixedAvx2(pairs, ia, split, &ax, &ay);
    GatherFixedAvx2(pairs, ib, split, &bx, &by);
    GatherFixedAvx2(pairs, ic, split, &cx, &cy);
    // Pixel-centre box; empty iff begin > end in x or y.
    __m256i x_begin, x_end, y_begin, y_end;
    PixelBoxAvx2(ax, bx, cx, x_last, &x_begin, &x_end);
    PixelBoxAvx2(ay, by, cy, y_last, &y_begin, &y_end);
    const unsigned empty = static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(
        _mm256_or_si256(_mm256_cmpgt_epi32(x_begin, x_end), _mm256_cmpgt_epi32(y_begin, y_end)))));
    // Twice the area = (bx - ax)(cy - ay) - (by - ay)(cx - ax) = p - q, 64-bit products of the
    // 32-bit differences (exact for unclipped vertices), even and odd lanes apart.
    const __m256i dbx = _mm256_sub_epi32(bx, ax), dby = _mm256_sub_epi32(by, ay),
                  dcx = _mm256_sub_epi32(cx, ax), dcy = _mm256_sub_epi32(cy, ay);
    const __m256i p_even = _mm256_mul_epi32(dbx, dcy), q_even = _mm256_mul_epi32(dby, dcx);
    const __m256i p_odd = _mm256_mul_epi32(_mm256_srli_epi64(dbx, 32), _mm256_srli_epi64(dcy, 32));
    const __m256i q_odd = _mm256_mul_epi32(_mm256_srli_epi64(dby, 32), _mm256_srli_epi64(dcx, 32));
    // cull: keep p < q (area < 0); else keep p != q.
    __m256i keep_even, keep_odd;
    if (cull) {
      keep_even = _mm256_cmpgt_epi64(q_even, p_even);
      keep_odd = _mm256_cmpgt_epi64(q_odd, p_odd);
    } else {
      const __m256i ones = _mm256_set1_epi32(-1);
      keep_even = _mm256_xor_si256(_mm256_cmpeq_epi64(q_even, p_even), ones);
      keep_odd = _mm256_xor_si256(_mm256_cmpeq_epi64(q_odd, p_odd), ones);
    }
    const unsigned facing =
        kSpread4[_mm256_movemask_pd(_mm256_castsi256_pd(keep_even))] |
        (kSpread4[_mm256_movemask_pd(_mm256_castsi256_pd(keep_odd))] << 1);
    unsigned keep = facing & ~empty & 0xFFu;
    const __m256i first = _mm256_set1_epi32(static_cast<int>(t));
    if constexpr (kMayClip) {
      const unsigned clip = static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(
          _mm256_or_si256(_mm256_or_si256(_mm256_cmpeq_epi32(ax, outside),
                                          _mm256_cmpeq_epi32(bx, outside)),
                          _mm256_cmpeq_epi32(cx, outside)))));
      keep &= ~clip;
      AppendAvx2(clip_list, &clip_count, clip, first);
    }
    // Batch class c: x_end - x_begin < width_c, y_end - y_begin < height_c and
    // x_begin % 64 + x_end - x_begin < 64 (one mask word).
    const __m256i x_extent = _mm256_sub_epi32(x_end, x_begin);
    const __m256i y_extent = _mm256_sub_epi32(y_end, y_begin);
    const __m256i in_word = _mm256_cmpgt_epi32(
        word_bits, _mm256_add_epi32(_mm256_and_si256(x_begin, bit_index), x_extent));
    for (int c = 0; c < kNumBatchClasses; ++c) {
      const __m256i fits = _mm256_and_si256(
          _mm256_and_si256(_mm256_cmpgt_epi32(_mm256_set1_epi32(kBatchBoxes[c].width), x_extent),
                           _mm256_cmpgt_epi32(_mm256_set1_epi32(kBatchBoxes[c].height), y_extent)),
          in_word);
      const unsigned in_class =
          keep & static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(fits)));
      AppendAvx2(small[c], &num_small[c], in_class, first);
      keep &= ~in_class;
    }
    AppendAvx2(kept, &kept_count, keep, first);
  }
  *num_kept = kept_count;
  *num_clip = clip_count;
  return n8;
}

// fx ty - fy tx of four (x, y) int32 pairs f and t (one per 64-bit lane), exact in int64.
MARKERLESS_AVX2_INLINE __m256i CrossAvx2(__m256i f, __m256i t) {
  return _mm256_sub_epi64(_mm256_mul_epi32(f, _mm256_srli_epi64(t, 32)),
                          _mm256_mul_epi32(_mm256_srli_epi64(f, 32), t));
}

// SetUpEdges for one edge of four triangles (one per 64-bit lane): d = (dx, dy) of the edge as
// int32 pairs, cross = its edge function at the box origin, flip = all ones where the area is
// negative.
MARKERLESS_AVX2_INLINE void EdgeAvx2(__m256i d, __m256i cross, __m256i flip, __m256i* value,
                                     __m256i* step_x, __m256i* step_y) {
  // Top-left iff key = (dy != 0 ? dy : -dx) < 0 iff the int64 dy 2^32 + ((-dx) xor 2^31) (that
  // is, dy above the biased, unsigned -dx) is < 2^31.
  const __m256i bias = _mm256_set1_epi32(static_cast<int>(0x80000000u));
  const __m256i key = _mm256_blend_epi32(
      d, _mm256_xor_si256(_mm256_sub_epi32(_mm256_setzero_si256(), d), bias), 0x55);
  const __m256i not_top_left = _mm256_cmpgt_epi64(key, _mm256_set1_epi64x(0x7FFFFFFF));
  // value = (E + [top-left] - 1) ^ flip; step_x = dy m, step_y = -dx m with m = -kOne ^ flip.
  *value = _mm256_xor_si256(_mm256_add_epi64(cross, not_top_left), flip);
  const __m256i minus_dy_one =
      _mm256_mul_epi32(_mm256_srli_epi64(d, 32), _mm256_set1_epi64x(-kOne));
  const __m256i dx_one = _mm256_mul_epi32(d, _mm256_set1_epi64x(kOne));
  *step_x = _mm256_sub_epi64(_mm256_xor_si256(minus_dy_one, flip), flip);
  *step_y = _mm256_sub_epi64(_mm256_xor_si256(dx_one, flip), flip);
}

// The complement of the sign bits (high halves) of outside[0..kWidth) (pixels x = 0.. of one
// row, four triangles; kWidth = 2 or 4): the row's covered pixels, kWidth bits per triangle,
// lane l's at kWidth * kLaneSlot[l] (lanes in order, except that for kWidth = 4 the unpacking of
// the 128-bit halves gives lanes 0, 2, 1, 3).
template <int kWidth>
constexpr int kLaneSlot[4] = {0, kWidth == 4 ? 2 : 1, kWidth == 4 ? 1 : 2, 3};
// The high halves of a and b, per 128-bit half {a lane 2h, b lane 2h, a 2h + 1, b 2h + 1}.
MARKERLESS_AVX2_INLINE __m256i HighHalvesAvx2(__m256i a, __m256i b) {
  return _mm256_blend_epi32(_mm256_srli_epi64(a, 32), b, 0xAA);
}
template <int kWidth>
MARKERLESS_AVX2_INLINE unsigned CoveredBitsAvx2(const __m256i* outside) {
  static_assert(kWidth == 2 || kWidth == 4);
  if constexpr (kWidth == 2) {
    return ~static_cast<unsigned>(
        _mm256_movemask_ps(_mm256_castsi256_ps(HighHalvesAvx2(outside[0], outside[1]))));
  } else {
    const __m256i low = HighHalvesAvx2(outside[0], outside[1]);   // x = 0, 1
    const __m256i high = HighHalvesAvx2(outside[2], outside[3]);  // x = 2, 3
    const unsigned even = static_cast<unsigned>(
        _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_unpacklo_epi64(low, high))));
    const unsigned odd = static_cast<unsigned>(
        _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_unpackhi_epi64(low, high))));
    return ~(even | odd << 8);
  }
}

// Pass 2 for the boxes of batch class c = (kWidth, kHeight) (SelectTrianglesAvx2's small[c]),
// four triangles at a time, one per 64-bit lane: SetUpEdges in the lanes, then the three values
// at kWidth x kHeight pixel centres from the box's first. The selection has rejected empty
// boxes, zero areas and (cull) back faces, so every triangle is drawn. num_small is a multiple
// of 4 (a repeated entry draws the same pixels again).
template <int kWidth, int kHeight>
__attribute__((target("avx2,popcnt"))) void RasterizeSmallAvx2(
    const Eigen::Vector3i* tris, const std::int32_t* small, std::size_t num_small,
    const std::int32_t* fixed, int width, int height, BitMask* mask) {
  if (num_small == 0) return;  // tris may be null then
  U64* const words = mask->Row(0);
  const std::size_t words_per_row = static_cast<std::size_t>(mask->words_per_row());
  const int* indices = tris->data();
  const long long* pairs = reinterpret_cast<const long long*>(fixed);  // (x, y) per vertex
  const __m256i zero = _mm256_setzero_si256();
  const __m256i last = _mm256_setr_epi32(width - 1, height - 1, width - 1, height - 1, width - 1,
                                         height - 1, width - 1, height - 1);
  for (std::size_t i = 0; i < num_small; i += 4) {
    const __m128i t = _mm_loadu_si128(reinterpret_cast<const __m128i*>(small + i));
    const __m128i first = _mm_add_epi32(_mm_add_epi32(t, t), t);  // 3 t
    const __m256i p0 = _mm256_i32gather_epi64(pairs, _mm_i32gather_epi32(indices, first, 4), 8);
    const __m256i p1 = _mm256_i32gather_epi64(pairs, _mm_i32gather_epi32(indices + 1, first, 4), 8);
    const __m256i p2 = _mm256_i32gather_epi64(pairs, _mm_i32gather_epi32(indices + 2, first, 4), 8);
    // The box as (x, y) pairs (as the selection); extent = end - begin < (kWidth, kHeight).
    __m256i begin, end;
    PixelBoxAvx2(p0, p1, p2, last, &begin, &end);
    const __m256i extent = _mm256_sub_epi32(end, begin);
    // Vertices relative to the box's first pixel centre o (SetUpEdges); edge k from vertex k+1
    // to k+2.
    const __m256i origin = _mm256_slli_epi32(begin, kSubpixelBits);
    const __m256i a = _mm256_sub_epi32(p0, origin), b = _mm256_sub_epi32(p1, origin),
                  c = _mm256_sub_epi32(p2, origin);
    const __m256i cross[3] = {CrossAvx2(b, c), CrossAvx2(c, a), CrossAvx2(a, b)};
    const __m256i d[3] = {_mm256_sub_epi32(c, b), _mm256_sub_epi32(a, c), _mm256_sub_epi32(b, a)};
    const __m256i area = _mm256_add_epi64(_mm256_add_epi64(cross[0], cross[1]), cross[2]);
    const __m256i flip = _mm256_cmpgt_epi64(zero, area);
    __m256i value[3], step_x[3], step_y[3];
    for (int k = 0; k < 3; ++k) EdgeAvx2(d[k], cross[k], flip, &value[k], &step_x[k], &step_y[k]);
    // beyond_x[x], beyond_y[y]: the sign bit (high half) set where x (y) > the box's extent.
    __m256i beyond_x[kWidth], beyond_y[kHeight];
    for (int x = 0; x < kWidth; ++x) {
      beyond_x[x] = _mm256_slli_epi64(_mm256_cmpgt_epi32(_mm256_set1_epi32(x), extent), 32);
    }
    for (int y = 0; y < kHeight; ++y) {
      beyond_y[y] = _mm256_cmpgt_epi32(_mm256_set1_epi32(y), extent);
    }
    unsigned row_bits[kHeight];
    for (int y = 0; y < kHeight; ++y) {
      // The sign bit of outside[x] is set iff pixel centre o + (x, y) is not covered or beyond
      // the box.
      __m256i outside[kWidth];
      for (int x = 0; x < kWidth; ++x) outside[x] = _mm256_or_si256(beyond_x[x], beyond_y[y]);
      for (int k = 0; k < 3; ++k) {
        __m256i v = value[k];
        for (int x = 0; x < kWidth; ++x) {
          outside[x] = _mm256_or_si256(outside[x], v);
          v = _mm256_add_epi64(v, step_x[k]);
        }
        value[k] = _mm256_add_epi64(value[k], step_y[k]);
      }
      row_bits[y] = CoveredBitsAvx2<kWidth>(outside);
    }
    alignas(32) std::int32_t box[16];  // (x, y) of begin, then of extent, per lane
    _mm256_store_si256(reinterpret_cast<__m256i*>(box), begin);
    _mm256_store_si256(reinterpret_cast<__m256i*>(box + 8), extent);
    for (int l = 0; l < 4; ++l) {
      const int x = box[2 * l], y = box[2 * l + 1], last_row = box[9 + 2 * l];
      U64* const row = words + static_cast<std::size_t>(y) * words_per_row + (x >> 6);
      const int slot = kWidth * kLaneSlot<kWidth>[l];
      // Rows beyond the box have no bits; they go to its last row (the next may not exist).
      for (int j = 0; j < kHeight; ++j) {
        row[static_cast<std::size_t>(std::min(j, last_row)) * words_per_row] |=
            static_cast<U64>((row_bits[j] >> slot) & ((1u << kWidth) - 1)) << (x & 63);
      }
    }
  }
}

// RasterizeSmallAvx2 for every batch class.
template <std::size_t... c>
void RasterizeBatchesAvx2(std::index_sequence<c...>, const Eigen::Vector3i* tris,
                          std::int32_t* const small[kNumBatchClasses],
                          const std::size_t num_small[kNumBatchClasses], const std::int32_t* fixed,
                          int width, int height, BitMask* mask) {
  (RasterizeSmallAvx2<kBatchBoxes[c].width, kBatchBoxes[c].height>(tris, small[c], num_small[c],
                                                                    fixed, width, height, mask),
   ...);
}

#endif

// Pass 2: rasterises the kept triangles (SelectTriangles; with AVX2, those not in a batch class).
void RasterizeKept(const Eigen::Vector3i* tris, const std::int32_t* kept, std::size_t num_kept,
                   const std::int32_t* fixed, const std::uint64_t* boxes, bool cull,
                   BitMask* mask) {
  U64* const words = mask->Row(0);
  const std::size_t words_per_row = static_cast<std::size_t>(mask->words_per_row());
  for (std::size_t i = 0; i < num_kept; ++i) {
    const Eigen::Vector3i& tri = tris[kept[i]];
    const std::uint32_t a = static_cast<std::uint32_t>(tri[0]),
                        b = static_cast<std::uint32_t>(tri[1]),
                        c = static_cast<std::uint32_t>(tri[2]);
    bool non_empty;
    const PixelBox box = UnpackBox(MinBox(boxes, a, b, c, &non_empty));
    const int span_max = box.x_end - box.x_begin, shift = box.x_begin & 63;
    if (span_max > 3 || shift + span_max >= 64) {
      RasterizeInBox(fixed[2 * a], fixed[2 * a + 1], fixed[2 * b], fixed[2 * b + 1], fixed[2 * c],
                     fixed[2 * c + 1], box, cull, mask);
      continue;
    }
    U64* const row = words + static_cast<std::size_t>(box.y_begin) * words_per_row + (box.x_begin >> 6);
    const int rows = box.y_end - box.y_begin + 1;
    // Skip a box whose pixels are all set already (overlapping faces; without culling, most
    // back faces).
    const U64 need = ((U64{2} << span_max) - 1) << shift;
    const U64* r = row;
    int covered_rows = 0;
    while ((*r & need) == need && ++covered_rows < rows) r += words_per_row;
    if (covered_rows == rows) continue;
    Edges edges;
    if (!SetUpEdges(fixed[2 * a], fixed[2 * a + 1], fixed[2 * b], fixed[2 * b + 1], fixed[2 * c],
                    fixed[2 * c + 1], static_cast<I64>(box.x_begin) << kSubpixelBits,
                    static_cast<I64>(box.y_begin) << kSubpixelBits, cull, &edges)) {
      continue;
    }
    FillSmallBox(edges, span_max, rows, shift, row, words_per_row);
  }
}

// Checks the triangles' vertex indices (throws for a bad one, before drawing).
void CheckIndices(std::span<const Eigen::Vector3i> triangles, std::uint32_t num_vertices) {
  const std::size_t num_triangles = triangles.size();
  const Eigen::Vector3i* tris = triangles.data();
  // Indices in one pass that vectorises (as unsigned, a negative one is too large).
  const int* indices = tris == nullptr ? nullptr : tris->data();
  // 0 <= i < n iff neither i nor n - 1 - i has its sign bit set (n < 2^31; a larger n only
  // takes the exact loop below).
  std::uint32_t bits = 0;
  const std::uint32_t last = num_vertices - 1;
  for (std::size_t i = 0; i < 3 * num_triangles; ++i) {
    const std::uint32_t index = static_cast<std::uint32_t>(indices[i]);
    bits |= index | (last - index);
  }
  if (bits >> 31) {
    for (std::size_t t = 0; t < num_triangles; ++t) {
      if (static_cast<std::uint32_t>(tris[t].maxCoeff()) >= num_vertices ||
          static_cast<std::uint32_t>(tris[t].minCoeff()) >= num_vertices)
        ThrowBadTriangle(t, tris[t], num_vertices);
    }
  }
}

}  // namespace

namespace silhouette_internal {
void AllowAvx2ForTesting([[maybe_unused]] bool allowed) {
#if MARKERLESS_SILHOUETTE_AVX2
  avx2_allowed.store(allowed, std::memory_order_relaxed);
#endif
}
}  // namespace silhouette_internal

bool IsClosedOrientedMesh(std::span<const Eigen::Vector3i> triangles) {
  std::unordered_map<U64, int> directed;
  directed.reserve(triangles.size() * 3);
  auto key = [](int a, int b) {
    return (static_cast<U64>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
  };
  for (const Eigen::Vector3i& t : triangles) {
    for (int k = 0; k < 3; ++k) {
      if (++directed[key(t[k], t[(k + 1) % 3])] > 1) return false;
    }
  }
  for (const auto& [edge, count] : directed) {
    const int a = static_cast<int>(edge >> 32), b = static_cast<int>(edge & 0xFFFFFFFFu);
    if (directed.find(key(b, a)) == directed.end()) return false;
  }
  return !triangles.empty();
}

// ---------------------------------------------------------------------------------------------
// SilhouetteRenderer

bool SilhouetteRenderOptions::Check(std::string* problem) const {
  if (!(std::isfinite(near_m) && near_m > 0.0)) {
    if (problem) *problem = fmt::format("near_m = {} must be finite and > 0", near_m);
    return false;
  }
  return true;
}

SilhouetteRenderer::SilhouetteRenderer(SilhouetteRenderOptions options) : options_(options) {
  std::string problem;
  if (!options_.Check(&problem))
    MARKERLESS_THROW(InvalidInputError, "SilhouetteRenderOptions: {}", problem);
}

void SilhouetteRenderer::SetUpCamera(const Camera& camera) {
  camera.Validate();
  if (camera.width > kMaxImageSize || camera.height > kMaxImageSize) {
    MARKERLESS_THROW(InvalidInputError,
                     "camera '{}': image size {}x{} exceeds the silhouette renderer's {}x{}",
                     camera.name, camera.width, camera.height, kMaxImageSize, kMaxImageSize);
  }
  if (!has_cached_radius_ || cached_distortion_ != camera.distortion) {
    cached_distortion_ = camera.distortion;
    monotonic_radius_ = camera.HasDistortion() ? MonotonicDistortionRadius(camera.distortion)
                                               : std::numeric_limits<double>::infinity();
    has_cached_radius_ = true;
  }
  // The planes of render/mesh_painter.cc MakeCameraView, in the same order.
  clip_planes_.clear();
  clip_planes_.emplace_back(0.0, 0.0, 1.0, -options_.near_m);  // z >= near
  const double guard = std::max(camera.width, camera.height);
  const double x_min = (-0.5 - guard - camera.cx) / camera.fx;
  const double x_max = (camera.width - 0.5 + guard - camera.cx) / camera.fx;
  const double y_min = (-0.5 - guard - camera.cy) / camera.fy;
  const double y_max = (camera.height - 0.5 + guard - camera.cy) / camera.fy;
  clip_planes_.emplace_back(1.0, 0.0, -x_min, 0.0);  // x - x_min z >= 0
  clip_planes_.emplace_back(-1.0, 0.0, x_max, 0.0);  // x_max z - x >= 0
  clip_planes_.emplace_back(0.0, 1.0, -y_min, 0.0);
  clip_planes_.emplace_back(0.0, -1.0, y_max, 0.0);
  disc_inner_radius2_ = std::numeric_limits<double>::infinity();
  if (std::isfinite(monotonic_radius_)) {
    constexpr int kSides = 16;
    const double r = 0.98 * monotonic_radius_ * std::cos(std::numbers::pi / kSides);
    for (int k = 0; k < kSides; ++k) {
      const double angle = 2.0 * std::numbers::pi * k / kSides;
      clip_planes_.emplace_back(-std::cos(angle), -std::sin(angle), r, 0.0);
    }
    // The 16-gon's inradius is r; a small margin covers float rounding of the per-vertex test.
    disc_inner_radius2_ = (r * (1.0 - 1e-5)) * (r * (1.0 - 1e-5));
  }
}

std::uint32_t SilhouetteRenderer::ProjectVertices(
    const Camera& camera, std::span<const Eigen::Vector3f> world_vertices) {
  const std::size_t n = world_vertices.size();
  fixed_.resize(2 * n);
  clip_code_.resize(n);
  pixel_.resize(2 * n);
  box_.resize(n);
  ProjectionParameters parameters;
  const Eigen::Matrix3f r = camera.cam_from_world.linear().cast<float>();
  const Eigen::Vector3f t = camera.cam_from_world.translation().cast<float>();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) parameters.r[3 * i + j] = r(i, j);
    parameters.t[i] = t[i];
  }
  parameters.near = static_cast<float>(options_.near_m);
  // Guard planes of SetUpCamera: plane 1 is (1, 0, -x_min, 0), plane 2 (-1, 0, x_max, 0), ...
  parameters.x_min = static_cast<float>(-clip_planes_[1].z());
  parameters.x_max = static_cast<float>(clip_planes_[2].z());
  parameters.y_min = static_cast<float>(-clip_planes_[3].z());
  parameters.y_max = static_cast<float>(clip_planes_[4].z());
  parameters.fx = static_cast<float>(camera.fx);
  parameters.fy = static_cast<float>(camera.fy);
  parameters.cx = static_cast<float>(camera.cx);
  parameters.cy = static_cast<float>(camera.cy);
  parameters.limit = static_cast<float>(kMaxPixelCoordinate);
  for (int i = 0; i < 5; ++i) parameters.distortion[i] = static_cast<float>(camera.distortion[i]);
  parameters.disc2 = std::isfinite(disc_inner_radius2_) ? static_cast<float>(disc_inner_radius2_)
                                                        : std::numeric_limits<float>::max();
  parameters.width = camera.width;
  parameters.height = camera.height;
  const float* in = world_vertices.empty() ? nullptr : world_vertices.data()->data();
  const ProjectionOutput out{fixed_.data(), clip_code_.data(), pixel_.data(), box_.data()};
  const ProjectionResult result = camera.HasDistortion()
                                      ? ProjectKernel<true>(parameters, in, n, out)
                                      : ProjectKernel<false>(parameters, in, n, out);
  if (!result.finite) {
    for (std::size_t i = 0; i < n; ++i) {
      if (!world_vertices[i].allFinite()) {
        MARKERLESS_THROW(InvalidInputError, "silhouette: vertex {} ({}, {}, {}) is not finite", i,
                         world_vertices[i].x(), world_vertices[i].y(), world_vertices[i].z());
      }
    }
  }
  return result.any_code;
}

int SilhouetteRenderer::ClipTriangle(const Camera& camera,
                                     std::span<const Eigen::Vector3f> world_vertices,
                                     const Eigen::Vector3i& triangle) {
  const std::uint32_t c0 = clip_code_[triangle[0]], c1 = clip_code_[triangle[1]],
                      c2 = clip_code_[triangle[2]];
  polygon_pixels_.clear();
  polygon_fixed_.clear();
  polygon_source_.clear();
  if (c0 & c1 & c2 & kClipExactPlanes) return 0;  // wholly outside one plane
  const std::uint32_t any = c0 | c1 | c2;
  polygon_.clear();
  for (int k = 0; k < 3; ++k) {
    const int v = triangle[k];
    polygon_.push_back({camera.cam_from_world * world_vertices[v].cast<double>(), v});
  }
  // Sutherland-Hodgman against the planes some vertex may be outside of. For the exact planes
  // (0..4) the mesh vertices' in/out comes from their clip codes, so that it agrees with the
  // routing; for points made by clipping and for the disc planes it is the plane distance.
  const int num_planes = static_cast<int>(clip_planes_.size());
  bool near_clipped = false;
  for (int p = 0; p < num_planes && polygon_.size() >= 3; ++p) {
    if (p < kNumExactPlanes && !(any & (1u << p))) continue;
    if (p >= kNumExactPlanes && !(any & kClipDisc) && !near_clipped) break;
    const Eigen::Vector4d& plane = clip_planes_[p];
    auto inside = [&](const ClipVertex& vertex) {
      if (p < kNumExactPlanes && vertex.vertex >= 0)
        return !(clip_code_[vertex.vertex] & (1u << p));
      return PlaneDistance(plane, vertex.position) >= 0.0;
    };
    clipped_.clear();
    const std::size_t n = polygon_.size();
    for (std::size_t i = 0; i < n; ++i) {
      const ClipVertex& current = polygon_[i];
      const ClipVertex& next = polygon_[(i + 1) % n];
      const bool in_current = inside(current), in_next = inside(next);
      if (in_current) clipped_.push_back(current);
      if (in_current != in_next)
        clipped_.push_back({Intersect(plane, current.position, next.position), -1});
    }
    std::swap(polygon_, clipped_);
    if (p == 0) near_clipped = true;
  }
  if (polygon_.size() < 3) return 0;
  // Project: mesh vertices reuse the per-vertex projection (so shared edges match exactly),
  // points made by clipping are projected in double precision.
  bool far = false;
  for (const ClipVertex& vertex : polygon_) {
    Eigen::Vector2d pixel;
    int source = -1;
    if (vertex.vertex >= 0 && !(clip_code_[vertex.vertex] & kClipFar)) {
      pixel = {pixel_[2 * vertex.vertex], pixel_[2 * vertex.vertex + 1]};
      source = vertex.vertex;
    } else {
      pixel = camera.ProjectCamPoint(vertex.position);
    }
    if (!(std::abs(pixel.x()) <= kMaxPixelCoordinate && std::abs(pixel.y()) <= kMaxPixelCoordinate))
      far = true;
    polygon_pixels_.push_back(pixel);
    polygon_source_.push_back(source);
  }
  if (far) {
    // Clip the projected polygon (straight edges in the image) to the box |u|, |v| <= limit.
    std::vector<Eigen::Vector2d>& pixels = polygon_pixels_;
    std::vector<int>& sources = polygon_source_;
    for (int side = 0; side < 4 && pixels.size() >= 3; ++side) {
      const int axis = side / 2;
      const double sign = side % 2 ? -1.0 : 1.0;  // inside: sign * coordinate <= limit
      const double limit = sign * kMaxPixelCoordinate;
      auto inside = [&](const Eigen::Vector2d& p) {
        return sign * p[axis] <= kMaxPixelCoordinate;  // false for NaN
      };
      std::vector<Eigen::Vector2d>& out_pixels = clipped_pixels_;
      std::vector<int>& out_sources = clipped_sources_;
      out_pixels.clear();
      out_sources.clear();
      const std::size_t n = pixels.size();
      for (std::size_t i = 0; i < n; ++i) {
        const bool in_current = inside(pixels[i]), in_next = inside(pixels[(i + 1) % n]);
        if (in_current) {
          out_pixels.push_back(pixels[i]);
          out_sources.push_back(sources[i]);
        }
        if (in_current != in_next && pixels[i].allFinite() && pixels[(i + 1) % n].allFinite()) {
          out_pixels.push_back(Intersect2d(axis, limit, pixels[i], pixels[(i + 1) % n]));
          out_sources.push_back(-1);
        }
      }
      pixels.swap(out_pixels);
      sources.swap(out_sources);
    }
    if (pixels.size() < 3) {
      pixels.clear();
      sources.clear();
      return 0;
    }
  }
  for (std::size_t i = 0; i < polygon_pixels_.size(); ++i) {
    const int source = polygon_source_[i];
    if (source >= 0 && !(clip_code_[source] & kClipFar)) {
      // Same snap as ProjectVertices (from the float projection).
      polygon_fixed_.push_back(SnapToFixed(pixel_[2 * source]));
      polygon_fixed_.push_back(SnapToFixed(pixel_[2 * source + 1]));
    } else {
      polygon_fixed_.push_back(SnapToFixed(polygon_pixels_[i].x()));
      polygon_fixed_.push_back(SnapToFixed(polygon_pixels_[i].y()));
    }
  }
  return static_cast<int>(polygon_pixels_.size());
}

void SilhouetteRenderer::Render(const Camera& camera,
                                std::span<const Eigen::Vector3f> world_vertices,
                                std::span<const Eigen::Vector3i> triangles, BitMask* mask) {
  RenderEach(camera, world_vertices,
             std::span<const std::span<const Eigen::Vector3i>>(&triangles, 1),
             std::span<BitMask* const>(&mask, 1));
}

bool SilhouetteRenderer::RenderEach(const Camera& camera,
                                    std::span<const Eigen::Vector3f> world_vertices,
                                    std::span<const std::span<const Eigen::Vector3i>> triangle_sets,
                                    std::span<BitMask* const> masks) {
  if (triangle_sets.size() != masks.size())
    MARKERLESS_THROW(InvalidInputError, "silhouette: {} triangle sets but {} masks",
                     triangle_sets.size(), masks.size());
  SetUpCamera(camera);
  const std::uint32_t num_vertices = static_cast<std::uint32_t>(world_vertices.size());
  for (const std::span<const Eigen::Vector3i> triangles : triangle_sets)
    CheckIndices(triangles, num_vertices);
  const std::uint32_t any_code = ProjectVertices(camera, world_vertices);
  // Culling is exact for a closed mesh only when nothing is clipped (SilhouetteRenderOptions).
  const bool cull = options_.closed_mesh && any_code == 0;
  for (std::size_t k = 0; k < triangle_sets.size(); ++k) {
    masks[k]->Resize(camera.width, camera.height);
    RasterizeProjected(camera, world_vertices, triangle_sets[k], any_code, cull, masks[k]);
  }
  return any_code == 0;
}

void SilhouetteRenderer::RasterizeProjected(const Camera& camera,
                                            std::span<const Eigen::Vector3f> world_vertices,
                                            std::span<const Eigen::Vector3i> triangles,
                                            std::uint32_t any_code, bool cull, BitMask* mask) {
  const int width = camera.width, height = camera.height;
  // Triangles wholly inside the clip volume are rasterised from the per-vertex projection in two
  // passes: a branch-free selection (most triangles at tracking resolutions hold no pixel centre
  // or face away), then the kept ones. When some vertex has a clip code, the triangles with one
  // are clipped afterwards.
  const std::size_t num_triangles = triangles.size();
  // The selection writes up to 8 entries past the counts; the AVX2 one splits kept_ into lists
  // of up to num_triangles + 8: other boxes, then one per batch class.
  const std::size_t list_size = num_triangles + 8;
  [[maybe_unused]] std::int32_t* small[kNumBatchClasses];
  [[maybe_unused]] std::size_t num_small[kNumBatchClasses] = {};
  kept_.resize((1 + kNumBatchClasses) * list_size);
  for (int c = 0; c < kNumBatchClasses; ++c) small[c] = kept_.data() + (1 + c) * list_size;
  if (any_code != 0) clip_triangles_.resize(list_size);
  std::size_t num_kept = 0, num_clip = 0, done = 0;
  auto select = [&]<bool kMayClip>() {
#if MARKERLESS_SILHOUETTE_AVX2
    if (HasAvx2()) {
      done = SelectTrianglesAvx2<kMayClip>(triangles.data(), num_triangles, fixed_.data(), width,
                                           height, cull, kept_.data(), &num_kept, small,
                                           num_small, clip_triangles_.data(), &num_clip);
    }
#endif
    SelectTriangles<kMayClip>(triangles.data(), done, num_triangles, fixed_.data(), box_.data(),
                              clip_code_.data(), cull, kept_.data(), &num_kept,
                              clip_triangles_.data(), &num_clip);
  };
  if (any_code == 0) {
    select.template operator()<false>();
  } else {
    select.template operator()<true>();
  }
#if MARKERLESS_SILHOUETTE_AVX2
  if (HasAvx2()) {
    for (int c = 0; c < kNumBatchClasses; ++c) {
      for (std::size_t& n = num_small[c]; n % 4 != 0; ++n) small[c][n] = small[c][n - 1];  // pad
    }
    RasterizeBatchesAvx2(std::make_index_sequence<kNumBatchClasses>(), triangles.data(), small,
                         num_small, fixed_.data(), width, height, mask);
  }
#endif
  RasterizeKept(triangles.data(), kept_.data(), num_kept, fixed_.data(), box_.data(), cull, mask);
  for (std::size_t i = 0; i < num_clip; ++i) {
    const int n = ClipTriangle(camera, world_vertices, triangles[clip_triangles_[i]]);
    const I64* p = polygon_fixed_.data();
    for (int k = 1; k + 1 < n; ++k) {
      RasterizeFixed(p[0], p[1], p[2 * k], p[2 * k + 1], p[2 * k + 2], p[2 * k + 3],
                     /*cull=*/false, width, height, mask);
    }
  }
}

void SilhouetteRenderer::ProjectedPolygons(const Camera& camera,
                                           std::span<const Eigen::Vector3f> world_vertices,
                                           std::span<const Eigen::Vector3i> triangles,
                                           std::vector<std::vector<Eigen::Vector2d>>* polygons) {
  SetUpCamera(camera);
  ProjectVertices(camera, world_vertices);
  polygons->assign(triangles.size(), {});
  const int num_vertices = static_cast<int>(world_vertices.size());
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const Eigen::Vector3i& tri = triangles[t];
    if (tri.minCoeff() < 0 || tri.maxCoeff() >= num_vertices) {
      MARKERLESS_THROW(InvalidInputError,
                       "silhouette: triangle {} ({}, {}, {}) indexes outside the {} vertices", t,
                       tri[0], tri[1], tri[2], num_vertices);
    }
    std::vector<Eigen::Vector2d>& polygon = (*polygons)[t];
    if (fixed_[2 * tri[0]] != kOutside && fixed_[2 * tri[1]] != kOutside &&
        fixed_[2 * tri[2]] != kOutside) {
      for (int k = 0; k < 3; ++k)
        polygon.emplace_back(pixel_[2 * tri[k]], pixel_[2 * tri[k] + 1]);
      continue;
    }
    const int n = ClipTriangle(camera, world_vertices, tri);
    polygon.assign(polygon_pixels_.begin(), polygon_pixels_.begin() + n);
  }
}

}  // namespace markerless
