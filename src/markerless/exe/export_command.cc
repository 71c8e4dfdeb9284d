// `markerless export RESULT`: flags onto ExportPipelineOptions (pipeline/export_pipeline.h).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>
#include <vector>

#include "markerless/exe/cli_options.h"
#include "markerless/exe/commands.h"
#include "markerless/pipeline/export_pipeline.h"
#include "markerless/pipeline/option_values.h"
#include "markerless/util/require.h"

namespace markerless {

namespace fs = std::filesystem;

int RunExport(int argc, char** argv) {
  CLI::App app(
      "Export a tracking result for other tools: the body with the tracked animation as glTF 2.0\n"
      "(one clip at the capture's rate, +Y up; Blender, three.js), and the 15 HumanEva joints as\n"
      "TRC (OpenSim's marker format, mm, +Y up) and C3D (float data, mm, +Z up). Frame numbers are\n"
      "1-based capture frames. `track` already writes motion.glb, joints.trc and joints.c3d; this\n"
      "command writes them for older results, under other names, or elsewhere.",
      "markerless export");
  ExportPipelineOptions options;
  app.add_option("result", options.result, "Tracking result folder (markerless track --out)")
      ->required();
  std::vector<std::string> formats;
  app.add_option("--format", formats,
                 "gltf, trc or c3d; several comma-separated (default: --out's extension, else all)")
      ->delimiter(',')
      ->check(CLI::IsMember({"gltf", "trc", "c3d"}));
  AddOutFlag(&app, &options.out,
             "A file (.glb, .gltf, .trc or .c3d) or a folder for the default names (default "
             "RESULT)",
             /*required=*/false);
  std::string world_up;
  app.add_option("--world-up", world_up,
                 "The capture world's up axis, y or z (default: the result's, else its capture's)");
  Verbosity verbosity;
  AddVerbosityFlags(&app, &verbosity);
  app.footer(
      "Examples:\n"
      "  markerless export walk_result                       # motion.glb, joints.trc, joints.c3d\n"
      "  markerless export walk_result --out walk.glb\n"
      "  markerless export walk_result --format trc,c3d --out opensim/");
  MARKERLESS_PARSE_FLAGS(app, argc, argv);
  ApplyVerbosity(verbosity);
  for (const std::string& name : formats) options.formats.push_back(*ParseExportFormat(name));
  if (!world_up.empty()) options.world_up = ParseWorldUp(world_up, "--world-up");

  const ExportPipelineSummary summary = RunExportPipeline(options);
  std::printf("export %s: %d frames, world up (%g, %g, %g) from %s\n",
              options.result.string().c_str(), summary.frame_count, summary.world_up.x(),
              summary.world_up.y(), summary.world_up.z(), summary.world_up_source.c_str());
  if (!verbosity.quiet) {
    std::printf("wrote");
    for (const fs::path& file : summary.files) std::printf(" %s", file.string().c_str());
    std::printf("\n");
  }
  return 0;
}

}  // namespace markerless
