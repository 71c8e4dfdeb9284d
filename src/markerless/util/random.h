// Explicit, seeded random streams, bit-exact on every platform.
//
// Every random draw in Markerless comes from a RandomStream made from a user seed and a stream
// id (e.g. frame, layer, particle). Streams are independent of thread scheduling, so the same
// seed gives the same result for any thread count; and every draw is defined below down to the
// bit, using only integer arithmetic and the IEEE-754 operations + - * / sqrt (correctly
// rounded by the standard), so the same (seed, stream id) gives the same bytes with any compiler,
// standard library or CPU. No draw uses <random> or libm's log/exp/sin/cos, whose algorithms
// differ between standard libraries.
//
// Generator: Philox4x32-10 (Salmon, Moraes, Dror, Shaw, "Parallel random numbers: as easy as
// 1, 2, 3", SC 2011; the generator of Random123, cuRAND and JAX), a counter-based generator:
// block b of stream s is the 128-bit output of a keyed bijection of the 128-bit counter (b, s),
//   key     = MixSeed(seed) as two 32-bit words (k0 = low half, k1 = high half),
//   counter = (c0, c1, c2, c3) = (low, high half of b; low, high half of stream_id),
//   10 rounds: (c0, c1, c2, c3) <- (hi(M1 c2) ^ c1 ^ k0, lo(M1 c2), hi(M0 c0) ^ c3 ^ k1, lo(M0 c0))
//              with 32x32 -> 64-bit products split into hi/lo halves, M0 = 0xD2511F53,
//              M1 = 0xCD9E8D57, and (k0, k1) += (0x9E3779B9, 0xBB67AE85) mod 2^32 after each
//              round but the last;
//   block b gives the 64-bit draws (c1 << 32 | c0) then (c3 << 32 | c2), b = 0, 1, 2, ...
// Why: the state is small (key, stream id, block index and one buffered block: 40 bytes, against
// 2.5 KB for std::mt19937_64) and costs nothing to set up, so the tracker can afford a fresh
// stream per particle and layer; streams of one seed never overlap (the stream id is half of the
// counter, so no two (stream, block) pairs share an input of the bijection), which a seeded
// sequential generator can only promise with high probability; Philox4x32-10 passes TestU01
// BigCrush for every key and counter pattern tried by its authors, with 3 rounds of safety
// margin; and the published known-answer vectors pin the implementation (random_test.cc).
// Period per stream: 2^65 draws.
//
// Floating point: the draws are computed in random.cc, which is compiled with -ffp-contract=off
// (util/CMakeLists.txt): GCC contracts a * b + c into one FMA by default in C++ even with
// -std=c++20 wherever the target has FMA (aarch64, x86-64 with -march=haswell), which would change
// the rounding. The results also assume double evaluation in double (FLT_EVAL_METHOD == 0, e.g.
// SSE2, not x87); random.cc checks the latter and IEEE doubles at compile time. Uniform() below is exact
// (an integer times a power of two), so it is safe inline in any translation unit.
#pragma once

#include <cstdint>

namespace markerless {

// SplitMix64 finaliser (Steele, Lea, Flood 2014; constants from Vigna's splitmix64.c): a
// bijective 64-bit mix, used to derive keys and hashes from seeds.
inline std::uint64_t MixSeed(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Philox4x32-10 on a 128-bit counter and 64-bit key, all words as above (exposed for the
// known-answer tests). Writes the 4 output words to out[0..3]; `counter` and `out` may alias.
void Philox4x32(const std::uint32_t counter[4], std::uint32_t key0, std::uint32_t key1,
                std::uint32_t out[4]);

// Natural logarithm of x, bit-exact on any IEEE-754 platform (only integer operations and
// + - * /), within about 1 ulp of the true value (random_test.cc checks it against std::log).
// Used by Normal(); exact special cases: Log(1) = 0, Log(0) = -inf, Log(+inf) = +inf, Log(x < 0 or
// NaN) = NaN. Method (the fdlibm reduction): x = 2^k m with m in (sqrt(2)/2, sqrt(2)] (exponent
// and mantissa read from the bits; subnormals first scaled by 2^54), f = m - 1 (exact), then
//   log(1 + f) = 2 atanh(s) = 2s + 2s^3/3 + 2s^5/5 + ...,  s = f / (2 + f), |s| <= 0.1716,
//              = f - hfsq + s (hfsq + R),  hfsq = f^2/2,  R = sum_{j=1..11} 2 s^(2j) / (2j + 1)
// (the identity 2s = f - f s moves the large part f into an exact term; the omitted series tail
// is < 1e-19 relative), and log x = k ln2_hi + (f - (hfsq - (s (hfsq + R) + k ln2_lo))) with
// ln 2 = ln2_hi + ln2_lo, ln2_hi having 21 trailing zero bits so that k ln2_hi is exact.
double PortableLog(double x);

class RandomStream {
 public:
  // The stream for (seed, stream_id); the same pair always gives the same sequence. Cheap (no
  // generator work until the first draw): make one per task or particle freely.
  explicit RandomStream(std::uint64_t seed, std::uint64_t stream_id = 0)
      : key_(MixSeed(seed)), stream_(stream_id) {}

  // The next 64 uniformly distributed bits (Philox block words, see the file comment).
  std::uint64_t Bits() {
    if (next_ == 2) Refill();
    return buffer_[next_++];
  }
  // Uniform in [0, 1): the top 53 bits of Bits() times 2^-53, i.e. each of the 2^53 multiples
  // of 2^-53 in [0, 1) with probability 2^-53 (exact: no rounding).
  double Uniform() { return static_cast<double>(Bits() >> 11) * 0x1.0p-53; }
  // low + (high - low) Uniform(), rounded as written (so it can equal `high` only by rounding).
  double Uniform(double low, double high);
  // Standard normal N(0, 1) by Marsaglia's polar method: u = a 2^-52 - 1, v = b 2^-52 - 1 from
  // the top 53 bits a, b of two Bits() (uniform on the multiples of 2^-52 in [-1, 1), exact);
  // s = u u + v v; pairs with s >= 1 or s == 0 are drawn again (probability 1 - pi/4); then
  // u t and v t with t = sqrt(-2 PortableLog(s) / s) are two independent N(0, 1) values: the
  // first is returned, the second by the next Normal() call (Bits/Uniform/Index calls in
  // between do not disturb it).
  double Normal();
  // mean + stddev Normal().
  double Normal(double mean, double stddev);
  // Uniform integer in [0, n) (0 for n == 0), without bias, by Lemire's multiply-shift with
  // rejection ("Fast random integer generation in an interval", 2019): x = Bits(), the 128-bit
  // product x n = hi 2^64 + lo; while lo < (2^64 mod n) draw x again; return hi. Each result j
  // then has exactly floor(2^64 / n) accepted x, so all n values are equally likely; the
  // rejection probability is below n / 2^64.
  std::uint64_t Index(std::uint64_t n);

 private:
  void Refill();  // computes block block_ into buffer_ and advances block_

  std::uint64_t key_;     // Philox key (k1 << 32 | k0)
  std::uint64_t stream_;  // counter words c2, c3
  std::uint64_t block_ = 0;  // counter words c0, c1: the next block to compute
  std::uint64_t buffer_[2] = {0, 0};
  int next_ = 2;  // next unused word of buffer_ (2: empty)
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace markerless
