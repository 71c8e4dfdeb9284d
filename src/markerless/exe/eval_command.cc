// `markerless eval CAPTURE RESULT`: flags onto EvalPipelineOptions (pipeline/eval_pipeline.h),
// the table and the summary line.
#include <CLI/CLI.hpp>

#include <cstdio>

#include "markerless/exe/cli_options.h"
#include "markerless/exe/commands.h"
#include "markerless/pipeline/eval_pipeline.h"

namespace markerless {

namespace fs = std::filesystem;

int RunEval(int argc, char** argv) {
  CLI::App app(
      "Evaluate a tracking result against the capture's ground-truth joints over the 15 HumanEva\n"
      "joints: mean joint position error [mm] per frame and overall, per-joint errors, the\n"
      "root-aligned error (pelvis translated onto the truth's), the torso orientation error\n"
      "[deg] (angle of the relative rotation of the torso frames: up = thorax - pelvis, left =\n"
      "l_hip - r_hip made orthogonal to up) and the frames over 100 mm. Frames whose ground truth\n"
      "is missing or invalid are excluded and counted. Writes DIR/summary.json, DIR/per_frame.csv,\n"
      "DIR/error_position.png and DIR/error_orientation.png (drawn with gnuplot); an existing DIR\n"
      "is replaced only with --overwrite.",
      "markerless eval");
  EvalPipelineOptions options;
  app.add_option("capture", options.capture, "Capture folder with ground-truth joints")
      ->required();
  app.add_option("result", options.result, "Tracking result folder (markerless track --out)")
      ->required();
  AddOutFlag(&app, &options.out, "Output folder (default RESULT/eval)", /*required=*/false);
  AddOverwriteFlag(&app, &options.overwrite, "the output folder");
  app.add_option("--threshold", options.evaluation.threshold_mm,
                 "Frames whose mean joint error exceeds this count as failures [mm]")
      ->check(Positive())
      ->capture_default_str();
  bool no_plots = false;
  app.add_flag("--no-plots", no_plots, "Do not draw the PNG plots (no gnuplot needed)");
  app.add_option("--plot-width", options.plot.width, "Plot width [px]")
      ->check(CLI::Range(64, 16384))
      ->capture_default_str();
  app.add_option("--plot-height", options.plot.height, "Plot height [px]")
      ->check(CLI::Range(64, 16384))
      ->capture_default_str();
  app.add_option("--gnuplot", options.plot.gnuplot, "The gnuplot program (name on PATH or path)")
      ->capture_default_str();
  Verbosity verbosity;
  AddVerbosityFlags(&app, &verbosity);
  app.footer(
      "Examples:\n"
      "  markerless eval walk_capture walk_result\n"
      "  markerless eval walk_capture walk_result --out report/eval --threshold 50");
  MARKERLESS_PARSE_FLAGS(app, argc, argv);
  ApplyVerbosity(verbosity);
  options.plots = !no_plots;

  const EvalPipelineSummary result = RunEvalPipeline(options);
  if (!verbosity.quiet) std::printf("%s", result.evaluation.Table().c_str());
  std::printf("eval %s: %s\n", options.result.string().c_str(),
              result.evaluation.OneLine().c_str());
  if (!verbosity.quiet) {
    std::printf("wrote");
    for (const fs::path& file : result.files) std::printf(" %s", file.string().c_str());
    std::printf("\n");
  }
  return 0;
}

}  // namespace markerless
