#include "markerless/util/random.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

namespace markerless {
namespace {

// Random123's published known-answer vectors for Philox4x32-10 (its tests/kat_vectors).
TEST(Philox4x32, MatchesPublishedKnownAnswers) {
  struct Kat {
    std::array<std::uint32_t, 4> counter;
    std::uint32_t key0, key1;
    std::array<std::uint32_t, 4> expected;
  };
  const Kat kats[] = {
      {{0, 0, 0, 0}, 0, 0, {0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8}},
      {{0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff},
       0xffffffff,
       0xffffffff,
       {0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd}},
      {{0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344},
       0xa4093822,
       0x299f31d0,
       {0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1}},
  };
  for (const Kat& kat : kats) {
    std::array<std::uint32_t, 4> out{};
    Philox4x32(kat.counter.data(), kat.key0, kat.key1, out.data());
    EXPECT_EQ(out, kat.expected);
  }
}

// The "same seed, same bytes on any platform" contract: the first draws of two streams, computed
// once (and checked against an independent Python implementation of random.h's definitions).
// A change here changes every seeded result of the project.
TEST(RandomStream, FirstDrawsArePinned) {
  struct Pinned {
    std::uint64_t seed, stream;
    std::array<std::uint64_t, 4> bits;
    std::array<double, 4> uniform, normal;
  };
  const Pinned pinned[] = {
      {1,
       0,
       {0xe294727299672ee7ull, 0xe9d9220c6d2b9f4bull, 0xac586436c46ec5feull, 0xb4c6b0533bcdb0faull},
       {0x1.c528e4e532ce5p-1, 0x1.d3b24418da573p-1, 0x1.58b0c86d88dd8p-1, 0x1.698d60a6779b6p-1},
       {0x1.031d90def61d7p+0, 0x1.3460ca54d1027p+0, -0x1.2466acda510a9p-1, -0x1.2dcdf8b6f3cbap+0}},
      {20240611,
       0x123456789ull,
       {0x0ba1ca6ab7aced56ull, 0x947a80ca35585d69ull, 0x59e7b7e79fa2608eull, 0x04cd19052744e322ull},
       {0x1.74394d56f59dp-5, 0x1.28f501946ab0bp-1, 0x1.679edf9e7e898p-2, 0x1.33464149d138p-6},
       {-0x1.1d49e196a81d2p-1, 0x1.91a473a964445p-4, -0x1.ddc55ba701d25p-1, 0x1.569817a0950ffp+0}},
  };
  for (const Pinned& p : pinned) {
    RandomStream bits(p.seed, p.stream), uniform(p.seed, p.stream), normal(p.seed, p.stream);
    for (int i = 0; i < 4; ++i) {
      EXPECT_EQ(bits.Bits(), p.bits[i]) << "seed " << p.seed << " draw " << i;
      EXPECT_EQ(uniform.Uniform(), p.uniform[i]) << "seed " << p.seed << " draw " << i;
      EXPECT_EQ(normal.Normal(), p.normal[i]) << "seed " << p.seed << " draw " << i;
    }
  }
}

TEST(RandomStream, SameSeedAndStreamGiveSameSequence) {
  RandomStream a(7, 3), b(7, 3);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.Normal(), b.Normal());
}

TEST(RandomStream, IsSmall) { EXPECT_LE(sizeof(RandomStream), 64u); }

TEST(RandomStream, DifferentStreamsDiffer) {
  RandomStream a(7, 3), b(7, 4);
  int equal = 0;
  for (int i = 0; i < 100; ++i) equal += a.Uniform() == b.Uniform();
  EXPECT_LT(equal, 2);
}

// Streams whose ids differ by one in the particle, layer or frame field of the tracker's stream
// id (tracker.cc: frame << 32 | layer << 20 | slot), or whose seeds differ by one: the k-th draws
// of the two streams are uncorrelated, and their bits differ in half the positions on average.
TEST(RandomStream, NearbyStreamsAreUncorrelated) {
  constexpr int kPairs = 2000, kDraws = 16;
  const double n = kPairs * kDraws;
  for (const std::uint64_t step : {std::uint64_t{1}, std::uint64_t{1} << 20, std::uint64_t{1} << 32}) {
    for (const bool vary_seed : {false, true}) {
      if (vary_seed && step != 1) continue;
      double sum_xy = 0, sum_x = 0, sum_y = 0, sum_xx = 0, sum_yy = 0;
      std::int64_t differing_bits = 0;
      for (int p = 0; p < kPairs; ++p) {
        const std::uint64_t id = static_cast<std::uint64_t>(p) * 3 * step;
        RandomStream a(5, id), b(vary_seed ? 6 : 5, vary_seed ? id : id + step);
        RandomStream a_bits = a, b_bits = b;
        for (int k = 0; k < kDraws; ++k) {
          const double x = a.Uniform(), y = b.Uniform();
          sum_x += x, sum_y += y, sum_xy += x * y, sum_xx += x * x, sum_yy += y * y;
          differing_bits += std::popcount(a_bits.Bits() ^ b_bits.Bits());
        }
      }
      const double cov = sum_xy / n - (sum_x / n) * (sum_y / n);
      const double r =
          cov / std::sqrt((sum_xx / n - sum_x * sum_x / (n * n)) * (sum_yy / n - sum_y * sum_y / (n * n)));
      // r ~ N(0, 1/n) for independent streams; 5 sigma.
      EXPECT_LT(std::abs(r), 5.0 / std::sqrt(n)) << "step " << step << " seed varied " << vary_seed;
      // Differing bits per 64-bit pair: mean 32, stddev 4 per pair.
      EXPECT_NEAR(differing_bits / n, 32.0, 5.0 * 4.0 / std::sqrt(n)) << "step " << step;
    }
  }
}

// Kolmogorov-Smirnov statistic sup |F_n(x) - F(x)| of sorted samples against a CDF.
template <typename Cdf>
double KolmogorovSmirnov(std::vector<double> samples, Cdf cdf) {
  std::sort(samples.begin(), samples.end());
  const double n = samples.size();
  double d = 0.0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double f = cdf(samples[i]);
    d = std::max({d, (i + 1) / n - f, f - i / n});
  }
  return d;
}

constexpr int kSamples = 100000;
// KS critical value at significance 0.001 for n samples: 1.95 / sqrt(n).
const double kKsBound = 1.95 / std::sqrt(static_cast<double>(kSamples));

TEST(RandomStream, UniformHasUniformLaw) {
  RandomStream stream(11, 2);
  std::vector<double> u(kSamples);
  double sum = 0, sum_sq = 0;
  for (double& x : u) {
    x = stream.Uniform();
    ASSERT_GE(x, 0.0);
    ASSERT_LT(x, 1.0);
    sum += x;
    sum_sq += x * x;
  }
  const double mean = sum / kSamples, var = sum_sq / kSamples - mean * mean;
  EXPECT_NEAR(mean, 0.5, 5.0 * std::sqrt(1.0 / 12 / kSamples));
  EXPECT_NEAR(var, 1.0 / 12, 5.0 * std::sqrt(1.0 / 180 / kSamples));  // var of (U - 1/2)^2: 1/180
  EXPECT_LT(KolmogorovSmirnov(u, [](double x) { return x; }), kKsBound);
}

TEST(RandomStream, NormalHasNormalLaw) {
  RandomStream stream(11);
  std::vector<double> z(kSamples);
  double m1 = 0, m2 = 0, m4 = 0;
  for (double& x : z) {
    x = stream.Normal();
    m1 += x;
    m2 += x * x;
    m4 += x * x * x * x;
  }
  m1 /= kSamples, m2 /= kSamples, m4 /= kSamples;
  // Standard errors: mean 1/sqrt(n), E z^2 sqrt(2/n), E z^4 sqrt(96/n); 5 sigma.
  EXPECT_NEAR(m1, 0.0, 5.0 / std::sqrt(kSamples));
  EXPECT_NEAR(m2, 1.0, 5.0 * std::sqrt(2.0 / kSamples));
  EXPECT_NEAR(m4 / (m2 * m2), 3.0, 5.0 * std::sqrt(96.0 / kSamples));  // kurtosis
  EXPECT_LT(KolmogorovSmirnov(z, [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }),
            kKsBound);
  RandomStream scaled(11), unit(11);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(scaled.Normal(2.0, 0.5), 2.0 + 0.5 * unit.Normal());
}

TEST(RandomStream, UniformInRange) {
  RandomStream stream(5);
  for (int i = 0; i < 10000; ++i) {
    const double u = stream.Uniform(-2.0, 3.0);
    ASSERT_GE(u, -2.0);
    ASSERT_LT(u, 3.0);
    ASSERT_LT(stream.Index(7), 7u);
  }
}

TEST(RandomStream, IndexIsUnbiased) {
  RandomStream stream(3, 9);
  EXPECT_EQ(stream.Index(0), 0u);
  EXPECT_EQ(stream.Index(1), 0u);
  // Small n: chi-square of 70000 draws into 7 bins; 22.46 = the 0.001 quantile for 6 degrees.
  constexpr int kBins = 7, kDraws = 70000;
  std::array<int, kBins> counts{};
  for (int i = 0; i < kDraws; ++i) ++counts[stream.Index(kBins)];
  double chi2 = 0;
  for (const int c : counts) chi2 += (c - 10000.0) * (c - 10000.0) / 10000.0;
  EXPECT_LT(chi2, 22.46);
  // n = 3 2^62: 2^64 mod n = 2^62, so without the rejection the values below 2^62 would come
  // with probability 1/2 instead of 1/3 (both for "x mod n" and for the multiply-shift alone).
  const std::uint64_t n = std::uint64_t{3} << 62;
  int low = 0;
  for (int i = 0; i < 30000; ++i) {
    const std::uint64_t j = stream.Index(n);
    ASSERT_LT(j, n);
    low += j < (std::uint64_t{1} << 62);
  }
  EXPECT_NEAR(low / 30000.0, 1.0 / 3.0, 5.0 * std::sqrt(2.0 / 9.0 / 30000.0));
}

// Distance in units in the last place between two finite doubles of the same sign.
std::int64_t UlpDistance(double a, double b) {
  const auto ordered = [](double x) {
    const std::int64_t i = std::bit_cast<std::int64_t>(x);
    return i < 0 ? std::numeric_limits<std::int64_t>::min() - i : i;
  };
  const std::int64_t d = ordered(a) - ordered(b);
  return d < 0 ? -d : d;
}

TEST(PortableLog, MatchesStdLogWithinTwoUlp) {
  RandomStream stream(17);
  std::int64_t worst = 0;
  double worst_x = 0;
  const auto check = [&](double x) {
    const std::int64_t ulp = UlpDistance(PortableLog(x), std::log(x));
    if (ulp > worst) worst = ulp, worst_x = x;
  };
  // Log-uniform over the whole positive range, subnormals included.
  for (int i = 0; i < 100000; ++i) check(std::ldexp(1.0 + stream.Uniform(), -1074 + static_cast<int>(stream.Index(2098))));
  // Near 1 (where log x ~ x - 1 is smallest) and near the reduction boundary sqrt(2).
  for (int k = 1; k <= 2000; ++k) {
    check(1.0 + k * 0x1.0p-52);
    check(1.0 - k * 0x1.0p-53);
    check(1.0 + (stream.Uniform() - 0.5) * 1e-3);
    check(std::nextafter(std::sqrt(2.0), 0.0) + (k - 1000) * 0x1.0p-52);
  }
  // The arguments Normal() passes: s = u^2 + v^2 in (0, 1).
  for (int i = 0; i < 20000; ++i) check(stream.Uniform() + 0x1.0p-60);
  EXPECT_LE(worst, 2) << "at x = " << worst_x;
  EXPECT_EQ(PortableLog(1.0), 0.0);
  EXPECT_EQ(PortableLog(0.0), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(PortableLog(std::numeric_limits<double>::infinity()), std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(PortableLog(-1.0)));
  EXPECT_TRUE(std::isnan(PortableLog(std::numeric_limits<double>::quiet_NaN())));
  EXPECT_EQ(PortableLog(std::numeric_limits<double>::denorm_min()), std::log(std::numeric_limits<double>::denorm_min()));
}

}  // namespace
}  // namespace markerless
