// Testable implementations of the body commands (`markerless body`, `info`, `pose`); the RunX
// functions in the *_command.cc files only map flags onto these options.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "markerless/body/body_model.h"
#include "markerless/io/body_source.h"

namespace markerless {

struct BodyCommandOptions {
  std::string skeleton = "humanoid";  // skeleton spec (body_source.h)
  std::string skin = "procedural";    // skin spec (body_source.h)
  std::filesystem::path output;       // .glb or .gltf
  BodySourceOptions source;
};
// Builds the body and saves it; returns it.
BodyModel BuildBodyImpl(const BodyCommandOptions& options);

// A summary of any supported file (.asf, .amc with its skeleton, .bvh, .glb/.gltf bodies,
// meshes): {"file", "kind", ...counts}; a skeleton without a tracking layout has
// "tracking_layout" (why) instead of "dof". InvalidInputError for an unsupported extension.
nlohmann::json SummariseFile(const std::filesystem::path& path,
                             const std::filesystem::path& skeleton_for_amc = {});
// The same summary as aligned "key: value" lines.
std::string FormatSummary(const nlohmann::json& summary);

struct PoseCommandOptions {
  std::string body = "procedural";  // a body file (.glb/.gltf) or a built-in skin spec
  std::string skeleton;             // skeleton spec for built-in skins without a motion
  std::vector<std::filesystem::path> motion;  // .bvh, or .asf + .amc; empty: the bind pose
  int frame = 0;                    // 0-based frame of the motion
  std::filesystem::path output_prefix;  // writes PREFIX.obj and PREFIX.png
  std::string view = "front";       // front | side | top (orthographic) | camera (perspective)
  int width = 480;
  int height = 640;
  bool draw_skeleton = true;
  BodySourceOptions source;
};
struct PoseResult {
  int num_vertices = 0;
  int num_triangles = 0;
  std::filesystem::path obj_path, png_path;
};
// Poses the body and writes PREFIX.obj and PREFIX.png (both or, on an error, neither).
// InvalidInputError for a frame outside the motion, a motion for another skeleton, a mesh that is
// not a body, or --skeleton / --frame where they would have no effect.
PoseResult PoseImpl(const PoseCommandOptions& options);

}  // namespace markerless
