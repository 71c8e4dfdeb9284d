#include "markerless/segment/background_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "markerless/util/error.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

// Known per-pixel truth: component i of pixel p has mean mean[(p * k + i) * d + c] and sigma
// sigma[...] (levels). Background frames of period i draw x = round(mean + sigma * N(0, 1)).
struct Mixture {
  int width = 0, height = 0, k = 0, d = 0;
  std::vector<double> mean, sigma;
  std::size_t Index(std::size_t p, int i, int c) const { return (p * k + i) * d + c; }
};

// Means in [low, high] per channel; period i is shifted by offsets[i] (levels, sign random per
// pixel and channel); sigmas uniform in [sigma_low, sigma_high].
Mixture MakeMixture(std::uint64_t seed, int width, int height, int d, std::vector<double> offsets,
                    double low = 60, double high = 195, double sigma_low = 2.5,
                    double sigma_high = 6.0) {
  RandomStream random(seed, 1);
  Mixture mix;
  mix.width = width;
  mix.height = height;
  mix.k = static_cast<int>(offsets.size());
  mix.d = d;
  const std::size_t pixels = static_cast<std::size_t>(width) * height;
  mix.mean.resize(pixels * mix.k * d);
  mix.sigma.resize(pixels * mix.k * d);
  for (std::size_t p = 0; p < pixels; ++p) {
    for (int c = 0; c < d; ++c) {
      const double base = random.Uniform(low, high);
      const double sign = random.Uniform() < 0.5 ? -1.0 : 1.0;
      for (int i = 0; i < mix.k; ++i) {
        mix.mean[mix.Index(p, i, c)] = base + sign * offsets[i];
        mix.sigma[mix.Index(p, i, c)] = random.Uniform(sigma_low, sigma_high);
      }
    }
  }
  return mix;
}

template <typename ImageT>
ImageT SampleFrame(const Mixture& mix, int period, RandomStream* random) {
  ImageT frame(mix.width, mix.height);
  for (std::size_t p = 0; p < frame.NumPixels(); ++p) {
    for (int c = 0; c < mix.d; ++c) {
      const double v = mix.mean[mix.Index(p, period, c)] +
                       mix.sigma[mix.Index(p, period, c)] * random->Normal();
      frame.data[p * mix.d + c] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  }
  return frame;
}

// frames_per_period consecutive frames of period 0, then period 1, ...
template <typename ImageT>
std::vector<ImageT> SampleBackground(const Mixture& mix, int frames_per_period, std::uint64_t seed) {
  RandomStream random(seed, 2);
  std::vector<ImageT> frames;
  for (int i = 0; i < mix.k; ++i)
    for (int f = 0; f < frames_per_period; ++f) frames.push_back(SampleFrame<ImageT>(mix, i, &random));
  return frames;
}

// Slow reference: log sum_i eta_i N(x; u_i, sigma_i^2) in double, from the weights, means and
// sigmas the model reports (not from its precomputed log terms).
double ReferenceLogP(const BackgroundModel& model, int p, const std::uint8_t* x) {
  const int d = model.num_channels();
  double sum = 0;
  std::vector<double> logs;
  for (int i = 0; i < model.num_components(); ++i) {
    double l = std::log(model.Weight(p, i)) - 0.5 * d * std::log(2 * M_PI);
    for (int c = 0; c < d; ++c) {
      const double s = model.Sigma(p, i, c);
      const double z = (x[c] - model.Mean(p, i, c)) / s;
      l += -0.5 * z * z - std::log(s);
    }
    logs.push_back(l);
  }
  const double m = *std::max_element(logs.begin(), logs.end());
  for (double l : logs) sum += std::exp(l - m);
  return m + std::log(sum);
}

TEST(BackgroundModelTest, RecoversPeriodMeansSigmasAndWeights) {
  const Mixture mix = MakeMixture(3, 40, 30, 3, {-45, 0, 45});
  const auto frames = SampleBackground<RgbImage>(mix, 30, 4);
  for (int em_iterations : {0, 2}) {
    BackgroundModelOptions options;
    options.em_iterations = em_iterations;
    BackgroundLearnSummary summary;
    const BackgroundModel model = BackgroundModel::Learn("cam1", frames, options, &summary);
    ASSERT_EQ(model.num_components(), 3);
    ASSERT_EQ(model.num_channels(), 3);
    EXPECT_EQ(summary.num_frames, 90);
    EXPECT_EQ(summary.num_holdout_frames, 18);
    EXPECT_EQ(summary.num_training_frames, 72);
    int within = 0, total = 0;
    double sigma_error = 0;
    for (int p = 0; p < 40 * 30; ++p) {
      double weight_sum = 0;
      for (int i = 0; i < 3; ++i) {
        weight_sum += model.Weight(p, i);
        // Separated components: every training frame belongs to one; 24 of 72 per period.
        EXPECT_NEAR(model.Weight(p, i), 24.0 / 72.0, 2e-3) << "pixel " << p << " component " << i;
        for (int c = 0; c < 3; ++c) {
          const double sigma = mix.sigma[mix.Index(p, i, c)];
          const double se = sigma / std::sqrt(24.0);
          within += std::abs(model.Mean(p, i, c) - mix.mean[mix.Index(p, i, c)]) < 3.5 * se + 0.15;
          sigma_error += std::abs(model.Sigma(p, i, c) / sigma - 1.0);
          ++total;
        }
      }
      EXPECT_NEAR(weight_sum, 1.0, 1e-5);
    }
    EXPECT_GT(within, 0.995 * total) << "em_iterations " << em_iterations;
    EXPECT_LT(sigma_error / total, 0.12) << "em_iterations " << em_iterations;
  }
}

// With overlapping periods the weights are fractional: eta_i must be the mean responsibility
// (uniform prior) of the period components over the training frames (em_iterations = 0).
TEST(BackgroundModelTest, WeightsAreMeanResponsibilitiesOfPeriodComponents) {
  const Mixture mix = MakeMixture(5, 16, 12, 3, {0, 3, 7}, 60, 195, 3, 5);
  const auto frames = SampleBackground<RgbImage>(mix, 10, 6);
  BackgroundModelOptions options;
  options.em_iterations = 0;
  const BackgroundModel model = BackgroundModel::Learn("cam1", frames, options);
  const int n = static_cast<int>(frames.size());
  auto training = [&](int f) { return f % 5 != 4; };
  for (int p = 0; p < 16 * 12; p += 7) {
    // Period statistics in double.
    double mean[3][3], var[3][3];
    for (int i = 0; i < 3; ++i) {
      for (int c = 0; c < 3; ++c) {
        double s = 0, ss = 0;
        int count = 0;
        for (int f = 0; f < n; ++f) {
          if (f * 3 / n != i || !training(f)) continue;
          const double v = frames[f].data[p * 3 + c];
          s += v;
          ss += v * v;
          ++count;
        }
        mean[i][c] = s / count;
        var[i][c] = std::max(ss / count - mean[i][c] * mean[i][c], 4.0);
        EXPECT_NEAR(model.Mean(p, i, c), mean[i][c], 1.0 / 256 + 1e-9);  // 16-bit fixed point
        EXPECT_NEAR(model.Sigma(p, i, c), std::sqrt(var[i][c]), 1e-4 * std::sqrt(var[i][c]));
      }
    }
    double eta[3] = {0, 0, 0};
    int count = 0;
    for (int f = 0; f < n; ++f) {
      if (!training(f)) continue;
      ++count;
      double l[3], m = -1e300, sum = 0;
      for (int i = 0; i < 3; ++i) {
        l[i] = 0;
        for (int c = 0; c < 3; ++c) {
          const double z = (frames[f].data[p * 3 + c] - mean[i][c]);
          l[i] += -0.5 * z * z / var[i][c] - 0.5 * std::log(var[i][c]);
        }
        m = std::max(m, l[i]);
      }
      for (int i = 0; i < 3; ++i) sum += std::exp(l[i] - m);
      for (int i = 0; i < 3; ++i) eta[i] += std::exp(l[i] - m) / sum;
    }
    double total = 0;
    for (double& e : eta) total += (e = std::max(e / count, BackgroundModel::kMinWeight));
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(model.Weight(p, i), eta[i] / total, 2e-5) << p;
  }
}

// Fast classification equals the double reference (log p < log C) except within 1e-4 of log C.
TEST(BackgroundModelTest, ClassificationMatchesDoubleReference) {
  const Mixture mix = MakeMixture(7, 50, 40, 3, {-20, 0, 25});
  const auto frames = SampleBackground<RgbImage>(mix, 20, 8);
  BackgroundModel model = BackgroundModel::Learn("cam1", frames, {});
  RandomStream random(9);
  // Test frames: background of a random period, with a third of the pixels perturbed.
  std::vector<RgbImage> tests;
  for (int t = 0; t < 6; ++t) {
    RgbImage frame = SampleFrame<RgbImage>(mix, static_cast<int>(random.Index(3)), &random);
    for (std::uint8_t& v : frame.data)
      if (random.Uniform() < 0.3) v = static_cast<std::uint8_t>(std::clamp(v + random.Normal(0, 15), 0.0, 255.0));
    tests.push_back(frame);
  }
  const double learned = model.log_threshold();
  std::int64_t exact = 0, compared = 0;
  for (double shift : {0.0, -3.0, 2.0, -10.0}) {
    model.set_log_threshold(learned + shift);
    GrayImage mask;
    FloatImage log_p;
    for (const RgbImage& frame : tests) {
      const ClassifyStats fast = model.Classify(frame, &mask);
      exact += fast.exact_evaluations;
      GrayImage mask_with_log_p;
      const ClassifyStats slow = model.Classify(frame, &mask_with_log_p, &log_p);
      std::int64_t foreground = 0;
      for (int p = 0; p < 50 * 40; ++p) {
        const double ref = ReferenceLogP(model, p, &frame.data[p * 3]);
        EXPECT_NEAR(log_p.data[p], ref, 1e-5 * std::max(1.0, std::abs(ref))) << p;
        foreground += mask.data[p] == 255;
        if (std::abs(ref - model.log_threshold()) < 1e-4) continue;
        ++compared;
        const std::uint8_t expected = ref < model.log_threshold() ? 255 : 0;
        ASSERT_EQ(mask.data[p], expected) << "pixel " << p << " log p " << ref << " log C "
                                          << model.log_threshold();
        ASSERT_EQ(mask_with_log_p.data[p], expected) << "pixel " << p;
      }
      EXPECT_EQ(fast.foreground_pixels, foreground);
      EXPECT_EQ(slow.foreground_pixels, foreground);
    }
  }
  EXPECT_GT(exact, 100);  // the in-between band was exercised
  EXPECT_GT(compared, 40000);
}

TEST(BackgroundModelTest, LearnedThresholdGivesTargetFalsePositiveRate) {
  const Mixture mix = MakeMixture(11, 96, 72, 3, {-30, 0, 30});
  const auto frames = SampleBackground<RgbImage>(mix, 35, 12);
  BackgroundLearnSummary summary;
  const BackgroundModel model = BackgroundModel::Learn("cam1", frames, {}, &summary);
  EXPECT_TRUE(summary.threshold_learned);
  EXPECT_NEAR(summary.holdout_false_positive_rate, 0.002, 0.0002);
  RandomStream random(13);
  GrayImage mask;
  std::int64_t foreground = 0, pixels = 0;
  for (int f = 0; f < 45; ++f) {
    const RgbImage frame = SampleFrame<RgbImage>(mix, f % 3, &random);
    const ClassifyStats stats = model.Classify(frame, &mask, nullptr, f);
    foreground += stats.foreground_pixels;
    pixels += stats.pixels;
  }
  const double rate = double(foreground) / pixels;
  EXPECT_GT(rate, 0.001);
  EXPECT_LT(rate, 0.004);
}

// A square of random colours pasted on fresh background is found.
TEST(BackgroundModelTest, DetectsPastedSquare) {
  const Mixture mix = MakeMixture(17, 80, 60, 3, {-30, 0, 30});
  const auto frames = SampleBackground<RgbImage>(mix, 25, 18);
  const BackgroundModel model = BackgroundModel::Learn("cam1", frames, {});
  RandomStream random(19);
  RgbImage frame = SampleFrame<RgbImage>(mix, 1, &random);
  for (int y = 20; y < 45; ++y)
    for (int x = 30; x < 60; ++x)
      for (int c = 0; c < 3; ++c) frame.at(x, y, c) = static_cast<std::uint8_t>(random.Index(256));
  GrayImage mask;
  model.Classify(frame, &mask);
  std::int64_t tp = 0, fp = 0, fn = 0;
  for (int y = 0; y < 60; ++y) {
    for (int x = 0; x < 80; ++x) {
      const bool truth = y >= 20 && y < 45 && x >= 30 && x < 60;
      const bool found = mask.at(x, y) == 255;
      tp += truth && found;
      fp += !truth && found;
      fn += truth && !found;
    }
  }
  EXPECT_GT(double(tp) / (tp + fn), 0.98);  // recall
  EXPECT_GT(double(tp) / (tp + fp), 0.97);  // precision
}

TEST(BackgroundModelTest, GrayscalePath) {
  const Mixture mix = MakeMixture(23, 40, 30, 1, {-40, 0, 40});
  const auto frames = SampleBackground<GrayImage>(mix, 20, 24);
  BackgroundModelOptions options;
  options.colour = false;
  const BackgroundModel model = BackgroundModel::Learn("gray_cam", frames, options);
  EXPECT_EQ(model.num_channels(), 1);
  EXPECT_EQ(model.BytesPerPixel(), 24u);
  int within = 0;
  for (int p = 0; p < 40 * 30; ++p)
    for (int i = 0; i < 3; ++i)
      within += std::abs(model.Mean(p, i, 0) - mix.mean[mix.Index(p, i, 0)]) <
                3.5 * mix.sigma[mix.Index(p, i, 0)] / 4.0 + 0.15;
  EXPECT_GT(within, 0.995 * 3 * 40 * 30);
  RandomStream random(25);
  GrayImage frame = SampleFrame<GrayImage>(mix, 2, &random);
  for (int y = 5; y < 20; ++y)
    for (int x = 5; x < 25; ++x) {
      // 50 levels beyond the farthest background mean of the pixel (>= 8 sigmas from all).
      const std::size_t p = static_cast<std::size_t>(y) * 40 + x;
      double low = 255, high = 0;
      for (int i = 0; i < 3; ++i) {
        low = std::min(low, mix.mean[mix.Index(p, i, 0)]);
        high = std::max(high, mix.mean[mix.Index(p, i, 0)]);
      }
      frame.at(x, y) = static_cast<std::uint8_t>(high + 50 <= 255 ? high + 50 : low - 50);
    }
  GrayImage mask;
  model.Classify(frame, &mask);
  int inside = 0, outside = 0;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x)
      (x >= 5 && x < 25 && y >= 5 && y < 20 ? inside : outside) += mask.at(x, y) == 255;
  EXPECT_GT(inside, 0.9 * 300);
  EXPECT_LT(outside, 0.02 * 900);
  // Colour frames given to a grayscale model are converted to luma, as in learning.
  std::vector<RgbImage> colour_frames;
  std::vector<GrayImage> luma_frames;
  RandomStream colour_random(26);
  for (int f = 0; f < 15; ++f) {
    RgbImage c(20, 10);
    for (std::uint8_t& v : c.data) v = static_cast<std::uint8_t>(100 + colour_random.Index(20) + 40 * (f / 5));
    GrayImage g(20, 10);
    for (std::size_t p = 0; p < g.NumPixels(); ++p)
      g.data[p] = static_cast<std::uint8_t>((299 * c.data[3 * p] + 587 * c.data[3 * p + 1] +
                                             114 * c.data[3 * p + 2] + 500) / 1000);
    colour_frames.push_back(c);
    luma_frames.push_back(g);
  }
  const BackgroundModel from_colour = BackgroundModel::Learn("c", colour_frames, options);
  const BackgroundModel from_luma = BackgroundModel::Learn("c", luma_frames, options);
  EXPECT_EQ(from_colour.log_threshold(), from_luma.log_threshold());
  GrayImage mask_colour, mask_luma;
  from_colour.Classify(colour_frames[3], &mask_colour);
  from_luma.Classify(luma_frames[3], &mask_luma);
  EXPECT_EQ(mask_colour, mask_luma);
  for (int p = 0; p < 200; p += 13)
    EXPECT_EQ(from_colour.Mean(p, 1, 0), from_luma.Mean(p, 1, 0));
}

TEST(BackgroundModelTest, ShadowSuppressionKeepsColouredRegion) {
  const Mixture mix = MakeMixture(29, 60, 40, 3, {-10, 0, 10}, 90, 200, 2.5, 5.0);
  const auto frames = SampleBackground<RgbImage>(mix, 20, 30);
  BackgroundModelOptions options;
  options.shadow.enabled = true;
  options.shadow.mask_value = 128;
  const BackgroundModel model = BackgroundModel::Learn("cam1", frames, options);
  RandomStream random(31);
  RgbImage frame = SampleFrame<RgbImage>(mix, 1, &random);
  // Left half of rows 10..30: a shadow (0.7 x the background, noise scaled too). Right half: the
  // same brightness change but with a hue shift (red up, blue down): an object, not a shadow.
  for (int y = 10; y < 30; ++y) {
    for (int x = 0; x < 60; ++x) {
      const std::size_t p = static_cast<std::size_t>(y) * 60 + x;
      for (int c = 0; c < 3; ++c) {
        const double u = mix.mean[mix.Index(p, 1, c)], s = mix.sigma[mix.Index(p, 1, c)];
        double v = 0.7 * (u + s * random.Normal());
        if (x >= 30) v += c == 0 ? 45 : (c == 2 ? -45 : 0);
        frame.at(x, y, c) = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
      }
    }
  }
  GrayImage mask;
  const ClassifyStats stats = model.Classify(frame, &mask);
  int shadow_fg = 0, shadow_marked = 0, object_fg = 0;
  for (int y = 10; y < 30; ++y) {
    for (int x = 0; x < 60; ++x) {
      if (x < 30) {
        shadow_fg += mask.at(x, y) == 255;
        shadow_marked += mask.at(x, y) == 128;
      } else {
        object_fg += mask.at(x, y) == 255;
      }
    }
  }
  EXPECT_LT(shadow_fg, 0.03 * 600);
  EXPECT_GT(shadow_marked, 0.95 * 600);
  EXPECT_GT(object_fg, 0.97 * 600);
  EXPECT_EQ(stats.shadow_pixels, std::count(mask.data.begin(), mask.data.end(), 128));
  // Without suppression the shadow is foreground.
  BackgroundModel plain = model;
  plain.set_shadow_options({});
  plain.Classify(frame, &mask);
  int plain_shadow_fg = 0;
  for (int y = 10; y < 30; ++y)
    for (int x = 0; x < 30; ++x) plain_shadow_fg += mask.at(x, y) == 255;
  EXPECT_GT(plain_shadow_fg, 0.97 * 600);
}

// x -> clamp(round(f(x))) on every value of a frame.
template <typename ImageT, typename F>
ImageT MapValues(ImageT frame, F f) {
  for (std::uint8_t& v : frame.data)
    v = static_cast<std::uint8_t>(std::clamp(std::lround(f(static_cast<double>(v))), 0L, 255L));
  return frame;
}

double ForegroundFraction(const GrayImage& mask) {
  return double(std::count(mask.data.begin(), mask.data.end(), 255)) / mask.data.size();
}

// A global gain change (auto-exposure) of 1.15 with a person-sized foreground square: background
// with compensation, foreground without; the square stays foreground either way.
TEST(BackgroundModelTest, GainCompensationUndoesGlobalGain) {
  for (const int d : {3, 1}) {
    SCOPED_TRACE(d == 3 ? "colour" : "gray");
    const Mixture mix = MakeMixture(41, 96, 72, d, {-3, 0, 3});
    BackgroundModelOptions options;
    options.colour = d == 3;
    options.gain.enabled = true;
    options.gain.grid_step = 4;
    RandomStream random(43);
    BackgroundModel model;
    GrayImage mask;
    ClassifyStats with, without;
    double estimated = 0;
    auto classify = [&](const auto& frame) { return model.Classify(frame, &mask); };
    auto run = [&](const auto& background, auto frame) {
      model = BackgroundModel::Learn("cam1", background, options);
      frame = MapValues(frame, [](double v) { return 1.15 * v; });
      for (int y = 20; y < 50; ++y)  // 12% of the image: random values
        for (int x = 30; x < 60; ++x)
          for (int c = 0; c < d; ++c) frame.data[(y * 96 + x) * d + c] = static_cast<std::uint8_t>(random.Index(256));
      estimated = model.EstimateGain(frame);
      with = classify(frame);
      int square = 0;
      for (int y = 20; y < 50; ++y)
        for (int x = 30; x < 60; ++x) square += mask.at(x, y) == 255;
      EXPECT_GT(square, (d == 3 ? 0.95 : 0.75) * 900);  // gray: 1-D, random values match more often
      GainCompensationOptions off = options.gain;
      off.enabled = false;
      model.set_gain_options(off);
      without = classify(frame);
      EXPECT_EQ(model.EstimateGain(frame), 1.0);
    };
    if (d == 3) {
      run(SampleBackground<RgbImage>(mix, 20, 42), SampleFrame<RgbImage>(mix, 1, &random));
    } else {
      run(SampleBackground<GrayImage>(mix, 20, 42), SampleFrame<GrayImage>(mix, 1, &random));
    }
    EXPECT_NEAR(estimated, 1.15, 0.01);
    EXPECT_NEAR(with.gain, 1.15, 0.01);
    EXPECT_EQ(without.gain, 1.0);
    const double square_fraction = 900.0 / (96 * 72);
    EXPECT_LT(double(with.foreground_pixels) / with.pixels, square_fraction + 0.005);
    EXPECT_GT(double(without.foreground_pixels) / without.pixels, square_fraction + 0.4);
  }
}

// A contrast change of a real camera's exposure: dark levels drop much more than bright ones,
// x = u (0.55 + 0.45 u / 255). The tone curve undoes it; one gain cannot.
TEST(BackgroundModelTest, ToneCurveUndoesExposureChange) {
  const Mixture mix = MakeMixture(47, 160, 120, 3, {-3, 0, 3}, 40, 230);
  const auto frames = SampleBackground<RgbImage>(mix, 20, 48);
  BackgroundModelOptions options;
  options.gain.enabled = true;
  options.gain.grid_step = 4;
  BackgroundModel model = BackgroundModel::Learn("cam1", frames, options);
  RandomStream random(49);
  const RgbImage plain = SampleFrame<RgbImage>(mix, 1, &random);
  const RgbImage exposed = MapValues(plain, [](double v) { return v * (0.55 + 0.45 * v / 255); });
  GrayImage mask;
  // An unchanged frame is a pure gain (g ~ 1, no table).
  const ClassifyStats same = model.Classify(plain, &mask);
  EXPECT_FALSE(same.tone_curve);
  EXPECT_NEAR(same.gain, 1.0, 0.01);
  const ClassifyStats tone = model.Classify(exposed, &mask);
  EXPECT_TRUE(tone.tone_curve);
  EXPECT_LT(ForegroundFraction(mask), 0.01);
  GainCompensationOptions gain_only = options.gain;
  gain_only.tone_curve = false;
  model.set_gain_options(gain_only);
  const ClassifyStats single = model.Classify(exposed, &mask);
  EXPECT_FALSE(single.tone_curve);
  EXPECT_LT(single.gain, 0.95);
  EXPECT_GT(ForegroundFraction(mask), 0.3);
  // Bad tone options are rejected.
  GainCompensationOptions bad = options.gain;
  bad.level_bins = BackgroundModel::kMaxLevelBins + 1;
  EXPECT_THROW(model.set_gain_options(bad), InvalidInputError);
  bad = options.gain;
  bad.min_bin_samples = 0;
  EXPECT_THROW(model.set_gain_options(bad), InvalidInputError);
}

// The vectorised float shadow test agrees with the double reference (IsShadowPixel) on
// foreground pixels of every kind: shadows, brightened pixels, hue shifts.
TEST(BackgroundModelTest, ShadowKernelMatchesDoubleReference) {
  const Mixture mix = MakeMixture(53, 64, 48, 3, {-12, 0, 12}, 70, 220, 2.5, 6.0);
  BackgroundModelOptions options;
  options.shadow.enabled = true;
  options.shadow.mask_value = 128;
  const BackgroundModel model =
      BackgroundModel::Learn("cam1", SampleBackground<RgbImage>(mix, 20, 54), options);
  RandomStream random(55);
  RgbImage frame = SampleFrame<RgbImage>(mix, 0, &random);
  for (std::size_t p = 0; p < frame.NumPixels(); ++p) {
    const double alpha = random.Uniform(0.3, 1.1), hue = random.Uniform() < 0.5 ? 0 : random.Uniform(-30, 30);
    for (int c = 0; c < 3; ++c) {
      const double v = alpha * frame.data[p * 3 + c] + (c == 0 ? hue : c == 2 ? -hue : 0);
      frame.data[p * 3 + c] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  }
  GrayImage mask;
  const ClassifyStats stats = model.Classify(frame, &mask);
  int tested = 0, shadows = 0, mismatches = 0;
  for (std::size_t p = 0; p < frame.NumPixels(); ++p) {
    if (mask.data[p] == 0) continue;  // background by density: the shadow test does not run
    const double x[3] = {double(frame.data[p * 3]), double(frame.data[p * 3 + 1]), double(frame.data[p * 3 + 2])};
    const bool reference = model.IsShadowPixel(static_cast<int>(p), x);
    ++tested;
    shadows += reference;
    mismatches += reference != (mask.data[p] == 128);
  }
  EXPECT_GT(tested, 1000);
  EXPECT_GT(shadows, 200);
  EXPECT_LT(shadows, tested - 200);
  EXPECT_LE(mismatches, tested / 1000);
  EXPECT_EQ(stats.shadow_pixels, std::count(mask.data.begin(), mask.data.end(), 128));
}

TEST(BackgroundModelTest, StreamRunsInPlaceWithBoundedState) {
  const Mixture mix = MakeMixture(37, 64, 48, 3, {-20, 0, 20});
  const auto frames = SampleBackground<RgbImage>(mix, 10, 38);
  const BackgroundModel model = BackgroundModel::Learn("cam1", frames, {});
  EXPECT_EQ(model.BytesPerPixel(), 48u);
  EXPECT_EQ(model.StateBytes(), 48u * 64 * 48);  // 3072 pixels = 12 whole tiles
  GrayImage mask(64, 48);
  const std::uint8_t* buffer = mask.data.data();
  RandomStream random(39);
  RgbImage frame = SampleFrame<RgbImage>(mix, 0, &random);
  for (int f = 0; f < 300; ++f) {
    frame.data[f % frame.data.size()] ^= 0x55;
    model.Classify(frame, &mask, nullptr, f);
    ASSERT_EQ(mask.data.data(), buffer);
  }
  EXPECT_EQ(model.StateBytes(), 48u * 64 * 48);
}

TEST(BackgroundModelTest, UserThresholdOverridesLearning) {
  const Mixture mix = MakeMixture(41, 20, 10, 3, {-20, 0, 20});
  const auto frames = SampleBackground<RgbImage>(mix, 2, 42);
  BackgroundModelOptions options;
  options.log_threshold = -25.0;
  BackgroundLearnSummary summary;
  const BackgroundModel model = BackgroundModel::Learn("cam1", frames, options, &summary);
  EXPECT_EQ(model.log_threshold(), -25.0);
  EXPECT_FALSE(summary.threshold_learned);
  EXPECT_EQ(summary.num_training_frames, 6);
}

TEST(BackgroundModelTest, BadInputsNameCameraAndFrame) {
  const Mixture mix = MakeMixture(43, 20, 10, 3, {-20, 0, 20});
  auto frames = SampleBackground<RgbImage>(mix, 5, 44);
  // Too few frames: the message names the camera and the exact count needed.
  int needed = 0;
  for (int n = 1; n <= 15; ++n) {
    try {
      BackgroundModel::Learn("cam7", std::span<const RgbImage>(frames.data(), n), {});
      needed = n;
      break;
    } catch (const InvalidInputError& e) {
      EXPECT_THAT(e.what(), AllOf(HasSubstr("cam7"), HasSubstr("needed")));
    }
  }
  ASSERT_GT(needed, 3);
  try {
    BackgroundModel::Learn("cam7", std::span<const RgbImage>(frames.data(), needed - 1), {});
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(fmt::format("{} needed", needed)));
  }
  EXPECT_THROW(BackgroundModel::Learn("cam7", std::span<const RgbImage>(), {}), InvalidInputError);
  // Frames of different sizes.
  auto mixed = frames;
  mixed[4] = RgbImage(21, 10);
  try {
    BackgroundModel::Learn("cam7", mixed, {});
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("cam7"), HasSubstr("frame 4 is 21x10"), HasSubstr("20x10")));
  }
  // Inconsistent image buffer.
  mixed = frames;
  mixed[2].data.pop_back();
  EXPECT_THROW(BackgroundModel::Learn("cam7", mixed, {}), InvalidInputError);
  // Grayscale frames for a colour model.
  std::vector<GrayImage> gray(15, GrayImage(20, 10, 100));
  try {
    BackgroundModel::Learn("cam7", gray, {});
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("cam7"), HasSubstr("grayscale")));
  }
  // Classification: wrong kind and size of frame.
  const BackgroundModel model = BackgroundModel::Learn("cam7", frames, {});
  GrayImage mask;
  try {
    model.Classify(gray[0], &mask, nullptr, 12);
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("cam7"), HasSubstr("frame 12"), HasSubstr("grayscale")));
  }
  try {
    model.Classify(RgbImage(40, 10), &mask, nullptr, 3);
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("cam7"), HasSubstr("frame 3 is 40x10"), HasSubstr("20x10")));
  }
  EXPECT_THROW(BackgroundModel().Classify(frames[0], &mask), InvalidInputError);
  // Bad options.
  BackgroundModelOptions bad;
  bad.num_components = 0;
  EXPECT_THROW(BackgroundModel::Learn("cam7", frames, bad), InvalidInputError);
  bad = {};
  bad.false_positive_rate = 1.5;
  EXPECT_THROW(BackgroundModel::Learn("cam7", frames, bad), InvalidInputError);
  bad = {};
  bad.shadow.min_brightness = 0.99;
  EXPECT_THROW(BackgroundModel::Learn("cam7", frames, bad), InvalidInputError);
  bad = {};
  bad.log_threshold = std::nan("");
  EXPECT_THROW(BackgroundModel::Learn("cam7", frames, bad), InvalidInputError);
}

}  // namespace
}  // namespace markerless
