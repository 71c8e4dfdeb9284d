#include "markerless/track/annealing.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "markerless/geometry/rotation.h"
#include "markerless/util/error.h"

namespace markerless {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// ESS(lambda) = (sum w)^2 / sum w^2 with w_i = exp(-lambda d_i), d_i = E_i - E_min >= 0 (finite
// energies only; +inf energies have weight 0 for lambda > 0).
double EssOfShifted(std::span<const double> energies, double e_min, double lambda) {
  double s1 = 0.0, s2 = 0.0;
  for (const double e : energies) {
    if (e == kInf) continue;
    const double w = std::exp(-lambda * (e - e_min));
    s1 += w;
    s2 += w * w;
  }
  return s2 > 0.0 ? s1 * s1 / s2 : 0.0;
}

}  // namespace

double SolveAnnealingExponent(std::span<const double> energies, double survival_rate) {
  MARKERLESS_CHECK(!energies.empty(), "no energies to anneal");
  MARKERLESS_CHECK(survival_rate > 0.0 && survival_rate <= 1.0,
                   "survival rate {} outside (0, 1]", survival_rate);
  double e_min = kInf;
  for (std::size_t i = 0; i < energies.size(); ++i) {
    const double e = energies[i];
    MARKERLESS_CHECK(!std::isnan(e) && e != -kInf, "energy {} of particle {} is not valid", e, i);
    e_min = std::min(e_min, e);
  }
  const double n = static_cast<double>(energies.size());
  const double target = survival_rate * n;
  if (e_min == kInf || survival_rate == 1.0 || energies.size() == 1) return 0.0;

  // d_max: largest shifted finite energy; d_min_positive: smallest positive one; k: minima.
  double d_max = 0.0, d_min_positive = kInf, finite = 0.0, k = 0.0;
  for (const double e : energies) {
    if (e == kInf) continue;
    const double d = e - e_min;
    finite += 1.0;
    if (d == 0.0) {
      k += 1.0;
    } else {
      d_max = std::max(d_max, d);
      d_min_positive = std::min(d_min_positive, d);
    }
  }
  if (d_max == 0.0) return 0.0;                 // all (finite) energies equal: any lambda works
  if (finite <= target) return 0.0;             // even lambda = 0 is at or below the target
  if (k >= target) return 40.0 / d_min_positive;  // ESS never reaches the target: weights ~ 0

  // Bracket in log(lambda): at lambda d_max = 1e-12 every w ~ 1 (ESS ~ finite > target); at
  // lambda d_min_positive = 800 every non-minimal w underflows to 0 (ESS = k < target).
  double lo = std::log(1e-12 / d_max);
  double hi = std::log(800.0 / d_min_positive);
  if (EssOfShifted(energies, e_min, std::exp(lo)) <= target) return std::exp(lo);
  for (int step = 0; step < 200; ++step) {
    const double mid = 0.5 * (lo + hi);
    const double ess = EssOfShifted(energies, e_min, std::exp(mid));
    if (std::abs(ess - target) <= 1e-12 * target) return std::exp(mid);
    if (ess > target) {
      lo = mid;
    } else {
      hi = mid;
    }
    if (hi - lo < 1e-15) break;
  }
  return std::exp(0.5 * (lo + hi));
}

void AnnealingWeights(std::span<const double> energies, double lambda, std::span<double> weights) {
  MARKERLESS_CHECK(weights.size() == energies.size(), "{} weights for {} energies", weights.size(),
                   energies.size());
  MARKERLESS_CHECK(lambda >= 0.0 && std::isfinite(lambda), "annealing exponent {} is not valid",
                   lambda);
  if (energies.empty()) return;
  double e_min = kInf;
  for (const double e : energies) e_min = std::min(e_min, e);
  double sum = 0.0;
  for (std::size_t i = 0; i < energies.size(); ++i) {
    weights[i] = (energies[i] == kInf) ? 0.0 : std::exp(-lambda * (energies[i] - e_min));
    sum += weights[i];
  }
  if (sum == 0.0) {  // every energy +inf: nothing to prefer
    std::fill(weights.begin(), weights.end(), 1.0 / static_cast<double>(weights.size()));
    return;
  }
  for (double& w : weights) w /= sum;
}

double EffectiveSampleSize(std::span<const double> weights) {
  double s1 = 0.0, s2 = 0.0;
  for (const double w : weights) {
    s1 += w;
    s2 += w * w;
  }
  return s2 > 0.0 ? s1 * s1 / s2 : 0.0;
}

void SystematicResample(std::span<const double> normalised_weights, double u,
                        std::span<int> indices) {
  MARKERLESS_CHECK(!normalised_weights.empty(), "no weights to resample");
  MARKERLESS_CHECK(u >= 0.0 && u < 1.0, "systematic resampling offset {} outside [0, 1)", u);
  double total = 0.0;
  int last_positive = -1;
  for (std::size_t i = 0; i < normalised_weights.size(); ++i) {
    const double w = normalised_weights[i];
    MARKERLESS_CHECK(std::isfinite(w) && w >= 0.0, "weight {} of particle {} is not valid", w, i);
    total += w;
    if (w > 0.0) last_positive = static_cast<int>(i);
  }
  MARKERLESS_CHECK(last_positive >= 0, "every weight is zero");
  const double count = static_cast<double>(indices.size());
  int i = 0;
  double cumulative = normalised_weights[0];  // c_i = w_0 + ... + w_i
  for (std::size_t k = 0; k < indices.size(); ++k) {
    const double position = (static_cast<double>(k) + u) / count * total;
    // Advance to the interval [c_{i-1}, c_i) holding the position; never past the last
    // positive weight (guards rounding of the cumulative sum near its end).
    while (i < last_positive && (cumulative <= position || normalised_weights[i] == 0.0)) {
      ++i;
      cumulative += normalised_weights[i];
    }
    indices[k] = i;
  }
}

double ReflectIntoLimits(double value, double low, double high) {
  assert(low <= high);
  if (!std::isfinite(value)) return value;
  const bool has_low = low > -kInf, has_high = high < kInf;
  if (has_low && has_high) {
    const double range = high - low;
    if (range <= 0.0) return low;
    if (value >= low && value <= high) return value;
    // Unfold onto the period 2 range: t in [0, 2 range), mirrored on its second half.
    double t = std::fmod(value - low, 2.0 * range);
    if (t < 0.0) t += 2.0 * range;
    if (t > range) t = 2.0 * range - t;
    return std::clamp(low + t, low, high);  // clamp only guards the last ulp of rounding
  }
  if (has_low && value < low) return low + (low - value);
  if (has_high && value > high) return high - (value - high);
  return value;
}

double CircularMean(std::span<const double> angles, std::span<const double> weights) {
  MARKERLESS_CHECK(angles.size() == weights.size(), "{} angles but {} weights", angles.size(),
                   weights.size());
  double s = 0.0, c = 0.0;
  for (std::size_t i = 0; i < angles.size(); ++i) {
    s += weights[i] * std::sin(angles[i]);
    c += weights[i] * std::cos(angles[i]);
  }
  if (std::hypot(s, c) < 1e-300) return 0.0;
  return WrapAngle(std::atan2(s, c));
}

Eigen::Quaterniond QuaternionMean(std::span<const Eigen::Quaterniond> rotations,
                                  std::span<const double> weights) {
  MARKERLESS_CHECK(!rotations.empty(), "no rotations to average");
  MARKERLESS_CHECK(rotations.size() == weights.size(), "{} rotations but {} weights",
                   rotations.size(), weights.size());
  // M = sum_i w_i q_i q_i^T over the unit 4-vectors (x, y, z, w); q q^T is sign-free.
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  for (std::size_t i = 0; i < rotations.size(); ++i) {
    const Eigen::Vector4d q = rotations[i].normalized().coeffs();
    m.noalias() += weights[i] * (q * q.transpose());
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> solver(m);
  Eigen::Vector4d mean = solver.eigenvectors().col(3);  // largest eigenvalue (ascending order)
  if (mean.dot(rotations[0].coeffs()) < 0.0) mean = -mean;
  Eigen::Quaterniond result;
  result.coeffs() = mean.normalized();
  return result;
}

}  // namespace markerless
