// The math of one annealing layer (Deutscher & Reid's annealed particle filter): the exponent
// that gives a chosen survival rate, normalised weights, effective sample size, systematic
// resampling, reflection into joint limits and the averages of angles and rotations.
//
// Conventions: energies are dimensionless (E >= 0, lower is better); weights w_i = exp(-lambda
// E_i) normalised to sum 1; angles in radians. Nothing here allocates except QuaternionMean's
// fixed-size 4x4 eigen-solve (on the stack).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <span>

namespace markerless {

// The annealing exponent lambda >= 0 for which the weights w_i = exp(-lambda (E_i - E_min))
// have effective sample size
//   ESS(lambda) = (sum_i w_i)^2 / sum_i w_i^2 = survival_rate * N,
// i.e. alpha N sum w_i^2 = (sum w_i)^2 (shifting by E_min keeps every w_i in (0, 1] with the
// minimum at 1, so nothing overflows; lambda is unchanged by the shift). ESS falls monotonically
// from N at lambda = 0 to k (the number of particles at the minimum energy) as lambda -> inf, and
// is solved by bisection on log(lambda) to a relative ESS error below 1e-12 (at most 200 steps).
// Special cases: all energies equal, survival_rate == 1 or N == 1 -> 0; k >= survival_rate * N
// (no finite solution) -> the lambda at which every non-minimal weight is below 1e-18 of the
// minimum's (40 / (smallest positive E_i - E_min)). +inf energies get weight 0 for lambda > 0
// and are ignored when solving. InvalidInputError for an empty span, a NaN or -inf energy or
// survival_rate outside (0, 1].
double SolveAnnealingExponent(std::span<const double> energies, double survival_rate);

// Normalised weights w_i = exp(-lambda (E_i - E_min)) / sum_j exp(-lambda (E_j - E_min));
// +inf energies get 0 (all +inf: uniform). weights.size() must equal energies.size().
void AnnealingWeights(std::span<const double> energies, double lambda, std::span<double> weights);

// (sum w)^2 / sum w^2 of non-negative weights (need not be normalised); 0 when all are zero.
double EffectiveSampleSize(std::span<const double> weights);

// Systematic resampling: with K = indices.size(), the K positions p_k = (k + u) / K, k < K, on
// [0, 1) (one uniform u in [0, 1) shared by all) select indices[k] = the i whose cumulative
// weight interval [c_{i-1}, c_i) holds p_k * c_N (c_N = sum of the weights, so slightly
// unnormalised weights are fine). Particle i is drawn floor(K w_i) or ceil(K w_i) times, never a
// zero-weight one; indices come out non-decreasing. InvalidInputError when the weights are empty,
// negative, not finite or all zero, or u is outside [0, 1).
void SystematicResample(std::span<const double> normalised_weights, double u,
                        std::span<int> indices);

// Reflects a value into [low, high] as a mirror would, repeatedly: low - d -> low + d,
// high + d -> high - d (period 2 (high - low) for values far outside). An infinite bound leaves
// that side untouched; low == high gives low. Keeps a Gaussian step symmetric at a bound instead
// of piling particles on it (as clamping would). Requires low <= high.
double ReflectIntoLimits(double value, double low, double high);

// Weighted circular mean of angles [rad]: atan2(sum w_i sin a_i, sum w_i cos a_i), in
// (-pi, pi]; 0 when the weighted resultant vanishes. Sizes must match.
double CircularMean(std::span<const double> angles, std::span<const double> weights);

// Weighted mean rotation: the unit quaternion maximising sum_i w_i (q . q_i)^2, i.e. the principal
// eigenvector of sum_i w_i q_i q_i^T (Markley et al. 2007), insensitive to each q_i's sign; the
// result is sign-aligned with rotations[0]. Sizes must match and be non-empty.
Eigen::Quaterniond QuaternionMean(std::span<const Eigen::Quaterniond> rotations,
                                  std::span<const double> weights);

}  // namespace markerless
