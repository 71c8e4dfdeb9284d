// `markerless fit-body CAPTURE --out subject.glb`: flags onto BodyFitPipelineOptions
// (pipeline/body_fit_pipeline.h), the summary with the table of estimated lengths.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdio>

#include "markerless/exe/cli_options.h"
#include "markerless/exe/commands.h"
#include "markerless/pipeline/body_fit_pipeline.h"

namespace markerless {

int RunFitBody(int argc, char** argv) {
  CLI::App app(
      "Estimate the subject's body from a capture's silhouettes alone: a template (a skeleton\n"
      "and a skin) re-proportioned -- stature, torso, neck and head, shoulder and hip width,\n"
      "upper and lower arm and leg, girth -- to fit the masks of frames it picks itself (the\n"
      "first pose searched, the others tracked). Writes a body file that `track --body` takes\n"
      "and beside it a .json report; prints the estimated lengths. Reads nothing of a capture's\n"
      "ground truth.",
      "markerless fit-body");
  BodyFitPipelineOptions options;
  app.add_option("capture", options.capture, "Capture folder (docs/CAPTURE_FORMAT.md)")->required();
  AddOutFlag(&app, &options.out, "Body file to write (.glb or .gltf)");
  AddOverwriteFlag(&app, &options.overwrite, "the body file and its report");
  app.add_option("--skeleton", options.settings.skeleton,
                 "Template skeleton: humanoid | S.asf | M.bvh")
      ->capture_default_str();
  AddBodyFitFlags(&app, &options.settings);
  AddJointMapFlag(&app, &options.settings.joint_map);
  app.add_option("--makehuman-dir", options.makehuman_dir,
                 "MakeHuman assets for --skin makehuman (default: <shared data>/makehuman)");
  app.add_option("--masks", options.masks,
                 "Silhouettes: auto (the capture's masks, else segmented from its background "
                 "frames), capture, segment")
      ->check(CLI::IsMember({"auto", "capture", "segment"}))
      ->capture_default_str();
  AddFramesFlag(&app, &options.frames, "Capture frames to fit on (the fit frames lie in the first --fit-span seconds)");
  AddAutoStartFlags(&app, &options.settings.fit.start);
  AddLayoutFlags(&app, &options.layout);
  app.add_option("--resolution", options.observation.tracking_size,
                 "Tracking resolution: longer image side [px] each camera is downsampled to")
      ->check(Positive())
      ->capture_default_str();
  AddSeedFlag(&app, &options.annealing.seed);
  AddThreadsFlag(&app, &options.annealing.threads);
  Verbosity verbosity;
  AddVerbosityFlags(&app, &verbosity);
  app.footer(
      "Examples:\n"
      "  markerless fit-body real_capture --out subject.glb\n"
      "  markerless fit-body real_capture --skin makehuman:proxy741 --frames 100: --out subject.glb\n"
      "  markerless track real_capture --body subject.glb --out result");
  MARKERLESS_PARSE_FLAGS(app, argc, argv);
  ApplyVerbosity(verbosity);
  options.command_line = CommandLine("markerless fit-body", argc, argv);
  const BodyFitPipelineSummary summary = RunBodyFitPipeline(options);
  std::printf("%s\n", summary.ToString().c_str());
  return 0;
}

}  // namespace markerless
