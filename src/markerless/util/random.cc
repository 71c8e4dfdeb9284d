// The draws of random.h. This file is compiled with -ffp-contract=off (util/CMakeLists.txt): the
// floating-point expressions below must be rounded operation by operation, as written.
#include "markerless/util/random.h"

#include <bit>
#include <cfloat>
#include <cmath>
#include <limits>

namespace markerless {

static_assert(std::numeric_limits<double>::is_iec559, "random.h needs IEEE-754 doubles");
#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD != 0
#error "random.h needs FLT_EVAL_METHOD == 0 (double arithmetic rounded to double, e.g. SSE2)"
#endif

namespace {

constexpr std::uint32_t kPhiloxM0 = 0xD2511F53u;
constexpr std::uint32_t kPhiloxM1 = 0xCD9E8D57u;
constexpr std::uint32_t kPhiloxW0 = 0x9E3779B9u;  // golden ratio
constexpr std::uint32_t kPhiloxW1 = 0xBB67AE85u;  // sqrt(3) - 1

// hi:lo = a * b, 64 x 64 -> 128 bits, from four 32 x 32 -> 64-bit products (portable, exact).
void Multiply128(std::uint64_t a, std::uint64_t b, std::uint64_t* hi, std::uint64_t* lo) {
  const std::uint64_t a0 = a & 0xFFFFFFFFu, a1 = a >> 32, b0 = b & 0xFFFFFFFFu, b1 = b >> 32;
  const std::uint64_t p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0, p11 = a1 * b1;
  // middle = the 2^32 column plus the carry out of the low column (< 3 * 2^32: no overflow).
  const std::uint64_t middle = (p00 >> 32) + (p01 & 0xFFFFFFFFu) + (p10 & 0xFFFFFFFFu);
  *lo = (middle << 32) | (p00 & 0xFFFFFFFFu);
  *hi = p11 + (p01 >> 32) + (p10 >> 32) + (middle >> 32);
}

}  // namespace

void Philox4x32(const std::uint32_t counter[4], std::uint32_t key0, std::uint32_t key1,
                std::uint32_t out[4]) {
  std::uint32_t c0 = counter[0], c1 = counter[1], c2 = counter[2], c3 = counter[3];
  for (int round = 0; round < 10; ++round) {
    if (round > 0) {
      key0 += kPhiloxW0;
      key1 += kPhiloxW1;
    }
    const std::uint64_t p0 = static_cast<std::uint64_t>(kPhiloxM0) * c0;
    const std::uint64_t p1 = static_cast<std::uint64_t>(kPhiloxM1) * c2;
    const std::uint32_t n0 = static_cast<std::uint32_t>(p1 >> 32) ^ c1 ^ key0;
    const std::uint32_t n1 = static_cast<std::uint32_t>(p1);
    const std::uint32_t n2 = static_cast<std::uint32_t>(p0 >> 32) ^ c3 ^ key1;
    const std::uint32_t n3 = static_cast<std::uint32_t>(p0);
    c0 = n0;
    c1 = n1;
    c2 = n2;
    c3 = n3;
  }
  out[0] = c0;
  out[1] = c1;
  out[2] = c2;
  out[3] = c3;
}

double PortableLog(double x) {
  // ln 2 = kLn2Hi + kLn2Lo; kLn2Hi has 21 trailing zero bits, so k kLn2Hi is exact for |k| < 2^21.
  constexpr double kLn2Hi = 0x1.62e42fee00000p-1;
  constexpr double kLn2Lo = 0x1.a39ef35793c76p-33;
  constexpr double kSqrt2 = 0x1.6a09e667f3bcdp+0;  // sqrt(2) rounded to nearest
  // 2 / (2j + 1), j = 1..11, each rounded once to nearest (compile-time IEEE division).
  constexpr double kC[11] = {2.0 / 3,  2.0 / 5,  2.0 / 7,  2.0 / 9,  2.0 / 11, 2.0 / 13,
                             2.0 / 15, 2.0 / 17, 2.0 / 19, 2.0 / 21, 2.0 / 23};
  if (!(x > 0.0)) return x == 0.0 ? -std::numeric_limits<double>::infinity()
                                  : std::numeric_limits<double>::quiet_NaN();
  if (x == std::numeric_limits<double>::infinity()) return x;
  int k = 0;
  if (x < DBL_MIN) {  // subnormal: scale into the normal range (exact)
    x *= 0x1.0p54;
    k = -54;
  }
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(x);
  k += static_cast<int>(bits >> 52) - 1023;  // sign bit is 0
  double m = std::bit_cast<double>((bits & 0x000FFFFFFFFFFFFFull) | 0x3FF0000000000000ull);  // [1, 2)
  if (m > kSqrt2) {
    m *= 0.5;  // exact
    ++k;
  }
  const double f = m - 1.0;  // exact (Sterbenz: m in [1/2, 2])
  const double s = f / (2.0 + f);
  const double z = s * s;
  double r = kC[10];
  for (int j = 9; j >= 0; --j) r = kC[j] + z * r;
  r = z * r;
  const double hfsq = 0.5 * f * f;
  const double dk = static_cast<double>(k);
  return dk * kLn2Hi + (f - (hfsq - (s * (hfsq + r) + dk * kLn2Lo)));
}

void RandomStream::Refill() {
  const std::uint32_t counter[4] = {
      static_cast<std::uint32_t>(block_), static_cast<std::uint32_t>(block_ >> 32),
      static_cast<std::uint32_t>(stream_), static_cast<std::uint32_t>(stream_ >> 32)};
  std::uint32_t out[4];
  Philox4x32(counter, static_cast<std::uint32_t>(key_), static_cast<std::uint32_t>(key_ >> 32), out);
  buffer_[0] = (static_cast<std::uint64_t>(out[1]) << 32) | out[0];
  buffer_[1] = (static_cast<std::uint64_t>(out[3]) << 32) | out[2];
  ++block_;
  next_ = 0;
}

double RandomStream::Uniform(double low, double high) { return low + (high - low) * Uniform(); }

double RandomStream::Normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u, v, s;
  do {
    // a 2^-52 - 1 for a the top 53 bits: exact (a multiple of 2^-52 of magnitude <= 1).
    u = static_cast<double>(static_cast<std::int64_t>(Bits() >> 11) - (std::int64_t{1} << 52)) *
        0x1.0p-52;
    v = static_cast<double>(static_cast<std::int64_t>(Bits() >> 11) - (std::int64_t{1} << 52)) *
        0x1.0p-52;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  // (u, v) is uniform in the unit disc, so s is uniform in (0, 1) and independent of the angle;
  // sqrt(-2 ln s) has the Rayleigh law, and (u, v) / sqrt(s) is the unit vector of the angle.
  const double t = std::sqrt(-2.0 * PortableLog(s) / s);
  spare_ = v * t;
  has_spare_ = true;
  return u * t;
}

double RandomStream::Normal(double mean, double stddev) { return mean + stddev * Normal(); }

std::uint64_t RandomStream::Index(std::uint64_t n) {
  if (n == 0) return 0;
  std::uint64_t hi, lo;
  Multiply128(Bits(), n, &hi, &lo);
  if (lo < n) {
    const std::uint64_t threshold = (0 - n) % n;  // (2^64 - n) mod n = 2^64 mod n
    while (lo < threshold) Multiply128(Bits(), n, &hi, &lo);
  }
  return hi;
}

}  // namespace markerless
