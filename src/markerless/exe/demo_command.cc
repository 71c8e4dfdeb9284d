// `markerless demo`: flags onto DemoOptions (pipeline/demo.h), the steps and progress bars, the
// summary.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <string>

#include "markerless/exe/cli_options.h"
#include "markerless/exe/commands.h"
#include "markerless/pipeline/demo.h"

namespace markerless {

int RunDemo(int argc, char** argv) {
  CLI::App app(
      "Run the built-in demo: no external files needed. Builds a humanoid, a walk, the procedural "
      "and cylinder bodies, writes them as glTF/BVH/ASF+AMC, checks the round trip, renders "
      "pictures, synthesises a 4-camera capture with ground truth, segments it, tracks it with "
      "both bodies, evaluates and draws overlays into a report folder (see its report.md).",
      "markerless demo");
  DemoOptions options;
  AddOutFlag(&app, &options.out, "Report folder", /*required=*/false);
  app.get_option("--out")->capture_default_str();
  AddOverwriteFlag(&app, &options.overwrite, "the report folder");
  app.add_option("--seconds", options.seconds, "Length of the walk [s]")->capture_default_str();
  app.add_option("--pictures", options.picture_frames, "Frames rendered per body")
      ->capture_default_str();
  AddSizeFlag(&app, &options.size, "Image size of the synthetic capture's cameras:");
  AddSeedFlag(&app, &options.seed);
  app.add_option("--particles", options.particles, "Tracker particles N")->capture_default_str();
  app.add_option("--layers", options.layers, "Tracker annealing layers M")->capture_default_str();
  AddThreadsFlag(&app, &options.threads);
  Verbosity verbosity;
  AddVerbosityFlags(&app, &verbosity);
  MARKERLESS_PARSE_FLAGS(app, argc, argv);
  ApplyVerbosity(verbosity);

  std::unique_ptr<CommandProgress> bar;
  std::string bar_label;
  const DemoSummary summary = RunDemoPipeline(options, [&](const DemoProgress& p) {
    if (p.total == 0) {  // a step starts
      if (bar) bar->Finish();
      bar.reset();
      if (!verbosity.quiet) std::fprintf(stderr, "[%d/%d] %s\n", p.step, p.steps, p.label.c_str());
      return;
    }
    if (!bar || bar_label != p.label) {
      if (bar) bar->Finish();
      bar = std::make_unique<CommandProgress>(p.label, verbosity);
      bar_label = p.label;
    }
    bar->Update(p.done, p.total, p.detail);
  });
  if (bar) bar->Finish();
  std::printf("%s\n", summary.ToString().c_str());
  return 0;
}

}  // namespace markerless
