// `markerless view RESULT`: flags onto ViewPipelineOptions (pipeline/view_pipeline.h).
#include <CLI/CLI.hpp>

#include <cstdio>

#include "markerless/exe/cli_options.h"
#include "markerless/exe/commands.h"
#include "markerless/pipeline/view_pipeline.h"

namespace markerless {

int RunView(int argc, char** argv) {
  CLI::App app(
      "Write one self-contained HTML page to look at a tracking result in 3D: the animated body,\n"
      "the ground truth when the capture has it, the camera frusta, a timeline (play/pause,\n"
      "frame stepping, arrow keys) and the per-frame joint error. It opens from disk in a\n"
      "browser, without network (three.js is inside the page).",
      "markerless view");
  ViewPipelineOptions options;
  app.add_option("result", options.result, "Tracking result folder (markerless track --out)")
      ->required();
  app.add_option("--capture", options.capture,
                 "The capture (default: the one the result was tracked on, when it opens)");
  AddOutFlag(&app, &options.out, "The page (default RESULT/view.html)", /*required=*/false);
  AddOverwriteFlag(&app, &options.overwrite, "the page");
  Verbosity verbosity;
  AddVerbosityFlags(&app, &verbosity);
  app.footer(
      "Examples:\n"
      "  markerless view walk_result                # walk_result/view.html\n"
      "  markerless view walk_result --out walk.html --overwrite");
  MARKERLESS_PARSE_FLAGS(app, argc, argv);
  ApplyVerbosity(verbosity);
  std::printf("%s\n", RunViewPipeline(options).ToString().c_str());
  return 0;
}

}  // namespace markerless
