// The body tools (`markerless body`, `info`, `pose`): build a body file, summarise any supported
// file, pose a body. Every file written appears complete or not at all (atomic writes), and an
// existing output is replaced only with overwrite.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "markerless/body/body_model.h"
#include "markerless/io/body_source.h"

namespace markerless {

struct BodyFileOptions {
  std::string skeleton = "humanoid";  // skeleton spec (body_source.h): humanoid | S.asf | M.bvh
  std::string body = "procedural";    // body (skin) spec (body_source.h): procedural | cylinders |
                                      // makehuman[:PROXY] | a mesh file
  std::filesystem::path out;          // the body file, .glb or .gltf
  bool overwrite = false;             // replace an existing body file
  BodySourceOptions source;           // MakeHuman folder, BVH unit, tracking layout

  // False (with the reason in *why) for an output that is not .glb / .gltf.
  bool Check(std::string* why = nullptr) const;
};
// Builds the body and saves it; returns it. InvalidInputError for bad options (Check), an
// existing out without overwrite, an unknown spec.
BodyModel BuildBodyFile(const BodyFileOptions& options);

// BodySourceOptions with a tracking layout and the MakeHuman folder (empty: <shared data>/makehuman).
BodySourceOptions MakeBodySourceOptions(const TrackingLayoutOptions& layout,
                                        const std::filesystem::path& makehuman_dir);

// A summary of any supported file (.asf, .amc with its skeleton, .bvh, .glb/.gltf bodies,
// meshes): {"file", "kind", ...counts}; a skeleton without a tracking layout has
// "tracking_layout" (why) instead of "dof". InvalidInputError for an unsupported extension.
nlohmann::json SummariseFile(const std::filesystem::path& path,
                             const std::filesystem::path& skeleton_for_amc = {});
// The same summary as aligned "key: value" lines.
std::string FormatSummary(const nlohmann::json& summary);

struct PoseOptions {
  std::string body = "procedural";  // a body file (.glb/.gltf) or a built-in skin spec
  std::filesystem::path motion;     // M.bvh or M.amc (with skeleton = S.asf); empty: the bind pose
  std::string skeleton;             // the ASF of an AMC motion; without a motion, the skeleton
                                    // spec of a built-in skin (default humanoid)
  int frame = 0;                    // 0-based frame of the motion
  std::filesystem::path out;        // output prefix: writes PREFIX.obj and PREFIX.png
  bool overwrite = false;           // replace existing PREFIX.obj / PREFIX.png
  std::string view = "front";       // front | side | top (orthographic) | camera (perspective)
  std::string size = "480x640";     // picture size WIDTHxHEIGHT [px], each 1..8192
  bool draw_skeleton = true;        // draw the bones over the body
  BodySourceOptions source;         // MakeHuman folder for built-in skins

  // False (with the reason in *why) for an empty out, a bad size or view.
  bool Check(std::string* why = nullptr) const;
};
struct PoseResult {
  int num_vertices = 0;
  int num_triangles = 0;
  std::filesystem::path obj_path, png_path;
};
// Poses the body and writes PREFIX.obj and PREFIX.png (both or, on an error, neither).
// InvalidInputError for bad options (Check), existing outputs without overwrite, a frame outside
// the motion, a motion for another skeleton, a mesh that is not a body, or --skeleton / --frame
// where they would have no effect.
PoseResult WritePose(const PoseOptions& options);

}  // namespace markerless
