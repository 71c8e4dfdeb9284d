// Background subtraction per 640x480 frame, one thread: this static mixture model (Classify)
// against OpenCV's BackgroundSubtractorMOG2 (apply with learningRate 0 after training on the same
// background frames), plus learning time and mask clean-up. Target: Classify >= 3x MOG2's
// throughput (about 0.4 ms per colour frame here).
//
// Frames are generated here: a textured background (smooth gradients, sinusoids and blocks) in
// three lighting periods (gain 0.92 / 1.0 / 1.07), Gaussian sensor noise sigma = 3 levels, and
// for the test frames a textured elliptical blob moving across the image. The counters f1 are
// per-pixel F1 of the raw mask against the blob on the test frames (a sanity figure; the quality
// table on synthetic captures is `markerless segment --eval`).
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <opencv2/video/background_segm.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "markerless/segment/background_model.h"
#include "markerless/segment/mask_cleanup.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

constexpr int kWidth = 640, kHeight = 480;
constexpr int kBackgroundFrames = 60;  // 3 periods of 20
constexpr int kTestFrames = 16;

struct Data {
  std::vector<RgbImage> background;
  std::vector<RgbImage> test;
  std::vector<GrayImage> truth;  // 255 inside the blob
  std::vector<GrayImage> background_gray, test_gray;
};

GrayImage ToGray(const RgbImage& rgb) {
  GrayImage gray(rgb.width, rgb.height);
  for (std::size_t p = 0; p < gray.NumPixels(); ++p)
    gray.data[p] = static_cast<std::uint8_t>(
        (299 * rgb.data[3 * p] + 587 * rgb.data[3 * p + 1] + 114 * rgb.data[3 * p + 2] + 500) / 1000);
  return gray;
}

const Data& GetData() {
  static const Data data = [] {
    Data d;
    RandomStream texture_random(1, 0);
    // Base texture: values in about [30, 220] per channel.
    std::vector<float> base(static_cast<std::size_t>(kWidth) * kHeight * 3);
    std::vector<float> blocks(static_cast<std::size_t>(20) * 15 * 3);
    for (float& b : blocks) b = static_cast<float>(texture_random.Uniform(-40, 40));
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        for (int c = 0; c < 3; ++c) {
          const double v = 120 + 50 * std::sin(0.021 * x * (c + 1) + 0.7 * c) * std::cos(0.017 * y + c) +
                           30.0 * y / kHeight + blocks[((y / 32) * 20 + x / 32) * 3 + c];
          base[(static_cast<std::size_t>(y) * kWidth + x) * 3 + c] = static_cast<float>(std::clamp(v, 30.0, 220.0));
        }
      }
    }
    auto render = [&](double gain, RandomStream* noise) {
      RgbImage frame(kWidth, kHeight);
      for (std::size_t i = 0; i < frame.data.size(); ++i) {
        const double v = gain * base[i] + 3.0 * noise->Normal();
        frame.data[i] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
      }
      return frame;
    };
    const double gains[3] = {0.92, 1.0, 1.07};
    RandomStream noise(2, 0);
    for (int f = 0; f < kBackgroundFrames; ++f) d.background.push_back(render(gains[f * 3 / kBackgroundFrames], &noise));
    for (int f = 0; f < kTestFrames; ++f) {
      RgbImage frame = render(gains[f % 3], &noise);
      GrayImage truth(kWidth, kHeight, 0);
      const double cx = 120 + 400.0 * f / kTestFrames, cy = 240, rx = 60, ry = 150;
      for (int y = 0; y < kHeight; ++y) {
        for (int x = 0; x < kWidth; ++x) {
          const double u = (x - cx) / rx, v = (y - cy) / ry;
          if (u * u + v * v > 1) continue;
          truth.at(x, y) = 255;
          // Clothing: a striped texture in its own colours.
          const int stripe = (y / 12) % 3;
          const int colours[3][3] = {{200, 60, 50}, {40, 70, 160}, {230, 210, 190}};
          for (int c = 0; c < 3; ++c)
            frame.at(x, y, c) = static_cast<std::uint8_t>(std::clamp(colours[stripe][c] + 6.0 * noise.Normal(), 0.0, 255.0));
        }
      }
      d.test.push_back(std::move(frame));
      d.truth.push_back(std::move(truth));
    }
    for (const RgbImage& f : d.background) d.background_gray.push_back(ToGray(f));
    for (const RgbImage& f : d.test) d.test_gray.push_back(ToGray(f));
    return d;
  }();
  return data;
}

double F1(const GrayImage& mask, const GrayImage& truth) {
  std::int64_t tp = 0, fp = 0, fn = 0;
  for (std::size_t p = 0; p < mask.data.size(); ++p) {
    const bool m = mask.data[p] == 255, t = truth.data[p] == 255;
    tp += m && t;
    fp += m && !t;
    fn += !m && t;
  }
  return tp == 0 ? 0.0 : 2.0 * tp / (2.0 * tp + fp + fn);
}

const BackgroundModel& Model(bool colour, bool shadows) {
  static const BackgroundModel models[2][2] = {
      {[] {
         BackgroundModelOptions o;
         o.colour = false;
         return BackgroundModel::Learn("bench", GetData().background_gray, o);
       }(),
       BackgroundModel()},
      {BackgroundModel::Learn("bench", GetData().background, {}), [] {
         BackgroundModelOptions o;
         o.shadow.enabled = true;
         return BackgroundModel::Learn("bench", GetData().background, o);
       }()}};
  return models[colour][shadows];
}

// Colour with the capture defaults' classification options: gain compensation (tone curve
// allowed) and shadow suppression.
const BackgroundModel& GainModel() {
  static const BackgroundModel model = [] {
    BackgroundModelOptions o;
    o.shadow.enabled = true;
    o.gain.enabled = true;
    return BackgroundModel::Learn("bench", GetData().background, o);
  }();
  return model;
}

void BM_ClassifyGainShadows(benchmark::State& state) {
  const Data& data = GetData();
  const BackgroundModel& model = GainModel();
  GrayImage mask(kWidth, kHeight);
  std::int64_t tone = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    const ClassifyStats stats = model.Classify(data.test[i++ % kTestFrames], &mask);
    tone += stats.tone_curve;
    benchmark::DoNotOptimize(mask.data.data());
    benchmark::ClobberMemory();
  }
  double f1 = 0;
  for (int f = 0; f < kTestFrames; ++f) {
    model.Classify(data.test[f], &mask);
    f1 += F1(mask, data.truth[f]) / kTestFrames;
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["tone_fraction"] = double(tone) / std::max<std::int64_t>(state.iterations(), 1);
  state.counters["f1"] = f1;
}

void BM_Classify(benchmark::State& state, bool colour, bool shadows) {
  const Data& data = GetData();
  const BackgroundModel& model = Model(colour, shadows);
  GrayImage mask(kWidth, kHeight);
  std::int64_t exact = 0, pixels = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t f = i++ % kTestFrames;
    const ClassifyStats stats = colour ? model.Classify(data.test[f], &mask) : model.Classify(data.test_gray[f], &mask);
    exact += stats.exact_evaluations;
    pixels += stats.pixels;
    benchmark::DoNotOptimize(mask.data.data());
    benchmark::ClobberMemory();
  }
  double f1 = 0;
  for (int f = 0; f < kTestFrames; ++f) {
    colour ? model.Classify(data.test[f], &mask) : model.Classify(data.test_gray[f], &mask);
    f1 += F1(mask, data.truth[f]) / kTestFrames;
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["exact_fraction"] = double(exact) / std::max<std::int64_t>(pixels, 1);
  state.counters["state_MB"] = model.StateBytes() / 1e6;
  state.counters["f1"] = f1;
}

void BM_Mog2(benchmark::State& state, bool colour, bool shadows) {
  cv::setNumThreads(1);
  const Data& data = GetData();
  cv::Ptr<cv::BackgroundSubtractorMOG2> mog2 =
      cv::createBackgroundSubtractorMOG2(kBackgroundFrames, 16.0, shadows);
  const int type = colour ? CV_8UC3 : CV_8UC1;
  auto wrap = [&](int f, bool background) {
    const std::uint8_t* p = colour ? (background ? data.background[f].data.data() : data.test[f].data.data())
                                   : (background ? data.background_gray[f].data.data() : data.test_gray[f].data.data());
    return cv::Mat(kHeight, kWidth, type, const_cast<std::uint8_t*>(p));
  };
  cv::Mat fg;
  for (int f = 0; f < kBackgroundFrames; ++f) mog2->apply(wrap(f, true), fg, -1);  // training
  std::size_t i = 0;
  for (auto _ : state) {
    mog2->apply(wrap(static_cast<int>(i++ % kTestFrames), false), fg, 0.0);
    benchmark::DoNotOptimize(fg.data);
    benchmark::ClobberMemory();
  }
  double f1 = 0;
  GrayImage mask(kWidth, kHeight);
  for (int f = 0; f < kTestFrames; ++f) {
    mog2->apply(wrap(f, false), fg, 0.0);
    std::copy(fg.data, fg.data + mask.data.size(), mask.data.begin());
    f1 += F1(mask, data.truth[f]) / kTestFrames;
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["f1"] = f1;
}

void BM_Learn(benchmark::State& state, bool colour, int em_iterations) {
  const Data& data = GetData();
  BackgroundModelOptions options;
  options.colour = colour;
  options.em_iterations = em_iterations;
  for (auto _ : state) {
    BackgroundModel model = colour ? BackgroundModel::Learn("bench", data.background, options)
                                   : BackgroundModel::Learn("bench", data.background_gray, options);
    benchmark::DoNotOptimize(model.log_threshold());
  }
  state.counters["frames"] = kBackgroundFrames;
}

void BM_Mog2Train(benchmark::State& state) {
  cv::setNumThreads(1);
  const Data& data = GetData();
  for (auto _ : state) {
    cv::Ptr<cv::BackgroundSubtractorMOG2> mog2 = cv::createBackgroundSubtractorMOG2(kBackgroundFrames, 16.0, false);
    cv::Mat fg;
    for (int f = 0; f < kBackgroundFrames; ++f)
      mog2->apply(cv::Mat(kHeight, kWidth, CV_8UC3, const_cast<std::uint8_t*>(data.background[f].data.data())), fg, -1);
    benchmark::DoNotOptimize(fg.data);
  }
  state.counters["frames"] = kBackgroundFrames;
}

void BM_CleanMask(benchmark::State& state) {
  const Data& data = GetData();
  const BackgroundModel& model = Model(true, false);
  std::vector<GrayImage> masks(kTestFrames);
  for (int f = 0; f < kTestFrames; ++f) model.Classify(data.test[f], &masks[f]);
  MaskCleaner cleaner;
  GrayImage mask;
  double f1 = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t f = i++ % kTestFrames;
    mask = masks[f];
    cleaner.Clean(&mask);
    benchmark::DoNotOptimize(mask.data.data());
    if (i <= kTestFrames) f1 += F1(mask, data.truth[f]);
  }
  state.counters["f1_cleaned"] = f1 / std::min<double>(kTestFrames, static_cast<double>(i));
}

BENCHMARK_CAPTURE(BM_Classify, colour, true, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Mog2, colour, true, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Classify, colour_shadows, true, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Mog2, colour_shadows, true, true)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClassifyGainShadows)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Classify, gray, false, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Mog2, gray, false, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Learn, colour_em2, true, 2)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_Learn, colour_em0, true, 0)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_Learn, gray_em2, false, 2)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_Mog2Train)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_CleanMask)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace markerless

BENCHMARK_MAIN();
