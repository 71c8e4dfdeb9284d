#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>

#include "markerless/pipeline/body_tools.h"
#include "markerless/exe/commands.h"

namespace markerless {

int RunInfo(int argc, char** argv) {
  CLI::App app(
      "Print a summary of a skeleton, motion, mesh, body, calibration file or capture: joints, "
      "channels, tracking DOF, frames, vertices, triangles, cameras. Supported: .asf, .amc (with "
      "--skeleton), .bvh, .glb/.gltf, .obj, .fbx, .dae; calibrations .yml/.yaml/.json (OpenCV), "
      ".toml (Pose2Sim), .qca.txt (Qualisys), an EasyMocap folder (intri.yml + extri.yml); a "
      "capture folder (capture.json, docs/CAPTURE_FORMAT.md), which is validated.",
      "markerless info");
  std::filesystem::path file, skeleton;
  bool json = false;
  app.add_option("file", file, "The file or folder to summarise")->required();
  app.add_option("--skeleton", skeleton, "Skeleton: S.asf of an M.amc file");
  app.add_flag("--json", json, "Print one JSON object instead of text");
  MARKERLESS_PARSE_FLAGS(app, argc, argv);

  const nlohmann::json summary = SummariseFile(file, skeleton);
  if (json) {
    std::printf("%s\n", summary.dump(2).c_str());
  } else {
    std::printf("%s", FormatSummary(summary).c_str());
  }
  return 0;
}

}  // namespace markerless
