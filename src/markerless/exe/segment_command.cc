#include "markerless/exe/segment_command.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdio>
#include <memory>
#include <optional>

#include "markerless/exe/commands.h"
#include "markerless/image/image_io.h"
#include "markerless/io/capture.h"
#include "markerless/util/error.h"
#include "markerless/util/progress.h"
#include "markerless/util/staged_directory.h"

namespace markerless {

namespace fs = std::filesystem;

std::string SegmentCommandResult::EvalTable() const {
  if (camera_metrics.empty()) return "";
  std::string table = fmt::format("{:<12} {:>7} {:>9} {:>7} {:>7} {:>7}\n", "camera", "frames",
                                  "precision", "recall", "F1", "IoU");
  auto row = [&table](const std::string& name, const MaskMetrics& m) {
    table += fmt::format("{:<12} {:>7} {:>9.4f} {:>7.4f} {:>7.4f} {:>7.4f}\n", name, m.frames,
                         m.Precision(), m.Recall(), m.F1(), m.Iou());
  };
  for (std::size_t c = 0; c < camera_metrics.size(); ++c)
    row(c < summary.cameras.size() ? summary.cameras[c].camera : std::to_string(c), camera_metrics[c]);
  row("overall", overall);
  return table;
}

SegmentCommandResult RunSegmentImpl(const SegmentCommandOptions& options,
                                    const std::function<void(int done, int total)>& progress) {
  MARKERLESS_CHECK(!options.capture.empty(), "no capture folder given");
  CaptureSegmenterOptions segmenter_options = options.segmenter;
  segmenter_options.colour_mode = ParseSegmentColourMode(options.colour_mode);
  if (std::string why; !segmenter_options.Check(&why))
    MARKERLESS_THROW(InvalidInputError, "{}", why);
  // Cheap checks first: the output folder, then the capture.
  if (!options.out.empty() && fs::exists(options.out) && !options.overwrite)
    MARKERLESS_THROW(InvalidInputError, "{} exists; pass --overwrite to replace it",
                     options.out.string());
  const Capture capture = Capture::Open(options.capture);
  if (options.eval && !capture.HasGroundTruthMasks()) {
    MARKERLESS_THROW(InvalidInputError,
                     "--eval: capture {} has no ground-truth masks (\"ground_truth_masks\" in {})",
                     capture.dir().string(), kCaptureManifestFile);
  }
  CaptureSegmenter segmenter(capture, segmenter_options);

  const bool into_capture = options.out.empty();
  const fs::path final_dir = into_capture ? capture.dir() / "masks" : options.out;
  StagedDirectory staged(final_dir, /*overwrite=*/into_capture || options.overwrite);
  for (const Camera& camera : capture.rig().cameras) fs::create_directories(staged.staging() / camera.name);

  SegmentCommandResult result;
  result.masks_dir = final_dir;
  if (options.eval) result.camera_metrics.resize(capture.NumCameras());
  const std::vector<std::string> names = capture.rig().Names();
  result.summary = segmenter.SegmentAll(
      [&](int camera, int frame, const GrayImage& mask, const FrameSegmentStats&) {
        WritePng(staged.staging() / names[camera] / fmt::format("{:06}.png", frame), mask);
        if (options.eval) {
          // Calls for one camera are serial, so its metrics need no lock.
          result.camera_metrics[camera].Add(
              mask, capture.ReadGroundTruthMask(camera, frame),
              fmt::format("camera '{}' frame {}", names[camera], frame));
        }
      },
      progress);
  for (const MaskMetrics& metrics : result.camera_metrics) result.overall.Merge(metrics);
  staged.Commit();
  if (into_capture) {
    CaptureManifest manifest = capture.manifest();
    manifest.masks = ImageSequence("masks", capture.NumFrames());
    WriteCaptureManifest(capture.dir() / kCaptureManifestFile, manifest);
  }
  return result;
}

int RunSegment(int argc, char** argv) {
  CLI::App app(
      "Segment every frame of a capture into foreground masks: per camera a static Gaussian\n"
      "mixture (one component per background period) learned from the capture's background-only\n"
      "frames, a density threshold learned from held-back background frames (or given), then\n"
      "clean-up (opening, closing, small-blob removal, hole filling). Writes\n"
      "CAPTURE/masks/<camera>/NNNNNN.png (0 / 255) and sets capture.json's \"masks\", or writes\n"
      "DIR/<camera>/NNNNNN.png with --out DIR. Results are identical for any --threads.",
      "markerless segment");
  SegmentCommandOptions options;
  CaptureSegmenterOptions& segmenter = options.segmenter;
  app.add_option("capture", options.capture, "Capture folder (docs/CAPTURE_FORMAT.md)")
      ->required();
  app.add_option("--out,-o", options.out,
                 "Write the masks to DIR/<camera>/ instead of into the capture");
  app.add_flag("--overwrite", options.overwrite, "Replace an existing --out folder");
  std::optional<double> threshold;
  auto* threshold_option = app.add_option(
      "--threshold", threshold,
      "Density threshold log C [natural log of density over 8-bit levels^d]: a pixel is "
      "foreground when log p(x) < log C (default: learned from held-back background frames)");
  app.add_option("--fpr", segmenter.model.false_positive_rate,
                 "Target fraction of background pixels called foreground, from which log C is "
                 "learned")
      ->capture_default_str()
      ->excludes(threshold_option);
  bool no_cleanup = false;
  app.add_flag("--no-cleanup", no_cleanup, "Write the raw masks (no morphology, blobs, holes)");
  bool no_shadows = false;
  app.add_flag("--no-shadows", no_shadows,
               "Do not suppress shadows (by default darker pixels of the background's "
               "chromaticity are background)");
  bool no_gain = false;
  app.add_flag("--no-gain", no_gain,
               "Do not compensate each frame's global gain (auto-exposure, flicker)");
  app.add_option("--colour", options.colour_mode,
                 "Model colour: auto (grayscale model for cameras whose background frames have R = "
                 "G = B), colour, gray")
      ->check(CLI::IsMember({"auto", "colour", "color", "gray", "grey"}))
      ->capture_default_str();
  app.add_flag("--eval", options.eval,
               "Print precision, recall, F1 and IoU per camera and overall against "
               "ground_truth/masks");
  app.add_option("--threads", segmenter.threads, "Worker threads (0: all cores); output identical")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.footer(
      "Examples:\n"
      "  markerless segment walk_capture --eval\n"
      "  markerless segment walk_capture --no-shadows --fpr 1e-5 --out walk_masks --overwrite");
  CLI11_PARSE(app, argc, argv);
  if (threshold) segmenter.model.log_threshold = *threshold;
  segmenter.cleanup = !no_cleanup;
  if (no_shadows) segmenter.model.shadow.enabled = false;
  if (no_gain) segmenter.model.gain.enabled = false;

  std::unique_ptr<ProgressBar> bar;
  const SegmentCommandResult result = RunSegmentImpl(options, [&bar](int done, int total) {
    if (!bar) bar = std::make_unique<ProgressBar>("segment", total);
    bar->Update(done);
  });
  if (bar) bar->Finish();
  std::printf("%s; masks in %s\n", result.summary.ToString().c_str(),
              result.masks_dir.string().c_str());
  if (options.eval) std::printf("%s", result.EvalTable().c_str());
  return 0;
}

}  // namespace markerless
