// `markerless export RESULT`: a tracking result (io/tracking_result.h) as files other tools open —
// the animated body as glTF 2.0 (Blender, three.js), the 15 joints as TRC (OpenSim) and C3D. The
// formats, axes and units are io/result_exports.h's; `track` writes the same three files into
// its result folder, so export is for results tracked before they existed, other names or
// folders, and another up direction.
//
// Where the files go:
//   --out FILE.ext   one file; the format follows the extension (.glb/.gltf, .trc, .c3d) unless
//                    --format names it (it must then agree with the extension)
//   --out DIR        (or no --out: RESULT) the chosen formats under their default names
//                    (motion.glb, joints.trc, joints.c3d); DIR is created
// The world's up direction: --world-up when given, else result.json's world_up, else the tracked
// capture's manifest (capture.json) when it can still be read; InvalidInputError naming all three
// otherwise; a --world-up that contradicts result.json's is refused for files in the result
// folder itself. Every file is written under a temporary name and renamed once all are written,
// so an error leaves no export behind, complete or not.
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "markerless/io/result_exports.h"

namespace markerless {

struct ExportPipelineOptions {
  std::filesystem::path result;        // the tracking result folder
  std::vector<ExportFormat> formats;   // empty: from --out's extension, else all three
  std::filesystem::path out;           // a file or a folder (above); "" = the result folder
  std::optional<Eigen::Vector3d> world_up;  // overrides the result's and the capture's
};

struct ExportPipelineSummary {
  std::vector<std::filesystem::path> files;  // written, in format order
  Eigen::Vector3d world_up = Eigen::Vector3d::UnitY();
  std::string world_up_source;  // "--world-up", "result.json" or the capture.json read
  int frame_count = 0;
};

ExportPipelineSummary RunExportPipeline(const ExportPipelineOptions& options);

}  // namespace markerless
