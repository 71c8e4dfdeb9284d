// `markerless segment CAPTURE`: flags onto SegmentPipelineOptions (pipeline/segment_pipeline.h),
// a progress bar, the summary line and (--eval) the metrics table.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <optional>

#include "markerless/exe/cli_options.h"
#include "markerless/exe/commands.h"
#include "markerless/pipeline/segment_pipeline.h"

namespace markerless {

int RunSegment(int argc, char** argv) {
  CLI::App app(
      "Segment every frame of a capture into foreground masks: per camera a static Gaussian\n"
      "mixture (one component per background period) learned from the capture's background-only\n"
      "frames, a density threshold learned from held-back background frames (or given), then\n"
      "clean-up (opening, closing, small-blob removal, hole filling). Writes\n"
      "CAPTURE/masks/<camera>/NNNNNN.png (0 / 255) and sets capture.json's \"masks\", or writes\n"
      "DIR/<camera>/NNNNNN.png with --out DIR (existing masks are replaced only with --overwrite).\n"
      "Results are identical for any --threads.",
      "markerless segment");
  SegmentPipelineOptions options;
  CaptureSegmenterOptions& segmenter = options.segmenter;
  app.add_option("capture", options.capture, "Capture folder (docs/CAPTURE_FORMAT.md)")
      ->required();
  AddOutFlag(&app, &options.out, "Write the masks to DIR/<camera>/ instead of into the capture",
             /*required=*/false);
  AddOverwriteFlag(&app, &options.overwrite, "existing masks (the capture's, or the --out folder)");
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
  bool no_shadow_suppression = false;
  app.add_flag("--no-shadow-suppression", no_shadow_suppression,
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
  AddThreadsFlag(&app, &segmenter.threads);
  Verbosity verbosity;
  AddVerbosityFlags(&app, &verbosity);
  app.footer(
      "Examples:\n"
      "  markerless segment walk_capture --eval\n"
      "  markerless segment walk_capture --no-shadow-suppression --fpr 1e-5 --out walk_masks --overwrite");
  MARKERLESS_PARSE_FLAGS(app, argc, argv);
  ApplyVerbosity(verbosity);
  if (threshold) segmenter.model.log_threshold = *threshold;
  segmenter.cleanup = !no_cleanup;
  if (no_shadow_suppression) segmenter.model.shadow.enabled = false;
  if (no_gain) segmenter.model.gain.enabled = false;

  CommandProgress bar("segment", verbosity);
  const SegmentPipelineSummary result =
      RunSegmentPipeline(options, [&bar](int done, int total) { bar.Update(done, total); });
  bar.Finish();
  std::printf("%s\n", result.ToString().c_str());
  if (options.eval && !verbosity.quiet) std::printf("%s", result.EvalTable().c_str());
  return 0;
}

}  // namespace markerless
