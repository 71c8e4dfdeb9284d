#include "markerless/segment/background_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "markerless/util/cpu_dispatch.h"
#include "markerless/util/error.h"
#include "markerless/util/timer.h"

namespace markerless {
namespace {

constexpr double kLog2Pi = 1.8378770664093453;  // log(2 pi)
// Histogram of log p for the threshold: [hi - kHistogramRangeNats, hi], hi = an upper bound of
// log p; values below the range count in the lowest bin.
constexpr double kHistogramRangeNats = 256.0;

std::uint8_t Luminance(const std::uint8_t* rgb) {
  // Rec. 601 luma, rounded: (299 R + 587 G + 114 B + 500) / 1000.
  return static_cast<std::uint8_t>((299 * rgb[0] + 587 * rgb[1] + 114 * rgb[2] + 500) / 1000);
}

std::string FrameName(int frame_index) {
  return frame_index >= 0 ? fmt::format("frame {}", frame_index) : std::string("the frame");
}

}  // namespace

bool ShadowSuppressionOptions::Check(std::string* why) const {
  auto fail = [&](std::string message) {
    if (why != nullptr) *why = std::move(message);
    return false;
  };
  if (!(min_brightness > 0 && min_brightness <= max_brightness && max_brightness <= 1.0))
    return fail(fmt::format("shadow brightness range [{}, {}] must satisfy 0 < min <= max <= 1",
                            min_brightness, max_brightness));
  if (!(max_chroma_distortion >= 0) || !std::isfinite(max_chroma_distortion))
    return fail(fmt::format("shadow max_chroma_distortion {} must be finite and >= 0",
                            max_chroma_distortion));
  return true;
}

bool GainCompensationOptions::Check(std::string* why) const {
  auto fail = [&](std::string message) {
    if (why != nullptr) *why = std::move(message);
    return false;
  };
  if (grid_step < 1) return fail(fmt::format("gain grid_step {} must be >= 1", grid_step));
  if (!(max_gain_change > 0 && max_gain_change < 4))
    return fail(fmt::format("gain max_gain_change {} must be in (0, 4)", max_gain_change));
  if (!(min_level >= 0 && min_level < 255))
    return fail(fmt::format("gain min_level {} must be in [0, 255)", min_level));
  if (!(min_sample_fraction >= 0 && min_sample_fraction <= 1))
    return fail(fmt::format("gain min_sample_fraction {} must be in [0, 1]", min_sample_fraction));
  if (level_bins < 1 || level_bins > BackgroundModel::kMaxLevelBins)
    return fail(fmt::format("gain level_bins {} must be in [1, {}]", level_bins,
                            BackgroundModel::kMaxLevelBins));
  if (!(tone_significance >= 0) || !std::isfinite(tone_significance))
    return fail(fmt::format("gain tone_significance {} must be finite and >= 0", tone_significance));
  if (min_bin_samples < 1) return fail(fmt::format("gain min_bin_samples {} must be >= 1", min_bin_samples));
  return true;
}

bool BackgroundModelOptions::Check(std::string* why) const {
  auto fail = [&](std::string message) {
    if (why != nullptr) *why = std::move(message);
    return false;
  };
  if (num_components < 1 || num_components > BackgroundModel::kMaxComponents)
    return fail(fmt::format("num_components {} must be in [1, {}]", num_components,
                            BackgroundModel::kMaxComponents));
  if (!(min_sigma > 0) || !std::isfinite(min_sigma))
    return fail(fmt::format("min_sigma {} must be finite and > 0", min_sigma));
  if (!(false_positive_rate > 0 && false_positive_rate < 1))
    return fail(fmt::format("false_positive_rate {} must be in (0, 1)", false_positive_rate));
  if (em_iterations < 0) return fail(fmt::format("em_iterations {} must be >= 0", em_iterations));
  if (holdout_every < 2) return fail(fmt::format("holdout_every {} must be >= 2", holdout_every));
  if (log_threshold && !std::isfinite(*log_threshold))
    return fail(fmt::format("log_threshold {} must be finite", *log_threshold));
  return shadow.Check(why) && gain.Check(why);
}

// ---------------------------------------------------------------------------------------------
// Learning.

template <int D>
class BackgroundLearner {
 public:
  BackgroundLearner(const BackgroundModelOptions& options, int width, int height,
                    std::vector<const std::uint8_t*> frames)
      : options_(options),
        k_(options.num_components),
        pixels_(static_cast<std::size_t>(width) * height),
        width_(width),
        height_(height),
        frames_(std::move(frames)) {}

  BackgroundModel Run(std::string name, BackgroundLearnSummary* summary);

 private:
  bool IsHoldout(int f) const {
    return learn_threshold_ && f % options_.holdout_every == options_.holdout_every - 1;
  }
  int Period(int f) const {
    return static_cast<int>(static_cast<std::int64_t>(f) * k_ / static_cast<int>(frames_.size()));
  }
  float* Plane(std::vector<float>& v, int plane) { return v.data() + plane * pixels_; }
  double* Plane(std::vector<double>& v, int plane) { return v.data() + plane * pixels_; }
  void InitialisePeriods();
  // One E-step over the training frames; then the M-step (weights only, or everything).
  void EmStep(bool uniform_weights, bool update_gaussians);

  const BackgroundModelOptions options_;
  const int k_;
  const std::size_t pixels_;
  const int width_, height_;
  const std::vector<const std::uint8_t*> frames_;
  bool learn_threshold_ = true;
  int num_training_ = 0;
  std::vector<float> mean_, var_, log_weight_;  // planes [i * D + c] / [i], pixel-major inside
  std::vector<double> sum_x_, sum_xx_;  // period sums, D planes
};

template <int D>
void BackgroundLearner<D>::InitialisePeriods() {
  const double floor_var = options_.min_sigma * options_.min_sigma;
  for (int i = 0; i < k_; ++i) {
    std::fill(sum_x_.begin(), sum_x_.end(), 0.0);
    std::fill(sum_xx_.begin(), sum_xx_.end(), 0.0);
    int count = 0;
    for (int f = 0; f < static_cast<int>(frames_.size()); ++f) {
      if (Period(f) != i || IsHoldout(f)) continue;
      ++count;
      const std::uint8_t* x = frames_[f];
      for (int c = 0; c < D; ++c) {
        double* sx = Plane(sum_x_, c);
        double* sxx = Plane(sum_xx_, c);
        for (std::size_t p = 0; p < pixels_; ++p) {
          const double v = x[p * D + c];
          sx[p] += v;
          sxx[p] += v * v;
        }
      }
    }
    for (int c = 0; c < D; ++c) {
      const double* sx = Plane(sum_x_, c);
      const double* sxx = Plane(sum_xx_, c);
      float* mean = Plane(mean_, i * D + c);
      float* var = Plane(var_, i * D + c);
      for (std::size_t p = 0; p < pixels_; ++p) {
        const double mu = sx[p] / count;
        mean[p] = static_cast<float>(mu);
        var[p] = static_cast<float>(std::max(sxx[p] / count - mu * mu, floor_var));
      }
    }
    std::fill_n(Plane(log_weight_, i), pixels_, static_cast<float>(-std::log(double(k_))));
  }
}

template <int D>
void BackgroundLearner<D>::EmStep(bool uniform_weights, bool update_gaussians) {
  // Tile by tile (kT pixels, all training frames): the sums of a tile stay in cache and the
  // M-step follows at once, so no image-sized sums are needed.
  constexpr int kT = 256;
  const int k = k_;
  std::vector<float> inv_var(k * D * kT), constant(k * kT);
  std::vector<double> sum_r(k * kT), sum_x(k * D * kT), sum_xx(k * D * kT);
  const double floor_var = options_.min_sigma * options_.min_sigma;
  const double min_support = 1e-6 * num_training_;
  for (std::size_t p0 = 0; p0 < pixels_; p0 += kT) {
    const int n = static_cast<int>(std::min<std::size_t>(kT, pixels_ - p0));
    for (int i = 0; i < k; ++i) {
      for (int j = 0; j < n; ++j) {
        const std::size_t p = p0 + j;
        double sum_log_var = 0;
        for (int c = 0; c < D; ++c) {
          const double v = var_[(i * D + c) * pixels_ + p];
          inv_var[(i * D + c) * kT + j] = static_cast<float>(1.0 / v);
          sum_log_var += std::log(v);
        }
        const double log_weight = uniform_weights ? -std::log(double(k)) : log_weight_[i * pixels_ + p];
        constant[i * kT + j] = static_cast<float>(log_weight - 0.5 * sum_log_var - 0.5 * D * kLog2Pi);
      }
    }
    std::fill(sum_r.begin(), sum_r.end(), 0.0);
    std::fill(sum_x.begin(), sum_x.end(), 0.0);
    std::fill(sum_xx.begin(), sum_xx.end(), 0.0);
    for (int f = 0; f < static_cast<int>(frames_.size()); ++f) {
      if (IsHoldout(f)) continue;
      const std::uint8_t* x = frames_[f] + p0 * D;
      for (int j = 0; j < n; ++j) {
        float value[D];
        for (int c = 0; c < D; ++c) value[c] = x[j * D + c];
        float term[BackgroundModel::kMaxComponents];
        float max_term = -std::numeric_limits<float>::infinity();
        for (int i = 0; i < k; ++i) {
          float acc = 0;
          for (int c = 0; c < D; ++c) {
            const std::size_t q = (i * D + c) * pixels_ + p0 + j;
            const float d = value[c] - mean_[q];
            acc += d * d * inv_var[(i * D + c) * kT + j];
          }
          term[i] = constant[i * kT + j] - 0.5f * acc;
          max_term = std::max(max_term, term[i]);
        }
        float total = 0;
        for (int i = 0; i < k; ++i) {
          const float d = term[i] - max_term;
          term[i] = d < -40.f ? 0.f : std::exp(d);  // exp(-40) ~ 4e-18: no contribution
          total += term[i];
        }
        const float inv_total = 1.0f / total;
        for (int i = 0; i < k; ++i) {
          if (term[i] == 0.f) continue;
          const double r = term[i] * inv_total;
          sum_r[i * kT + j] += r;
          if (update_gaussians) {
            for (int c = 0; c < D; ++c) {
              sum_x[(i * D + c) * kT + j] += r * value[c];
              sum_xx[(i * D + c) * kT + j] += r * value[c] * value[c];
            }
          }
        }
      }
    }
    for (int j = 0; j < n; ++j) {
      const std::size_t p = p0 + j;
      double weight[BackgroundModel::kMaxComponents];
      double total = 0;
      for (int i = 0; i < k; ++i) {
        weight[i] = std::max(sum_r[i * kT + j] / num_training_, BackgroundModel::kMinWeight);
        total += weight[i];
      }
      for (int i = 0; i < k; ++i) {
        log_weight_[i * pixels_ + p] = static_cast<float>(std::log(weight[i] / total));
        const double r = sum_r[i * kT + j];
        if (!update_gaussians || r < min_support) continue;  // no support: keep the component
        for (int c = 0; c < D; ++c) {
          const double mu = sum_x[(i * D + c) * kT + j] / r;
          const std::size_t q = (i * D + c) * pixels_ + p;
          mean_[q] = static_cast<float>(mu);
          var_[q] = static_cast<float>(std::max(sum_xx[(i * D + c) * kT + j] / r - mu * mu, floor_var));
        }
      }
    }
  }
}

template <int D>
BackgroundModel BackgroundLearner<D>::Run(std::string name, BackgroundLearnSummary* summary) {
  Timer timer;
  learn_threshold_ = !options_.log_threshold.has_value();
  const int n = static_cast<int>(frames_.size());
  // Smallest frame count that gives every period a training frame (and one held-back frame).
  auto enough = [&](int count) {
    std::vector<int> training(k_, 0);
    int holdout = 0;
    for (int f = 0; f < count; ++f) {
      const int period = static_cast<int>(static_cast<std::int64_t>(f) * k_ / count);
      if (learn_threshold_ && f % options_.holdout_every == options_.holdout_every - 1) {
        ++holdout;
      } else {
        ++training[period];
      }
    }
    return (!learn_threshold_ || holdout > 0) &&
           *std::min_element(training.begin(), training.end()) > 0;
  };
  if (!enough(n)) {
    int needed = std::max(n, 1);
    while (!enough(needed)) ++needed;
    MARKERLESS_THROW(InvalidInputError,
                     "background model '{}': {} background frame(s) given, {} needed for {} "
                     "period(s){}",
                     name, n, needed, k_,
                     learn_threshold_ ? fmt::format(" with every {}th frame held back to learn "
                                                    "the threshold", options_.holdout_every)
                                      : std::string());
  }
  for (int f = 0; f < n; ++f) num_training_ += IsHoldout(f) ? 0 : 1;

  mean_.assign(k_ * D * pixels_, 0.f);
  var_.assign(k_ * D * pixels_, 0.f);
  log_weight_.assign(k_ * pixels_, 0.f);
  sum_x_.assign(D * pixels_, 0.0);
  sum_xx_.assign(D * pixels_, 0.0);
  InitialisePeriods();
  if (k_ > 1) {
    EmStep(/*uniform_weights=*/true, /*update_gaussians=*/false);
    for (int it = 0; it < options_.em_iterations; ++it) EmStep(false, true);
  } else {
    std::fill(log_weight_.begin(), log_weight_.end(), 0.f);
  }
  sum_x_ = {};
  sum_xx_ = {};

  // Pack into tiles: u_q = round(128 u), r_q = round(65535 sigma_ref / sigma) and
  // a_i = log eta_i - sum_c log sigma_c - d/2 log(2 pi) from the quantised sigma, so that Sigma()
  // and a_i agree exactly.
  constexpr int kB = BackgroundModel::kTilePixels;
  BackgroundModel model;
  model.name_ = std::move(name);
  model.width_ = width_;
  model.height_ = height_;
  model.channels_ = D;
  model.components_ = k_;
  model.sigma_ref_ = options_.min_sigma;
  model.shadow_ = options_.shadow;
  model.gain_ = options_.gain;
  const std::size_t tiles = (pixels_ + kB - 1) / kB;
  model.fixed_.assign(tiles * k_ * 2 * D * kB, 1);  // padding lanes: u_q = r_q = 1, a = 0
  model.log_terms_.assign(tiles * k_ * kB, 0.f);
  double log_p_bound = -std::numeric_limits<double>::infinity();
  for (std::size_t p = 0; p < pixels_; ++p) {
    const int pixel = static_cast<int>(p);
    for (int i = 0; i < k_; ++i) {
      double sum_log_sigma = 0;
      for (int c = 0; c < D; ++c) {
        const std::size_t q = (i * D + c) * pixels_ + p;
        const double u_q = std::clamp(std::round(128.0 * mean_[q]), 0.0, 128.0 * 255);
        const double sigma = std::sqrt(double(var_[q]));
        const double r_q = std::clamp(std::round(65535.0 * options_.min_sigma / sigma), 1.0, 65535.0);
        model.fixed_[model.FixedIndex(pixel, i, c)] = static_cast<std::uint16_t>(u_q);
        model.fixed_[model.FixedIndex(pixel, i, D + c)] = static_cast<std::uint16_t>(r_q);
        sum_log_sigma += std::log(65535.0 * options_.min_sigma / r_q);
      }
      const double a = log_weight_[i * pixels_ + p] - sum_log_sigma - 0.5 * D * kLog2Pi;
      model.log_terms_[model.LogTermIndex(pixel, i)] = static_cast<float>(a);
      log_p_bound = std::max(log_p_bound, a);
    }
  }
  log_p_bound += std::log(double(k_)) + 1e-3;
  mean_ = {};
  var_ = {};
  log_weight_ = {};

  BackgroundLearnSummary s;
  s.num_frames = n;
  s.num_training_frames = num_training_;
  s.num_holdout_frames = n - num_training_;
  if (learn_threshold_) {
    // log C = the false_positive_rate quantile of log p over the held-back pixels.
    const double low = log_p_bound - kHistogramRangeNats;
    const int bins = static_cast<int>(kHistogramRangeNats * BackgroundModel::kHistogramBinsPerNat);
    std::vector<std::int64_t> histogram(bins, 0);
    FloatImage log_p(width_, height_);
    GrayImage mask(width_, height_);
    std::int64_t total = 0;
    for (int f = 0; f < n; ++f) {
      if (!IsHoldout(f)) continue;
      model.ClassifyImpl<D>(frames_[f], mask.data.data(), log_p.data.data());
      for (float v : log_p.data) {
        const int bin = static_cast<int>((v - low) * BackgroundModel::kHistogramBinsPerNat);
        ++histogram[std::clamp(bin, 0, bins - 1)];
      }
      total += static_cast<std::int64_t>(pixels_);
    }
    const double target = options_.false_positive_rate * static_cast<double>(total);
    double below = 0;
    int bin = 0;
    while (bin < bins - 1 && below + histogram[bin] < target) below += histogram[bin++];
    const double fraction = histogram[bin] > 0 ? (target - below) / histogram[bin] : 0.0;
    model.log_threshold_ =
        bin == 0 ? low : low + (bin + fraction) / BackgroundModel::kHistogramBinsPerNat;
    // The fraction actually achieved on the held-back frames (exact, with the final log C).
    std::int64_t false_positives = 0;
    const ShadowSuppressionOptions no_shadow;  // the rate is that of the density test alone
    const ShadowSuppressionOptions shadow = model.shadow_;
    model.shadow_ = no_shadow;
    for (int f = 0; f < n; ++f) {
      if (!IsHoldout(f)) continue;
      false_positives += model.ClassifyImpl<D>(frames_[f], mask.data.data(), nullptr).foreground_pixels;
    }
    model.shadow_ = shadow;
    s.holdout_false_positive_rate = double(false_positives) / static_cast<double>(total);
    s.threshold_learned = true;
  } else {
    model.log_threshold_ = *options_.log_threshold;
  }
  s.log_threshold = model.log_threshold_;
  s.seconds = timer.ElapsedSeconds();
  if (summary != nullptr) *summary = s;
  return model;
}

namespace {

template <typename ImageT>
void CheckLearnFrames(const std::string& name, std::span<const ImageT> frames) {
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const ImageT& frame = frames[f];
    MARKERLESS_CHECK(frame.IsConsistent(),
                     "background model '{}': background frame {} holds {} values, not {}x{}x{}",
                     name, f, frame.data.size(), frame.width, frame.height, ImageT::kChannels);
    MARKERLESS_CHECK(!frame.empty(), "background model '{}': background frame {} is empty", name, f);
    if (frame.width != frames[0].width || frame.height != frames[0].height) {
      MARKERLESS_THROW(InvalidInputError,
                       "background model '{}': background frame {} is {}x{} but frame 0 is {}x{}",
                       name, f, frame.width, frame.height, frames[0].width, frames[0].height);
    }
  }
}

void CheckOptions(const std::string& name, const BackgroundModelOptions& options) {
  std::string why;
  if (!options.Check(&why))
    MARKERLESS_THROW(InvalidInputError, "background model '{}': {}", name, why);
}

}  // namespace

BackgroundModel BackgroundModel::Learn(std::string name, std::span<const RgbImage> frames,
                                       const BackgroundModelOptions& options,
                                       BackgroundLearnSummary* summary) {
  CheckOptions(name, options);
  CheckLearnFrames(name, frames);
  const int width = frames.empty() ? 0 : frames[0].width;
  const int height = frames.empty() ? 0 : frames[0].height;
  if (options.colour) {
    std::vector<const std::uint8_t*> data;
    for (const RgbImage& frame : frames) data.push_back(frame.data.data());
    return BackgroundLearner<3>(options, width, height, std::move(data)).Run(std::move(name), summary);
  }
  std::vector<GrayImage> gray(frames.size());
  for (std::size_t f = 0; f < frames.size(); ++f) {
    gray[f] = GrayImage(width, height);
    for (std::size_t p = 0; p < gray[f].NumPixels(); ++p)
      gray[f].data[p] = Luminance(&frames[f].data[p * 3]);
  }
  return Learn(std::move(name), std::span<const GrayImage>(gray), options, summary);
}

BackgroundModel BackgroundModel::Learn(std::string name, std::span<const GrayImage> frames,
                                       const BackgroundModelOptions& options,
                                       BackgroundLearnSummary* summary) {
  CheckOptions(name, options);
  if (options.colour) {
    MARKERLESS_THROW(InvalidInputError,
                     "background model '{}': the background frames are grayscale but the model is "
                     "colour (set colour = false for a grayscale capture)",
                     name);
  }
  CheckLearnFrames(name, frames);
  std::vector<const std::uint8_t*> data;
  for (const GrayImage& frame : frames) data.push_back(frame.data.data());
  const int width = frames.empty() ? 0 : frames[0].width;
  const int height = frames.empty() ? 0 : frames[0].height;
  return BackgroundLearner<1>(options, width, height, std::move(data)).Run(std::move(name), summary);
}

// ---------------------------------------------------------------------------------------------
// Classification.

namespace {

constexpr int kB = BackgroundModel::kTilePixels;

// The kernels are compiled for the baseline ISA and for x86-64-v3 (AVX2, FMA; util/cpu_dispatch.h).

// A view of one tile of the model.
struct TileView {
  const std::uint16_t* fixed;  // k x 2d planes of kB: u_q, r_q
  const float* log_terms;      // k planes of kB: a_i
  int k;
  float half_k2;               // K = 1/2 (128 * 65535 sigma_ref)^-2
};

// Lanes [0, n) of a tile: x (channel planes: 128 times the gain-compensated value, x_c =
// lut[c * 256 + v] for frame value v when lut is not null, else scale * v with scale = 128 / g;
// luma when InC = 3 and D = 1) and m = max_i t_i, t_i = a_i - K sum_c ((x_c - u_q) r_q)^2.
// Loops written for auto-vectorisation.
template <int D, int InC>
MARKERLESS_X86_64_V3_CLONES void TileMaxTerm(const std::uint8_t* __restrict in, int n, TileView tile,
                                          const float* __restrict lut, float scale,
                                          float* __restrict x, float* __restrict m) {
  if constexpr (InC == D) {
    if (lut != nullptr) {
      for (int j = 0; j < n; ++j)
        for (int c = 0; c < D; ++c) x[c * kB + j] = lut[c * 256 + in[j * D + c]];
    } else {
      for (int j = 0; j < n; ++j)
        for (int c = 0; c < D; ++c) x[c * kB + j] = scale * static_cast<float>(in[j * D + c]);
    }
  } else {
    static_assert(InC == 3 && D == 1);
    if (lut != nullptr) {
      for (int j = 0; j < n; ++j) x[j] = lut[Luminance(in + 3 * j)];
    } else {
      for (int j = 0; j < n; ++j) x[j] = scale * static_cast<float>(Luminance(in + 3 * j));
    }
  }
  for (int j = 0; j < n; ++j) m[j] = -std::numeric_limits<float>::infinity();
  for (int i = 0; i < tile.k; ++i) {
    const std::uint16_t* __restrict q = tile.fixed + i * 2 * D * kB;
    const float* __restrict a = tile.log_terms + i * kB;
    const float half_k2 = tile.half_k2;
    for (int j = 0; j < n; ++j) {
      float acc = 0;
      for (int c = 0; c < D; ++c) {
        const float w = (x[c * kB + j] - static_cast<float>(q[c * kB + j])) *
                        static_cast<float>(q[(D + c) * kB + j]);
        acc += w * w;
      }
      const float t = a[j] - half_k2 * acc;
      m[j] = t > m[j] ? t : m[j];
    }
  }
}

// Exact log p of lane j (x scaled by 128, as above): log-sum-exp of the terms t_i computed as
// the kernel does.
template <int D>
float ExactLogP(const TileView& tile, int j, const float* x) {
  float term[BackgroundModel::kMaxComponents];
  float m = -std::numeric_limits<float>::infinity();
  for (int i = 0; i < tile.k; ++i) {
    const std::uint16_t* q = tile.fixed + i * 2 * D * kB;
    float acc = 0;
    for (int c = 0; c < D; ++c) {
      const float w = (x[c * kB + j] - static_cast<float>(q[c * kB + j])) * static_cast<float>(q[(D + c) * kB + j]);
      acc += w * w;
    }
    term[i] = tile.log_terms[i * kB + j] - tile.half_k2 * acc;
    m = std::max(m, term[i]);
  }
  float sum = 0;
  for (int i = 0; i < tile.k; ++i) sum += std::exp(term[i] - m);
  return m + std::log(sum);
}

// Horprasert shadow test (see the header) of lanes [0, n) against every component, in units
// where x and u are scaled by 128 and 1 / sigma by 128 * 65535 sigma_ref (alpha and CD are
// invariant): per component, with s_c = r_q,c,
//   alpha = sum_c x_c u_c s_c^2 / sum_c u_c^2 s_c^2,   CD^2 = sum_c ((x_c - alpha u_c) s_c)^2 / (2 K),
// and shadow[j] = 1 when some component has alpha in [min, max] and CD^2 <= max_cd^2. Branch-free
// float lanes (vectorised like TileMaxTerm; BackgroundModel::IsShadowPixel is the double reference).
template <int D>
MARKERLESS_X86_64_V3_CLONES void TileShadow(const TileView tile, int n, const float* __restrict x,
                                         float min_brightness, float max_brightness,
                                         float max_cd2_scaled, std::int32_t* __restrict shadow) {
  for (int j = 0; j < n; ++j) shadow[j] = 0;
  for (int i = 0; i < tile.k; ++i) {
    const std::uint16_t* __restrict q = tile.fixed + i * 2 * D * kB;
    for (int j = 0; j < n; ++j) {
      float num = 0, den = 0;
      for (int c = 0; c < D; ++c) {
        const float u = static_cast<float>(q[c * kB + j]), r = static_cast<float>(q[(D + c) * kB + j]);
        const float ur2 = u * r * r;
        num += x[c * kB + j] * ur2;
        den += u * ur2;
      }
      // den = 0 only for a black mean (u = 0), where num = 0 too: alpha = 0 < min_brightness.
      const float alpha = num / (den + 1e-30f);
      float cd2 = 0;
      for (int c = 0; c < D; ++c) {
        const float z = (x[c * kB + j] - alpha * static_cast<float>(q[c * kB + j])) *
                        static_cast<float>(q[(D + c) * kB + j]);
        cd2 += z * z;
      }
      shadow[j] |= static_cast<std::int32_t>(alpha >= min_brightness) &
                   static_cast<std::int32_t>(alpha <= max_brightness) &
                   static_cast<std::int32_t>(cd2 <= max_cd2_scaled);
    }
  }
}

}  // namespace

namespace {

// The q quantile of a histogram of `used` samples over [lo, hi] (bins_per_unit bins per unit),
// linearly interpolated inside its bin.
double HistogramQuantile(const std::int32_t* histogram, std::int64_t used, double q, double lo,
                         double bins_per_unit) {
  const double target = q * static_cast<double>(used);
  double below = 0;
  int bin = 0;
  while (bin < BackgroundModel::kGainBins - 1 && below + histogram[bin] < target) below += histogram[bin++];
  const double fraction = histogram[bin] > 0 ? (target - below) / histogram[bin] : 0.5;
  return lo + (bin + fraction) / bins_per_unit;
}

double HistogramMedian(const std::int32_t* histogram, std::int64_t used, double lo, double bins_per_unit) {
  return HistogramQuantile(histogram, used, 0.5, lo, bins_per_unit);
}

}  // namespace

template <int D, int InC>
double BackgroundModel::EstimateGainImpl(const std::uint8_t* frame, float* lut, bool* tone_used) const {
  *tone_used = false;
  if (!gain_.enabled) return 1.0;
  // Histograms of r = sum_c x_c / sum_c u_ic (all samples) and, for the tone curve, of
  // x_c / u_ic per channel and level bin of u_ic, over [lo, hi] (GainCompensationOptions).
  const double lo = 1.0 / (1.0 + gain_.max_gain_change), hi = 1.0 + gain_.max_gain_change;
  const double bins_per_unit = kGainBins / (hi - lo);
  const double min_sum_u = 128.0 * D * gain_.min_level;  // in u_q units
  const double min_u = 128.0 * gain_.min_level;
  const bool tone = gain_.tone_curve;
  const int levels = gain_.level_bins;
  std::array<std::int32_t, kGainBins> histogram{};
  std::array<std::int32_t, kGainBins * kMaxLevelBins * 3> level_histogram;  // [c][level][bin]
  std::array<std::int32_t, kMaxLevelBins * 3> level_used{};
  if (tone) std::fill_n(level_histogram.begin(), kGainBins * levels * D, 0);
  auto bin_of = [&](double r) { return std::min(kGainBins - 1, static_cast<int>((r - lo) * bins_per_unit)); };
  std::int64_t samples = 0, used = 0;
  const int step = gain_.grid_step;
  // Pass 0: r against the mean of the component means gives g0. Pass 1: r against the component
  // whose ratio is nearest g0 (the period that matches the frame best; nearest 1 instead would
  // bias g towards 1 by up to the spread between periods) gives g and the tone histograms.
  double g0 = 1.0;
  for (int pass = 0; pass < 2; ++pass) {
    histogram.fill(0);
    samples = used = 0;
    for (int y = step / 2; y < height_; y += step) {
      for (int x = step / 2; x < width_; x += step) {
        const int p = y * width_ + x;
        double value[D];
        double sum_x = 0;
        if constexpr (InC == D) {
          for (int c = 0; c < D; ++c) value[c] = frame[static_cast<std::size_t>(p) * D + c];
        } else {
          value[0] = Luminance(frame + static_cast<std::size_t>(p) * 3);
        }
        for (int c = 0; c < D; ++c) sum_x += 128.0 * value[c];
        ++samples;
        double best = -1;
        int best_i = -1;
        if (pass == 0) {
          double sum_u = 0;
          for (int i = 0; i < components_; ++i)
            for (int c = 0; c < D; ++c) sum_u += fixed_[FixedIndex(p, i, c)];
          sum_u /= components_;
          if (sum_u >= min_sum_u) best = sum_x / sum_u;
        } else {
          double best_distance = std::numeric_limits<double>::infinity();
          for (int i = 0; i < components_; ++i) {
            double sum_u = 0;
            for (int c = 0; c < D; ++c) sum_u += fixed_[FixedIndex(p, i, c)];
            if (sum_u < min_sum_u) continue;
            const double r = sum_x / sum_u;
            if (std::abs(r - g0) < best_distance) {
              best_distance = std::abs(r - g0);
              best = r;
              best_i = i;
            }
          }
        }
        if (best < lo || best > hi) continue;
        ++histogram[bin_of(best)];
        ++used;
        if (pass == 0 || !tone) continue;
        for (int c = 0; c < D; ++c) {
          const double u = fixed_[FixedIndex(p, best_i, c)];
          if (u < min_u) continue;
          const double r = 128.0 * value[c] / u;
          if (r < lo || r > hi) continue;
          const int level = std::min(levels - 1, static_cast<int>(u * levels / (128.0 * 256)));
          ++level_histogram[(c * levels + level) * kGainBins + bin_of(r)];
          ++level_used[c * levels + level];
        }
      }
    }
    if (used == 0 || used < gain_.min_sample_fraction * static_cast<double>(samples)) return 1.0;
    g0 = HistogramMedian(histogram.data(), used, lo, bins_per_unit);
  }
  const double gain = g0;
  if (!tone) return gain;
  // g_c,l per channel and level bin; missing bins take the nearest estimated bin (or g).
  double g_all[3][kMaxLevelBins];
  bool significant = false;
  for (int c = 0; c < D; ++c) {
    double* g = g_all[c];
    bool have[kMaxLevelBins];
    bool any = false;
    for (int l = 0; l < levels; ++l) {
      const std::int64_t n = level_used[c * levels + l];
      have[l] = n >= gain_.min_bin_samples;
      any = any || have[l];
      if (!have[l]) continue;
      const std::int32_t* h = &level_histogram[(c * levels + l) * kGainBins];
      g[l] = HistogramMedian(h, n, lo, bins_per_unit);
      // Standard error of the median: 1.2533 s / sqrt(n), s = IQR / 1.349 (robust sigma), at
      // least a histogram bin.
      const double iqr = HistogramQuantile(h, n, 0.75, lo, bins_per_unit) - HistogramQuantile(h, n, 0.25, lo, bins_per_unit);
      const double standard_error = std::max(1.2533 * iqr / 1.349 / std::sqrt(double(n)), 1.0 / bins_per_unit);
      significant = significant || std::abs(g[l] - gain) > gain_.tone_significance * standard_error;
    }
    for (int l = 0; l < levels; ++l) {
      if (have[l]) continue;
      g[l] = gain;
      for (int d = 1; any && d < levels; ++d) {
        if (l - d >= 0 && have[l - d]) { g[l] = g[l - d]; break; }
        if (l + d < levels && have[l + d]) { g[l] = g[l + d]; break; }
      }
    }
  }
  if (!significant) return gain;  // a pure gain: x / g
  *tone_used = true;
  for (int c = 0; c < D; ++c) {
    const double* g = g_all[c];
    // T(u) = u g(u) at u = 0..256, g piecewise linear between the bin centres (l + 1/2) 256 / L,
    // then non-decreasing; the table inverts it by linear interpolation.
    const double width = 256.0 / levels;
    double t[257];
    for (int u = 0; u <= 256; ++u) {
      const double s = std::clamp(u / width - 0.5, 0.0, levels - 1.0);
      const int l0 = std::min(static_cast<int>(s), levels - 1), l1 = std::min(l0 + 1, levels - 1);
      const double gu = g[l0] + (s - l0) * (g[l1] - g[l0]);
      t[u] = u * gu;
      if (u > 0) t[u] = std::max(t[u], t[u - 1] + 1e-6);
    }
    int u = 0;
    for (int v = 0; v < 256; ++v) {
      while (u < 256 && t[u + 1] < v) ++u;
      double inverse;
      if (u == 256 || t[u + 1] < v) {
        inverse = 256.0 + (v - t[256]) / g[levels - 1];  // beyond T(256): the last ratio
      } else {
        inverse = u + (v - t[u]) / (t[u + 1] - t[u]);
      }
      lut[c * 256 + v] = static_cast<float>(128.0 * inverse);
    }
  }
  return gain;
}

template <int D, int InC>
ClassifyStats BackgroundModel::ClassifyImpl(const std::uint8_t* frame, std::uint8_t* mask,
                                            float* log_p) const {
  const int k = components_;
  const std::size_t pixels = static_cast<std::size_t>(width_) * height_;
  const float log_c = static_cast<float>(log_threshold_);
  // m <= log p <= m + log k: decided without exp unless log C - log k <= m < log C.
  const float low_c = static_cast<float>(log_threshold_ - std::log(double(k)));
  const float half_k2 = static_cast<float>(0.5 / std::pow(128.0 * 65535.0 * sigma_ref_, 2));
  const bool shadows = shadow_.enabled;
  const std::uint8_t shadow_value = shadow_.mask_value;
  const std::size_t fixed_per_tile = static_cast<std::size_t>(k) * 2 * D * kB;
  const std::size_t terms_per_tile = static_cast<std::size_t>(k) * kB;
  const std::size_t tiles = (pixels + kB - 1) / kB;
  ClassifyStats stats;
  stats.pixels = static_cast<std::int64_t>(pixels);
  alignas(64) float lut[D * 256];
  bool tone = false;
  stats.gain = EstimateGainImpl<D, InC>(frame, lut, &tone);
  stats.tone_curve = tone;
  const float scale = static_cast<float>(128.0 / stats.gain);
  const float* input_table = tone ? lut : nullptr;

  alignas(64) float x[D * kB];
  alignas(64) float m[kB];
  alignas(64) std::int32_t shadow_flags[kB];
  const float shadow_min = static_cast<float>(shadow_.min_brightness);
  const float shadow_max = static_cast<float>(shadow_.max_brightness);
  const float shadow_max_cd2 = static_cast<float>(
      shadow_.max_chroma_distortion * shadow_.max_chroma_distortion / (2.0 * half_k2));
  for (std::size_t t = 0; t < tiles; ++t) {
    const std::size_t p0 = t * kB;
    const int n = static_cast<int>(std::min<std::size_t>(kB, pixels - p0));
    const TileView tile{fixed_.data() + t * fixed_per_tile, log_terms_.data() + t * terms_per_tile, k, half_k2};
    if (t + 1 < tiles) {  // the state is streamed once per frame: prefetch the next tile
      const char* next = reinterpret_cast<const char*>(tile.fixed + fixed_per_tile);
      for (std::size_t b = 0; b < fixed_per_tile * sizeof(std::uint16_t); b += 64) __builtin_prefetch(next + b);
      next = reinterpret_cast<const char*>(tile.log_terms + terms_per_tile);
      for (std::size_t b = 0; b < terms_per_tile * sizeof(float); b += 64) __builtin_prefetch(next + b);
    }
    TileMaxTerm<D, InC>(frame + p0 * InC, n, tile, input_table, scale, x, m);
    std::uint8_t* __restrict out = mask + p0;
    int ambiguous = 0;
    for (int j = 0; j < n; ++j) {
      out[j] = m[j] < log_c ? 255 : 0;
      ambiguous += (m[j] < log_c) & (m[j] >= low_c);
    }
    if (log_p != nullptr) {
      for (int j = 0; j < n; ++j) {
        const float lp = ExactLogP<D>(tile, j, x);
        log_p[p0 + j] = lp;
        out[j] = lp < log_c ? 255 : 0;
      }
      stats.exact_evaluations += n;
    } else if (ambiguous > 0) {
      for (int j = 0; j < n; ++j) {
        if (m[j] < log_c && m[j] >= low_c && ExactLogP<D>(tile, j, x) >= log_c) out[j] = 0;
      }
      stats.exact_evaluations += ambiguous;
    }
    int foreground = 0;
    for (int j = 0; j < n; ++j) foreground += out[j] == 255;
    if (shadows && foreground > 0) {
      TileShadow<D>(tile, n, x, shadow_min, shadow_max, shadow_max_cd2, shadow_flags);
      int found = 0;
      for (int j = 0; j < n; ++j) {
        const bool is_shadow = (out[j] == 255) & (shadow_flags[j] != 0);
        out[j] = is_shadow ? shadow_value : out[j];
        found += is_shadow;
      }
      stats.shadow_pixels += found;
      foreground -= found;
    }
    stats.foreground_pixels += foreground;
  }
  return stats;
}

void BackgroundModel::CheckFrame(int width, int height, int channels, int frame_index) const {
  MARKERLESS_CHECK(!empty(), "background model '{}' is empty (not learned)", name_);
  if (channels == 1 && channels_ == 3) {
    MARKERLESS_THROW(InvalidInputError,
                     "background model '{}': {} is grayscale but the model is colour (learn a "
                     "grayscale model, colour = false, for a grayscale capture)",
                     name_, FrameName(frame_index));
  }
  if (width != width_ || height != height_) {
    MARKERLESS_THROW(InvalidInputError,
                     "background model '{}': {} is {}x{} but the background frames were {}x{}",
                     name_, FrameName(frame_index), width, height, width_, height_);
  }
}

float* BackgroundModel::PrepareOutputs(GrayImage* mask, FloatImage* log_likelihood) const {
  MARKERLESS_CHECK(mask != nullptr, "mask must not be null");
  if (mask->width != width_ || mask->height != height_ || !mask->IsConsistent())
    *mask = GrayImage(width_, height_);
  float* log_p = nullptr;
  if (log_likelihood != nullptr) {
    if (log_likelihood->width != width_ || log_likelihood->height != height_ ||
        !log_likelihood->IsConsistent())
      *log_likelihood = FloatImage(width_, height_);
    log_p = log_likelihood->data.data();
  }
  return log_p;
}

ClassifyStats BackgroundModel::Classify(const RgbImage& frame, GrayImage* mask,
                                        FloatImage* log_likelihood, int frame_index) const {
  CheckFrame(frame.width, frame.height, 3, frame_index);
  MARKERLESS_CHECK(frame.IsConsistent(), "background model '{}': {} holds {} values, not {}x{}x3",
                   name_, FrameName(frame_index), frame.data.size(), frame.width, frame.height);
  float* log_p = PrepareOutputs(mask, log_likelihood);
  if (channels_ == 3) return ClassifyImpl<3, 3>(frame.data.data(), mask->data.data(), log_p);
  // Grayscale model, colour frame: converted to luma on load, as Learn does.
  return ClassifyImpl<1, 3>(frame.data.data(), mask->data.data(), log_p);
}

ClassifyStats BackgroundModel::Classify(const GrayImage& frame, GrayImage* mask,
                                        FloatImage* log_likelihood, int frame_index) const {
  CheckFrame(frame.width, frame.height, 1, frame_index);
  MARKERLESS_CHECK(frame.IsConsistent(), "background model '{}': {} holds {} values, not {}x{}",
                   name_, FrameName(frame_index), frame.data.size(), frame.width, frame.height);
  float* log_p = PrepareOutputs(mask, log_likelihood);
  return ClassifyImpl<1, 1>(frame.data.data(), mask->data.data(), log_p);
}

double BackgroundModel::EstimateGain(const RgbImage& frame) const {
  CheckFrame(frame.width, frame.height, 3, -1);
  MARKERLESS_CHECK(frame.IsConsistent(), "background model '{}': frame is inconsistent", name_);
  float lut[3 * 256];
  bool tone = false;
  return channels_ == 3 ? EstimateGainImpl<3, 3>(frame.data.data(), lut, &tone)
                        : EstimateGainImpl<1, 3>(frame.data.data(), lut, &tone);
}

double BackgroundModel::EstimateGain(const GrayImage& frame) const {
  CheckFrame(frame.width, frame.height, 1, -1);
  MARKERLESS_CHECK(frame.IsConsistent(), "background model '{}': frame is inconsistent", name_);
  float lut[256];
  bool tone = false;
  return EstimateGainImpl<1, 1>(frame.data.data(), lut, &tone);
}

void BackgroundModel::set_gain_options(const GainCompensationOptions& gain) {
  std::string why;
  if (!gain.Check(&why)) MARKERLESS_THROW(InvalidInputError, "background model '{}': {}", name_, why);
  gain_ = gain;
}

void BackgroundModel::set_shadow_options(const ShadowSuppressionOptions& shadow) {
  std::string why;
  if (!shadow.Check(&why)) MARKERLESS_THROW(InvalidInputError, "background model '{}': {}", name_, why);
  shadow_ = shadow;
}

std::size_t BackgroundModel::BytesPerPixel() const {
  return static_cast<std::size_t>(components_) * (2 * channels_ * sizeof(std::uint16_t) + sizeof(float));
}

double BackgroundModel::Mean(int pixel, int component, int channel) const {
  return fixed_[FixedIndex(pixel, component, channel)] / 128.0;
}

double BackgroundModel::Sigma(int pixel, int component, int channel) const {
  return 65535.0 * sigma_ref_ / fixed_[FixedIndex(pixel, component, channels_ + channel)];
}

double BackgroundModel::LogTerm(int pixel, int component) const {
  return log_terms_[LogTermIndex(pixel, component)];
}

double BackgroundModel::Weight(int pixel, int component) const {
  double log_sigma = 0;
  for (int c = 0; c < channels_; ++c) log_sigma += std::log(Sigma(pixel, component, c));
  return std::exp(LogTerm(pixel, component) + log_sigma + 0.5 * channels_ * kLog2Pi);
}

bool BackgroundModel::IsShadowPixel(int pixel, std::span<const double> value) const {
  MARKERLESS_CHECK(static_cast<int>(value.size()) == channels_, "IsShadowPixel: {} values for {} channels",
                   value.size(), channels_);
  const double max_cd2 = shadow_.max_chroma_distortion * shadow_.max_chroma_distortion;
  for (int i = 0; i < components_; ++i) {
    double num = 0, den = 0;
    for (int c = 0; c < channels_; ++c) {
      const double u = Mean(pixel, i, c), inv_var = 1.0 / (Sigma(pixel, i, c) * Sigma(pixel, i, c));
      num += value[c] * u * inv_var;
      den += u * u * inv_var;
    }
    if (!(den > 0)) continue;
    const double alpha = num / den;
    if (alpha < shadow_.min_brightness || alpha > shadow_.max_brightness) continue;
    double cd2 = 0;
    for (int c = 0; c < channels_; ++c) {
      const double z = (value[c] - alpha * Mean(pixel, i, c)) / Sigma(pixel, i, c);
      cd2 += z * z;
    }
    if (cd2 <= max_cd2) return true;
  }
  return false;
}

double BackgroundModel::LogDensity(int pixel, std::span<const std::uint8_t> value) const {
  MARKERLESS_CHECK(static_cast<int>(value.size()) == channels_, "LogDensity: {} values for {} channels",
                   value.size(), channels_);
  double term[kMaxComponents];
  double m = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < components_; ++i) {
    double acc = 0;
    for (int c = 0; c < channels_; ++c) {
      const double z = (value[c] - Mean(pixel, i, c)) / Sigma(pixel, i, c);
      acc += z * z;
    }
    term[i] = LogTerm(pixel, i) - 0.5 * acc;
    m = std::max(m, term[i]);
  }
  double sum = 0;
  for (int i = 0; i < components_; ++i) sum += std::exp(term[i] - m);
  return m + std::log(sum);
}

}  // namespace markerless
