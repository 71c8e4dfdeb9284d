// Static per-pixel Gaussian-mixture background model (Stauffer-Grimson style, learned once from
// background-only frames and then kept fixed), and foreground classification against it.
//
// Units: pixel values are 8-bit levels [0, 255]; means and standard deviations are in levels;
// log densities are natural logarithms of densities over levels^d (d = 3 for colour, 1 for
// grayscale). Pixel (x, y) is index p = y * width + x (image/image.h).
//
// Model. Per pixel, k components (default 3) with weights eta_i (sum_i eta_i = 1), means u_i in
// R^d and diagonal covariances diag(sigma_i1^2 .. sigma_id^2):
//   p(x) = sum_i eta_i N(x; u_i, sigma_i^2),
//   log(eta_i N(x; u_i, sigma_i^2)) = a_i - 1/2 sum_c ((x_c - u_ic) / sigma_ic)^2,
//   a_i = log eta_i - sum_c log sigma_ic - d/2 log(2 pi).
// A pixel is foreground when log p(x) < log C (C: the density threshold), background otherwise.
//
// Why diagonal covariance for colour: the per-channel form is a sum of d independent squares, so
// it vectorises over pixels with no per-pixel matrix; it needs d variances instead of
// d (d + 1) / 2 = 6 covariance entries (3x fewer parameters at d = 3, so it is estimable from a
// few dozen frames per period); and the noise of the red, green and blue channels of an 8-bit
// sensor after demosaicing is close to independent. Correlated changes (global illumination)
// are what the k components (periods) absorb.
//
// Learning (Learn). The N background frames are split into k equal consecutive periods (frame f
// is in period floor(f k / N)). Every holdout_every-th frame (f % holdout_every ==
// holdout_every - 1) is held back from fitting. Then
//   1. component i = the per-pixel mean and variance of period i's training frames;
//      sigma^2 >= min_sigma^2 (floor: sensor and compression noise);
//   2. eta_i = (1/T) sum_t r_i(x_t) over all T training frames, with responsibilities
//      r_i(x) = eta_i N(x; u_i, sigma_i^2) / p(x) computed with eta_i = 1/k;
//   3. em_iterations EM steps over all training frames: r_i from the current model, then
//      eta_i = mean r_i, u_i = sum r_i x / sum r_i, sigma_i^2 = sum r_i (x - u_i)^2 / sum r_i
//      (floored). Every eta_i is kept >= kMinWeight and the weights renormalised.
//   4. log C (unless options.log_threshold is set) = the false_positive_rate quantile of log p(x)
//      over all pixels of the held-back frames, from a histogram of log p with kHistogramBinsPerNat
//      bins per nat over [bound - 256, bound], bound = max_i a_i + log k >= log p (O(1) memory in
//      the number of frames, lower values count in the lowest bin); then a fraction false_positive_rate of
//      held-back background pixels is classified foreground. One threshold per camera model.
// Learning memory, besides the frames: k (2 d + 1) 4 + 16 d bytes per pixel (float parameters,
// double period sums); EM runs tile by tile over all frames, so its sums are per tile.
//
// Classification (Classify) state, per pixel and component: the mean as a 16-bit fixed-point
// value u_q = round(128 u), the scale as r_q = round(65535 sigma_ref / sigma) (sigma_ref =
// min_sigma <= sigma, so r_q in [1, 65535]) and a_i as a float: k (4 d + 4) bytes per pixel,
// 48 bytes for k = 3 colour and 24 for k = 3 grayscale. The stored (quantised) values ARE the
// model: Mean(), Sigma(), Weight() return them, and a_i is computed from them. Quantisation:
// |u error| <= 1/256 level; sigma relative error <= 0.5 / r_q (<= 0.1% for sigma <= 128 sigma_ref).
// Per component the kernel evaluates, in float,
//   w_c = (128 x_c - u_q,c) r_q,c,   t_i = a_i - K sum_c w_c^2,   K = 1/2 (128 * 65535 sigma_ref)^-2,
// so (x_c - u_c) / sigma_c = w_c / (128 * 65535 sigma_ref). The state is laid out in tiles of
// kTilePixels pixels (structure of arrays inside a tile, so a tile is one contiguous stream that
// is prefetched one tile ahead). On x86-64 with GCC the kernel is also compiled for x86-64-v3
// (AVX2) and picked at load time (target_clones); the baseline (SSE2) version is always there.
// Fixed after learning: a stream of any length runs in constant memory. With m = max_i t_i,
// m <= log p <= m + log k, so a pixel is decided without exp when m >= log C (background) or
// m + log k < log C (foreground); only the remaining pixels get the exact log-sum-exp.
// Classify allocates nothing when the output images already have the frame's size, and is const
// and thread-safe (one model may classify several frames at once).
//
// Shadow suppression (optional, ShadowSuppressionOptions): a foreground pixel x is a shadow when for some
// component i (Horprasert et al. 1999), with brightness distortion
//   alpha = sum_c x_c u_ic / sigma_ic^2 / sum_c u_ic^2 / sigma_ic^2
// and chromaticity distortion CD = sqrt(sum_c ((x_c - alpha u_ic) / sigma_ic)^2) [sigmas],
// min_brightness <= alpha <= max_brightness and CD <= max_chroma_distortion. On grayscale
// CD = 0 always, so the test is brightness-only (weaker: dark clothing may pass as shadow).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "markerless/image/image.h"

namespace markerless {

struct ShadowSuppressionOptions {
  bool enabled = false;                // test foreground pixels for shadows
  double min_brightness = 0.5;         // alpha range of a shadow (fraction of the background)
  double max_brightness = 0.95;
  double max_chroma_distortion = 4.0;  // CD bound [component sigmas]
  std::uint8_t mask_value = 0;         // mask value of a shadow pixel (0: background; e.g. 128 to see them)
  bool Check(std::string* why = nullptr) const;
};

// Per-frame global intensity compensation (auto-exposure, sensor gain flicker, contrast / tone
// changes of real cameras). The frame is compared with the model on a sparse grid (every
// grid_step-th pixel in x and y) in two passes: first g0 = the median of
// r = sum_c x_c / (1/k sum_i sum_c u_ic); then for each sample i = the component whose ratio
// r_i = sum_c x_c / sum_c u_ic is nearest g0 (the period the frame matches best), and the
// frame's gain g = the median of r_i. Samples with a ratio outside [1 / (1 + max_gain_change),
// 1 + max_gain_change] (likely foreground) or with a dark background (sum_c u < d min_level)
// are left out. Medians come from a fixed histogram of kGainBins bins over that range (no
// allocation, deterministic). g = 1 and nothing is compensated when fewer than
// min_sample_fraction of the grid samples are usable (in either pass).
//   tone_curve = false: every channel value is divided by g (x' = x / g).
//   tone_curve = true: a global transfer function per channel, x_c = T_c(u_c), is estimated
//     instead: the background level range [0, 256) is cut into level_bins equal bins and
//     g_c,l = the median of x_c / u_ic over the samples whose u_ic falls in bin l (channel
//     ratios inside the same range; bins with fewer than min_bin_samples samples take the
//     nearest estimated bin of the channel, or g). T_c(u) = u g_c(u), g_c piecewise linear
//     between the bin centres (constant outside), made non-decreasing; then x'_c = T_c^-1(x_c)
//     (a 256-entry table per channel and frame). When no estimated bin differs from g by more
//     than tone_significance standard errors of its median (1.2533 s / sqrt(n), s = IQR / 1.349
//     of the bin's ratios), the frame is treated as a pure gain (x / g; the faster path). An exposure change of a real camera is not a
//     pure gain: dark levels change much more than bright ones (sports2d/demo.mp4: ratio 0.55 at
//     level 48, 1.0 at level 170 within one frame), which a single g cannot undo.
struct GainCompensationOptions {
  bool enabled = false;                // estimate and undo the frame's gain (on in CaptureModelDefaults)
  int grid_step = 8;                   // [pixels] sampling grid step, >= 1
  double max_gain_change = 1.0;        // ratios outside [1 / (1 + this), 1 + this] are excluded
  double min_level = 20.0;             // [levels] darker background samples are excluded
  double min_sample_fraction = 0.25;   // fewer usable samples: g = 1
  bool tone_curve = true;              // per-channel transfer function (above) instead of one g
  int level_bins = 8;                  // tone-curve level bins over [0, 256), 1..kMaxLevelBins
  int min_bin_samples = 24;            // fewer samples in a level bin: its nearest neighbour's ratio
  double tone_significance = 4.0;      // [standard errors] a bin's |g_c,l - g| needed for a tone curve
  bool Check(std::string* why = nullptr) const;
};

struct BackgroundModelOptions {
  int num_components = 3;              // k: components = consecutive background periods, 1..8
  bool colour = true;                  // true: RGB, d = 3 (diagonal covariance); false: grayscale, d = 1
  double min_sigma = 2.0;              // floor on every sigma [levels] (sensor + compression noise)
  double false_positive_rate = 0.002;  // target fraction of background pixels called foreground
  int em_iterations = 2;               // full EM steps after the period initialisation (0: periods + eta)
  int holdout_every = 5;               // hold back every n-th frame to learn log C (>= 2)
  std::optional<double> log_threshold; // user log C [log density]; overrides learning (no frames held back)
  ShadowSuppressionOptions shadow;                // optional shadow suppression at classification
  GainCompensationOptions gain;                   // per-frame gain compensation at classification
  bool Check(std::string* why = nullptr) const;
};

// What one Classify call found.
struct ClassifyStats {
  std::int64_t pixels = 0;
  std::int64_t foreground_pixels = 0;  // final foreground (shadows excluded)
  std::int64_t shadow_pixels = 0;      // foreground by density, then called shadow
  std::int64_t exact_evaluations = 0;  // pixels that needed the exact log-sum-exp
  double gain = 1.0;                   // the frame's estimated gain g (1 when compensation is off;
                                       // with a tone curve, the median over all levels)
  bool tone_curve = false;             // a tone curve (not g alone) was applied
  double ForegroundFraction() const { return pixels > 0 ? double(foreground_pixels) / pixels : 0; }
};

// What learning did (for the one-line summary of `markerless segment`).
struct BackgroundLearnSummary {
  int num_frames = 0;           // frames given
  int num_training_frames = 0;  // frames used for fitting
  int num_holdout_frames = 0;   // frames used for log C
  double log_threshold = 0;     // log C in use
  bool threshold_learned = false;
  double holdout_false_positive_rate = 0;  // fraction of held-back pixels with log p < log C
  double seconds = 0;
};

class BackgroundModel {
 public:
  static constexpr int kMaxComponents = 8;
  static constexpr int kTilePixels = 256;
  static constexpr double kMinWeight = 1e-3;
  static constexpr int kHistogramBinsPerNat = 64;
  static constexpr int kGainBins = 256;
  static constexpr int kMaxLevelBins = 16;

  BackgroundModel() = default;

  // Learns from background-only frames (see the file comment). `name` (the camera) appears in
  // every error message. RGB frames with options.colour = false are converted to luminance
  // Y = 0.299 R + 0.587 G + 0.114 B (rounded). InvalidInputError: bad options, too few frames
  // (says how many are needed), frames of different sizes (names the frame and both sizes), empty
  // or inconsistent frames, grayscale frames for a colour model.
  static BackgroundModel Learn(std::string name, std::span<const RgbImage> frames,
                               const BackgroundModelOptions& options,
                               BackgroundLearnSummary* summary = nullptr);
  static BackgroundModel Learn(std::string name, std::span<const GrayImage> frames,
                               const BackgroundModelOptions& options,
                               BackgroundLearnSummary* summary = nullptr);

  // Writes *mask (resized to the frame when needed): 255 foreground, 0 background,
  // options.shadow.mask_value for shadows. When log_likelihood is not null it receives log p(x)
  // for every pixel (exact; slower). frame_index (-1: unknown) is only used in error messages.
  // InvalidInputError when the frame size differs from the model's, or a grayscale frame is
  // given to a colour model (and vice versa), naming the camera and frame.
  ClassifyStats Classify(const RgbImage& frame, GrayImage* mask,
                         FloatImage* log_likelihood = nullptr, int frame_index = -1) const;
  ClassifyStats Classify(const GrayImage& frame, GrayImage* mask,
                         FloatImage* log_likelihood = nullptr, int frame_index = -1) const;

  const std::string& name() const { return name_; }
  int width() const { return width_; }
  int height() const { return height_; }
  int num_channels() const { return channels_; }
  int num_components() const { return components_; }
  bool empty() const { return width_ == 0; }
  double log_threshold() const { return log_threshold_; }
  void set_log_threshold(double log_c) { log_threshold_ = log_c; }
  const ShadowSuppressionOptions& shadow_options() const { return shadow_; }
  void set_shadow_options(const ShadowSuppressionOptions& shadow);
  const GainCompensationOptions& gain_options() const { return gain_; }
  void set_gain_options(const GainCompensationOptions& gain);
  // The gain g of a frame (GainCompensationOptions; 1 when compensation is off). Same checks as
  // Classify.
  double EstimateGain(const RgbImage& frame) const;
  double EstimateGain(const GrayImage& frame) const;
  // Classification state in bytes per pixel (k (4 d + 4)) and in total.
  std::size_t BytesPerPixel() const;
  std::size_t StateBytes() const {
    return fixed_.size() * sizeof(std::uint16_t) + log_terms_.size() * sizeof(float);
  }

  // The stored parameters (exactly what Classify uses, as doubles). pixel = y * width + x.
  double Mean(int pixel, int component, int channel) const;
  double Sigma(int pixel, int component, int channel) const;
  double Weight(int pixel, int component) const;     // eta_i
  double LogTerm(int pixel, int component) const;    // a_i
  // Exact log p(x) in double precision from the stored parameters (slow; a reference).
  double LogDensity(int pixel, std::span<const std::uint8_t> value) const;
  // The shadow test (file comment; shadow_options() bounds) of a gain-compensated value x (levels,
  // model channels) at `pixel`, in double precision from the stored parameters (a reference for
  // the float kernel, which agrees except within float rounding of a bound).
  bool IsShadowPixel(int pixel, std::span<const double> value) const;

 private:
  template <int D>
  friend class BackgroundLearner;
  // D: model channels; InC: frame channels (3 with D = 1: luma on load).
  template <int D, int InC = D>
  ClassifyStats ClassifyImpl(const std::uint8_t* frame, std::uint8_t* mask, float* log_p) const;
  // Estimates the frame's gain and tone curve (GainCompensationOptions); returns g. When a tone
  // curve is applied (*tone_used) it writes the input table lut[c * 256 + v] = 128 x'_c for frame
  // value v of model channel c (luma when InC = 3, D = 1); otherwise x' = x / g.
  template <int D, int InC = D>
  double EstimateGainImpl(const std::uint8_t* frame, float* lut, bool* tone_used) const;
  void CheckFrame(int width, int height, int channels, int frame_index) const;
  // Sizes *mask (and *log_likelihood when given) to the model; returns the log-likelihood
  // buffer or nullptr. Reuses buffers that already have the right size.
  float* PrepareOutputs(GrayImage* mask, FloatImage* log_likelihood) const;
  // Tile t holds pixels [t * kTilePixels, (t + 1) * kTilePixels). fixed_: per tile, component i
  // and channel c, the planes u_q (index (i * 2d + c)) and r_q (index (i * 2d + d + c)), each
  // kTilePixels values; log_terms_: per tile and component, a_i.
  std::size_t FixedIndex(int pixel, int component, int plane) const {
    const std::size_t tile = static_cast<std::size_t>(pixel) / kTilePixels;
    return ((tile * components_ + component) * 2 * channels_ + plane) * kTilePixels + pixel % kTilePixels;
  }
  std::size_t LogTermIndex(int pixel, int component) const {
    const std::size_t tile = static_cast<std::size_t>(pixel) / kTilePixels;
    return (tile * components_ + component) * kTilePixels + pixel % kTilePixels;
  }

  std::string name_;
  int width_ = 0, height_ = 0, channels_ = 0, components_ = 0;
  double sigma_ref_ = 1;  // min_sigma at learning [levels]
  double log_threshold_ = 0;
  ShadowSuppressionOptions shadow_;
  GainCompensationOptions gain_;
  std::vector<std::uint16_t> fixed_;  // tiles x k x 2d x kTilePixels
  std::vector<float> log_terms_;      // tiles x k x kTilePixels
};

}  // namespace markerless
