#include "markerless/track/annealing.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "markerless/geometry/rotation.h"
#include "markerless/util/error.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

constexpr double kPi = std::numbers::pi;

std::vector<double> RandomEnergies(int n, double scale, std::uint64_t seed) {
  RandomStream random(seed);
  std::vector<double> energies(n);
  for (double& e : energies) e = scale * (0.2 + random.Uniform());
  return energies;
}

// ESS of the normalised weights at the solved lambda equals alpha N.
TEST(SolveAnnealingExponent, AchievesSurvivalRate) {
  for (const int n : {10, 200, 1000}) {
    for (const double alpha : {0.1, 0.25, 0.5, 0.9}) {
      for (const double scale : {1e-6, 1.0, 1e3}) {
        const std::vector<double> energies = RandomEnergies(n, scale, n * 7 + 1);
        const double lambda = SolveAnnealingExponent(energies, alpha);
        ASSERT_GT(lambda, 0.0);
        std::vector<double> weights(n);
        AnnealingWeights(energies, lambda, weights);
        double sum = 0.0;
        for (const double w : weights) sum += w;
        EXPECT_NEAR(sum, 1.0, 1e-12);
        EXPECT_NEAR(EffectiveSampleSize(weights), alpha * n, 1e-6)
            << "n " << n << " alpha " << alpha << " scale " << scale;
        // The defining equation alpha N sum w^2 = (sum w)^2 on the normalised weights.
        double sum2 = 0.0;
        for (const double w : weights) sum2 += w * w;
        EXPECT_NEAR(alpha * n * sum2, 1.0, 1e-8);
      }
    }
  }
}

TEST(SolveAnnealingExponent, LargeEnergiesDoNotOverflow) {
  // Energies around 1e6 with spread 1: exp(-lambda E) would underflow without the shift.
  std::vector<double> energies = RandomEnergies(200, 1.0, 3);
  for (double& e : energies) e += 1e6;
  const double lambda = SolveAnnealingExponent(energies, 0.5);
  ASSERT_TRUE(std::isfinite(lambda));
  std::vector<double> weights(energies.size());
  AnnealingWeights(energies, lambda, weights);
  for (const double w : weights) ASSERT_TRUE(std::isfinite(w));
  EXPECT_NEAR(EffectiveSampleSize(weights), 100.0, 1e-4);
  // Shifting all energies by a constant leaves lambda unchanged.
  std::vector<double> shifted = energies;
  for (double& e : shifted) e -= 1e6 - 5.0;
  EXPECT_NEAR(SolveAnnealingExponent(shifted, 0.5), lambda, 1e-6 * lambda);
}

TEST(SolveAnnealingExponent, AllEqualEnergiesGiveZeroAndUniformWeights) {
  const std::vector<double> energies(50, 1e6);
  const double lambda = SolveAnnealingExponent(energies, 0.5);
  EXPECT_EQ(lambda, 0.0);
  std::vector<double> weights(50);
  AnnealingWeights(energies, lambda, weights);
  for (const double w : weights) EXPECT_DOUBLE_EQ(w, 1.0 / 50);
  EXPECT_NEAR(EffectiveSampleSize(weights), 50.0, 1e-9);
}

TEST(SolveAnnealingExponent, TooManyMinimaGivesFiniteLambda) {
  // 60 of 100 particles at the minimum: ESS >= 60 > 50 for every lambda.
  std::vector<double> energies(100, 2.0);
  for (int i = 0; i < 60; ++i) energies[i] = 1.0;
  const double lambda = SolveAnnealingExponent(energies, 0.5);
  ASSERT_TRUE(std::isfinite(lambda));
  std::vector<double> weights(100);
  AnnealingWeights(energies, lambda, weights);
  EXPECT_NEAR(EffectiveSampleSize(weights), 60.0, 1e-9);
  for (int i = 60; i < 100; ++i) EXPECT_LT(weights[i], 1e-17);
}

TEST(SolveAnnealingExponent, InfiniteEnergiesGetNoWeight) {
  std::vector<double> energies = RandomEnergies(100, 1.0, 5);
  energies[3] = std::numeric_limits<double>::infinity();
  const double lambda = SolveAnnealingExponent(energies, 0.5);
  std::vector<double> weights(100);
  AnnealingWeights(energies, lambda, weights);
  EXPECT_EQ(weights[3], 0.0);
  EXPECT_NEAR(EffectiveSampleSize(weights), 50.0, 1e-6);
}

TEST(SolveAnnealingExponent, RejectsBadInput) {
  const std::vector<double> ok = {1.0, 2.0};
  EXPECT_THROW(SolveAnnealingExponent(ok, 0.0), InvalidInputError);
  EXPECT_THROW(SolveAnnealingExponent(ok, 1.5), InvalidInputError);
  EXPECT_THROW(SolveAnnealingExponent(std::vector<double>{}, 0.5), InvalidInputError);
  EXPECT_THROW(SolveAnnealingExponent(std::vector<double>{1.0, std::nan("")}, 0.5),
               InvalidInputError);
  EXPECT_EQ(SolveAnnealingExponent(ok, 1.0), 0.0);
}

TEST(SystematicResample, CountsWithinOneOfExpected) {
  RandomStream random(11);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + static_cast<int>(random.Index(300));
    std::vector<double> weights(n);
    double sum = 0.0;
    for (double& w : weights) {
      w = random.Uniform() < 0.3 ? 0.0 : std::pow(random.Uniform(), 3.0);
      sum += w;
    }
    if (sum == 0.0) weights[0] = sum = 1.0;
    for (double& w : weights) w /= sum;
    const int k = 1 + static_cast<int>(random.Index(400));
    std::vector<int> indices(k);
    SystematicResample(weights, random.Uniform(), indices);
    std::vector<int> counts(n, 0);
    for (int j = 0; j < k; ++j) {
      ASSERT_GE(indices[j], 0);
      ASSERT_LT(indices[j], n);
      if (j > 0) {
        ASSERT_GE(indices[j], indices[j - 1]);
      }
      ++counts[indices[j]];
    }
    for (int i = 0; i < n; ++i) {
      const double expected = k * weights[i];
      EXPECT_LE(std::abs(counts[i] - expected), 1.0 + 1e-9) << "particle " << i;
      if (weights[i] == 0.0) {
        EXPECT_EQ(counts[i], 0);
      }
    }
  }
}

TEST(SystematicResample, EdgeOffsetsAndBadInput) {
  const std::vector<double> weights = {0.0, 0.5, 0.0, 0.5, 0.0};
  std::vector<int> indices(4);
  SystematicResample(weights, 0.0, indices);
  EXPECT_EQ(indices, (std::vector<int>{1, 1, 3, 3}));
  SystematicResample(weights, 0.999, indices);
  EXPECT_EQ(indices, (std::vector<int>{1, 1, 3, 3}));
  EXPECT_THROW(SystematicResample(weights, 1.0, indices), InvalidInputError);
  EXPECT_THROW(SystematicResample(std::vector<double>{0.0, 0.0}, 0.5, indices), InvalidInputError);
  EXPECT_THROW(SystematicResample(std::vector<double>{-1.0, 2.0}, 0.5, indices),
               InvalidInputError);
}

TEST(ReflectIntoLimits, StaysInsideAndIsSymmetric) {
  RandomStream random(2);
  for (int trial = 0; trial < 10000; ++trial) {
    const double low = random.Uniform(-3.0, 1.0);
    const double high = low + random.Uniform(0.01, 3.0);
    const double value = random.Uniform(-20.0, 20.0);
    const double r = ReflectIntoLimits(value, low, high);
    ASSERT_GE(r, low);
    ASSERT_LE(r, high);
    if (value >= low && value <= high) {
      ASSERT_EQ(r, value);
    }
    // Mirror symmetry about each bound: low - d -> low + d, high + d -> high - d.
    const double d = random.Uniform(0.0, high - low);
    EXPECT_NEAR(ReflectIntoLimits(low - d, low, high), low + d, 1e-12);
    EXPECT_NEAR(ReflectIntoLimits(high + d, low, high), high - d, 1e-12);
    // Periodicity 2 (high - low).
    EXPECT_NEAR(ReflectIntoLimits(value + 2.0 * (high - low), low, high), r, 1e-9);
  }
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(ReflectIntoLimits(-5.0, -inf, inf), -5.0);
  EXPECT_EQ(ReflectIntoLimits(-5.0, -1.0, inf), 3.0);
  EXPECT_EQ(ReflectIntoLimits(7.0, -inf, 2.0), -3.0);
  EXPECT_EQ(ReflectIntoLimits(1.5, 1.0, 1.0), 1.0);
}

// A Gaussian step reflected at a bound keeps a smooth density: no pile at the bound.
TEST(ReflectIntoLimits, DoesNotPileUpAtTheBound) {
  RandomStream random(3);
  int at_bound = 0, near_bound = 0;
  for (int i = 0; i < 100000; ++i) {
    const double r = ReflectIntoLimits(random.Normal(0.0, 0.5), 0.0, 1.0);
    if (r == 0.0) ++at_bound;
    if (r < 0.01) ++near_bound;
  }
  EXPECT_EQ(at_bound, 0);
  // Density near 0 is about 2 * N(0; 0, 0.5) = 1.6 per unit: ~1600 in [0, 0.01).
  EXPECT_GT(near_bound, 1200);
  EXPECT_LT(near_bound, 2000);
}

TEST(CircularMean, HandlesTheWrapAtPi) {
  // Angles straddling +-pi average to pi, not 0.
  const std::vector<double> angles = {kPi - 0.1, -kPi + 0.1, kPi - 0.05, -kPi + 0.05};
  const std::vector<double> weights = {0.25, 0.25, 0.25, 0.25};
  EXPECT_NEAR(std::abs(CircularMean(angles, weights)), kPi, 1e-12);
  const std::vector<double> skewed = {kPi - 0.1, -kPi + 0.3};
  const std::vector<double> w2 = {0.5, 0.5};
  EXPECT_NEAR(CircularMean(skewed, w2), -kPi + 0.1, 1e-12);
  // Away from the wrap it agrees with the weighted arithmetic mean for small spreads.
  const std::vector<double> near_zero = {0.1, 0.2, 0.3};
  const std::vector<double> w3 = {0.2, 0.3, 0.5};
  EXPECT_NEAR(CircularMean(near_zero, w3), 0.23, 1e-3);
  const double result = CircularMean(skewed, w2);
  EXPECT_GT(result, -kPi);
  EXPECT_LE(result, kPi);
}

TEST(QuaternionMean, AveragesRotationsAtTheWrap) {
  // Rotations about Y by angles straddling +-pi (and with random quaternion signs).
  RandomStream random(4);
  std::vector<Eigen::Quaterniond> rotations;
  std::vector<double> weights;
  for (int i = 0; i < 40; ++i) {
    const double angle = WrapAngle(kPi + random.Uniform(-0.2, 0.2));
    Eigen::Quaterniond q(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()));
    if (random.Uniform() < 0.5) q.coeffs() = -q.coeffs();
    rotations.push_back(q);
    weights.push_back(1.0 / 40);
  }
  const Eigen::Quaterniond mean = QuaternionMean(rotations, weights);
  const double expected = CircularMean(
      [&] {
        std::vector<double> a;
        for (const auto& q : rotations) {
          const Eigen::AngleAxisd aa(q);
          a.push_back(WrapAngle(aa.angle() * (aa.axis().y() > 0 ? 1.0 : -1.0)));
        }
        return a;
      }(),
      weights);
  const Eigen::Matrix3d expected_rotation = AxisRotation(Axis::kY, expected);
  EXPECT_LT(RotationAngleBetween(mean.toRotationMatrix(), expected_rotation), 2e-3);
  EXPECT_GT(mean.coeffs().dot(rotations[0].coeffs()), 0.0);  // sign-aligned with the first
}

TEST(QuaternionMean, WeightedMeanOfTwoRotationsIsTheSlerpMidpoint) {
  const Eigen::Quaterniond a(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  const Eigen::Quaterniond b(Eigen::AngleAxisd(1.1, Eigen::Vector3d(-1, 0, 2).normalized()));
  const std::vector<Eigen::Quaterniond> rotations = {a, Eigen::Quaterniond(-b.coeffs())};
  const std::vector<double> weights = {0.5, 0.5};
  const Eigen::Quaterniond mean = QuaternionMean(rotations, weights);
  EXPECT_LT(mean.angularDistance(a.slerp(0.5, b)), 1e-9);
  // A single dominant weight returns that rotation.
  const std::vector<double> one = {1.0, 0.0};
  EXPECT_LT(QuaternionMean(rotations, one).angularDistance(a), 1e-12);
}

}  // namespace
}  // namespace markerless
