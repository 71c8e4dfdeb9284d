// Segmentation quality on synthetic captures (synth/capture_synthesizer.h) against their exact
// ground-truth masks, for this model (CaptureSegmenter: static mixture, one component per
// background period) and for OpenCV's BackgroundSubtractorMOG2 trained on the same background
// frames, raw and after the same clean-up (mask_cleanup.h); then frames per second of both at
// the capture's size, one thread.
//
// Captures (all: 4-camera ring, the built-in humanoid walk, sensor noise on, 3 background
// periods of 20 frames with period gains differing by up to 4%):
//   procedural          textured room, no floor shadows
//   procedural+shadows  the same room with the actor's soft floor shadows
//   video               crops of ../shared/data/sports2d/demo.mp4 (moving real footage)
// MOG2: OpenCV defaults (history 500, varThreshold 16, shadow detection on: its shadow label
// 127 counts as background, like ours), trained with learningRate -1 on the background frames in
// order, applied with learningRate 0 to the test frames. Pixels: a mask pixel is foreground when
// it is 255 (mask_metrics.h); counts are summed over all frames and cameras.
//
// Usage: segment_quality_bench [--size WxH] [--frames N] [--work DIR] [--dump DIR] [--dump-every N]
//   [--fpr F] [--min-sigma S] [--opening R] [--closing R] [--max-hole F] [--keep F] [--no-gain]
//   [--no-tone] [--level-bins N] [--max-gain-change F]
//   --dump DIR writes frame, ground truth and masks of a few frames as PNG for inspection.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <opencv2/core.hpp>
#include <opencv2/video/background_segm.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "markerless/body/body_builders.h"
#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/image/image_io.h"
#include "markerless/io/capture.h"
#include "markerless/segment/capture_segmenter.h"
#include "markerless/segment/mask_cleanup.h"
#include "markerless/segment/mask_metrics.h"
#include "markerless/synth/capture_synthesizer.h"
#include "markerless/util/data_path.h"
#include "markerless/util/timer.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;

struct Config {
  int width = 640, height = 480;
  int frames = 40;
  fs::path work = fs::temp_directory_path() / "markerless_segment_quality";
  fs::path dump;
  int dump_every = 13;  // --dump-every: frames dumped (frame % this == 0)
  bool verbose = false;
  BackgroundModelOptions model = CaptureModelDefaults();  // --fpr, --min-sigma: to try others
  MaskCleanupOptions cleanup = CaptureCleanupDefaults();  // --opening, --closing, --max-hole  // per (camera, frame) counts of the raw masks of ours
};

struct CaptureSpec {
  std::string name;
  std::string backdrop;
  bool shadows;
};

struct Row {
  MaskMetrics raw, cleaned;
};

// The capture's frames of one camera, in memory (the bench times classification, not decoding).
struct CameraFrames {
  std::vector<RgbImage> background, test;
  std::vector<GrayImage> truth;
};

fs::path Synthesize(const Config& config, const CaptureSpec& spec) {
  const fs::path out = config.work / fmt::format("{}_{}x{}_{}", spec.name, config.width,
                                                 config.height, config.frames);
  if (fs::exists(out / kCaptureManifestFile)) return out;  // deterministic: reuse
  const Skeleton skeleton = MakeSampleHumanoid();
  // config.frames output frames at 60 Hz from a 120 Hz walk.
  const Motion motion = MakeWalkMotion(
      skeleton, {.duration_s = (2.0 * config.frames + 1) / 120.0, .frame_rate_hz = 120.0,
                 .path_radius_m = 1.0});
  const BodyModel body = MakeProceduralBody(skeleton);
  const Rig rig = MakePresetRig("ring:4", config.width, config.height);
  SynthOptions options;
  options.seed = 11;
  options.backdrop = spec.backdrop;
  options.render.shadows.enabled = spec.shadows;
  options.last_frame = 2 * (config.frames - 1);
  options.overwrite = true;
  fs::create_directories(config.work);
  const SynthSummary summary = SynthesizeCapture(skeleton, motion, body, rig, options, out);
  std::fprintf(stderr, "synthesised %s: %s\n", spec.name.c_str(), summary.ToString().c_str());
  return out;
}

cv::Mat Wrap(const RgbImage& image) {
  return cv::Mat(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.data.data()));
}

GrayImage FromMat(const cv::Mat& mat) {
  GrayImage image(mat.cols, mat.rows);
  for (int y = 0; y < mat.rows; ++y)
    std::memcpy(&image.data[static_cast<std::size_t>(y) * mat.cols], mat.ptr(y), mat.cols);
  return image;
}

void Dump(const Config& config, const std::string& what, int camera, int frame,
          const GrayImage& mask) {
  if (config.dump.empty() || frame % config.dump_every != 0) return;
  fs::create_directories(config.dump);
  WritePng(config.dump / fmt::format("{}_c{}_f{:02}.png", what, camera, frame), mask);
}

struct Speed {
  double ours_ms = 0, ours_cleaned_ms = 0, mog2_ms = 0;
};

void PrintRow(const std::string& capture, const std::string& method, const MaskMetrics& m) {
  std::printf("| %-19s | %-22s | %9.4f | %6.4f | %6.4f | %6.4f |\n", capture.c_str(), method.c_str(),
              m.Precision(), m.Recall(), m.F1(), m.Iou());
}

int Main(int argc, char** argv) {
  Config config;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", arg.c_str());
        std::exit(1);
      }
      return argv[++i];
    };
    if (arg == "--size") {
      const std::string size = next();
      if (std::sscanf(size.c_str(), "%dx%d", &config.width, &config.height) != 2) return 1;
    } else if (arg == "--frames") {
      config.frames = std::stoi(next());
    } else if (arg == "--work") {
      config.work = next();
    } else if (arg == "--fpr") {
      config.model.false_positive_rate = std::stod(next());
    } else if (arg == "--min-sigma") {
      config.model.min_sigma = std::stod(next());
    } else if (arg == "--opening") {
      config.cleanup.opening_radius = std::stoi(next());
    } else if (arg == "--closing") {
      config.cleanup.closing_radius = std::stoi(next());
    } else if (arg == "--max-hole") {
      config.cleanup.max_hole_area_fraction = std::stod(next());
    } else if (arg == "--keep") {
      config.cleanup.keep_fraction_of_largest = std::stod(next());
    } else if (arg == "--no-tone") {
      config.model.gain.tone_curve = false;
    } else if (arg == "--level-bins") {
      config.model.gain.level_bins = std::stoi(next());
    } else if (arg == "--max-gain-change") {
      config.model.gain.max_gain_change = std::stod(next());
    } else if (arg == "--no-gain") {
      config.model.gain.enabled = false;
    } else if (arg == "--verbose") {
      config.verbose = true;
    } else if (arg == "--dump-every") {
      config.dump_every = std::max(1, std::stoi(next()));
    } else if (arg == "--dump") {
      config.dump = next();
    } else {
      std::fprintf(stderr, "usage: %s [--size WxH] [--frames N] [--work DIR] [--dump DIR]\n", argv[0]);
      return 1;
    }
  }
  std::vector<CaptureSpec> specs = {{"procedural", "procedural", false},
                                    {"procedural+shadows", "procedural", true}};
  if (const auto data = SharedDataDir(); data && fs::exists(*data / "sports2d/demo.mp4")) {
    specs.push_back({"video", "video:" + (*data / "sports2d/demo.mp4").string(), true});
  } else {
    std::fprintf(stderr, "REAL DATA MISSING: %s/sports2d/demo.mp4; the video capture is left out\n",
                 SharedDataDirSetting().string().c_str());
  }

  cv::setNumThreads(1);
  std::printf("Segmentation quality, %dx%d, 4 cameras x %d frames, noise sigma 2, 3 x 20 "
              "background frames; model fpr %g, min_sigma %g; clean-up opening %d closing %d "
              "max hole %g keep %g; gain compensation %s\n\n",
              config.width, config.height, config.frames, config.model.false_positive_rate,
              config.model.min_sigma, config.cleanup.opening_radius, config.cleanup.closing_radius,
              config.cleanup.max_hole_area_fraction, config.cleanup.keep_fraction_of_largest,
              config.model.gain.enabled ? "on" : "off");
  std::printf("| capture             | method                 | precision | recall |   F1   |  IoU   |\n");
  std::printf("|---------------------|------------------------|-----------|--------|--------|--------|\n");
  Speed speed;
  int speed_frames = 0;
  for (const CaptureSpec& spec : specs) {
    const fs::path dir = Synthesize(config, spec);
    const Capture capture = Capture::Open(dir);
    Row ours, ours_shadow, mog2;
    for (int shadow_pass = 0; shadow_pass < 2; ++shadow_pass) {
      CaptureSegmenterOptions options;
      options.cleanup = false;  // raw masks here; cleaned below with the same cleaner as MOG2
      options.model = config.model;
      options.model.shadow.enabled = shadow_pass == 1;
      options.threads = 1;
      CaptureSegmenter segmenter(capture, options);
      Row& row = shadow_pass == 0 ? ours : ours_shadow;
      for (int camera = 0; camera < capture.NumCameras(); ++camera) {
        MaskCleaner cleaner(config.cleanup);
        GrayImage mask;
        for (int frame = 0; frame < capture.NumFrames(); ++frame) {
          const RgbImage image = capture.ReadFrame(camera, frame);
          const GrayImage truth = capture.ReadGroundTruthMask(camera, frame);
          const FrameSegmentStats stats = segmenter.Segment(camera, image, frame, &mask);
          row.raw.Add(mask, truth);
          if (config.verbose) {
            const MaskMetrics m = CompareMasks(mask, truth);
            std::fprintf(stderr, "%s pass %d camera %d frame %d: TP %lld FP %lld FN %lld gain %.4f\n",
                         spec.name.c_str(), shadow_pass, camera, frame, (long long)m.true_positives,
                         (long long)m.false_positives, (long long)m.false_negatives,
                         stats.classify.gain);
          }
          const std::string tag = shadow_pass == 0 ? "ours" : "ours_shadow";
          Dump(config, spec.name + "_" + tag + "_raw", camera, frame, mask);
          cleaner.Clean(&mask);
          row.cleaned.Add(mask, truth);
          if (config.verbose) {
            const MaskMetrics m = CompareMasks(mask, truth);
            std::fprintf(stderr, "%s pass %d camera %d frame %d cleaned: TP %lld FP %lld FN %lld\n",
                         spec.name.c_str(), shadow_pass, camera, frame, (long long)m.true_positives,
                         (long long)m.false_positives, (long long)m.false_negatives);
          }
          Dump(config, spec.name + "_" + tag + "_clean", camera, frame, mask);
          if (shadow_pass == 0) {
            Dump(config, spec.name + "_truth", camera, frame, truth);
            if (!config.dump.empty() && frame % config.dump_every == 0)
              WritePng(config.dump / fmt::format("{}_frame_c{}_f{:02}.png", spec.name, camera, frame),
                       image);
          }
        }
      }
    }
    // MOG2 on the same frames, and the timing of both on camera 0's frames.
    for (int camera = 0; camera < capture.NumCameras(); ++camera) {
      CameraFrames data;
      for (int i = 0; i < capture.NumBackgroundFrames(); ++i)
        data.background.push_back(capture.ReadBackgroundFrame(camera, i));
      for (int frame = 0; frame < capture.NumFrames(); ++frame) {
        data.test.push_back(capture.ReadFrame(camera, frame));
        data.truth.push_back(capture.ReadGroundTruthMask(camera, frame));
      }
      cv::Ptr<cv::BackgroundSubtractorMOG2> subtractor = cv::createBackgroundSubtractorMOG2();
      cv::Mat foreground;
      for (const RgbImage& image : data.background) subtractor->apply(Wrap(image), foreground, -1);
      MaskCleaner cleaner(config.cleanup);
      Timer mog2_timer;
      std::vector<GrayImage> masks;
      for (const RgbImage& image : data.test) {
        subtractor->apply(Wrap(image), foreground, 0.0);
        masks.push_back(FromMat(foreground));
      }
      const double mog2_seconds = mog2_timer.ElapsedSeconds();
      for (std::size_t f = 0; f < masks.size(); ++f) {
        mog2.raw.Add(masks[f], data.truth[f]);
        Dump(config, spec.name + "_mog2_raw", camera, static_cast<int>(f), masks[f]);
        cleaner.Clean(&masks[f]);
        mog2.cleaned.Add(masks[f], data.truth[f]);
        Dump(config, spec.name + "_mog2_clean", camera, static_cast<int>(f), masks[f]);
      }
      if (camera == 0 && config.width == 640 && config.height == 480) {
        // Our model, one thread: classify only, then classify + clean-up.
        BackgroundModelOptions model_options = config.model;
        const BackgroundModel model = BackgroundModel::Learn("cam0", data.background, model_options);
        GrayImage mask;
        model.Classify(data.test[0], &mask);  // warm-up
        constexpr int kRepeats = 5;
        Timer ours_timer;
        for (int r = 0; r < kRepeats; ++r)
          for (const RgbImage& image : data.test) model.Classify(image, &mask);
        speed.ours_ms += 1e3 * ours_timer.ElapsedSeconds() / kRepeats;
        Timer cleaned_timer;
        for (const RgbImage& image : data.test) {
          model.Classify(image, &mask);
          cleaner.Clean(&mask);
        }
        speed.ours_cleaned_ms += 1e3 * cleaned_timer.ElapsedSeconds();
        speed.mog2_ms += 1e3 * mog2_seconds;
        speed_frames += static_cast<int>(data.test.size());
      }
    }
    PrintRow(spec.name, "ours raw", ours.raw);
    PrintRow(spec.name, "ours cleaned", ours.cleaned);
    PrintRow(spec.name, "ours+shadows raw", ours_shadow.raw);
    PrintRow(spec.name, "ours+shadows cleaned", ours_shadow.cleaned);
    PrintRow(spec.name, "MOG2 raw", mog2.raw);
    PrintRow(spec.name, "MOG2 cleaned", mog2.cleaned);
    std::fflush(stdout);
  }
  if (speed_frames > 0) {
    const double ours = speed.ours_ms / speed_frames, cleaned = speed.ours_cleaned_ms / speed_frames,
                 mog2 = speed.mog2_ms / speed_frames;
    std::printf("\nSpeed at 640x480 colour, one thread, %d frames (camera 0 of each capture):\n",
                speed_frames);
    std::printf("  ours classify          %7.3f ms/frame  %7.0f fps\n", ours, 1e3 / ours);
    std::printf("  ours classify+cleanup  %7.3f ms/frame  %7.0f fps\n", cleaned, 1e3 / cleaned);
    std::printf("  MOG2 apply (rate 0)    %7.3f ms/frame  %7.0f fps   (ours %.1fx faster)\n", mog2,
                1e3 / mog2, mog2 / ours);
  }
  return 0;
}

}  // namespace
}  // namespace markerless

int main(int argc, char** argv) {
  try {
    return markerless::Main(argc, argv);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "segment_quality_bench: %s\n", error.what());
    return 2;
  }
}
