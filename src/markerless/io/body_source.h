// Builds the body a command asks for: a skeleton plus a skin named by a short spec.
//
// Skin specs:
//   "procedural"            smooth closed surface built around the skeleton (body_builders.h)
//   "cylinders"             truncated cones over the bones, the classic baseline
//   "makehuman[:PROXY]"     the MakeHuman CC0 body (PROXY: proxy741, male1591, female1605; none =
//                           the 13380-vertex base mesh), bound to the skeleton (skin_binding.h)
//   PATH                    a mesh file (glTF/GLB, FBX, COLLADA, OBJ) or a Markerless body file:
//                           bound to the skeleton by its bones when it has a skin (a rigged
//                           character: its joints found by name, body/joint_map.h, e.g. CMU,
//                           MakeHuman, Mixamo "mixamorig:*" or H-Anim names, or by the joint map
//                           file options.joint_map, io/joint_map_file.h), else weighted by
//                           distance to the skeleton's bones (it must then already be in the
//                           skeleton's rest pose, frame and units).
// Skeleton specs: "humanoid" (MakeSampleHumanoid), PATH.asf, PATH.bvh.
#pragma once

#include <filesystem>
#include <string>

#include "markerless/body/body_model.h"
#include "markerless/body/tracking_layout.h"

namespace markerless {

struct BodySourceOptions {
  std::filesystem::path makehuman_dir;  // folder of the MakeHuman assets (for "makehuman" specs)
  TrackingLayoutOptions layout;         // the tracking DOF layout stored in the body
  double bvh_metres_per_unit = 0.0;     // BVH skeleton unit; 0: detect
  std::filesystem::path joint_map;      // a rigged mesh skin's joint map file ("" = by name)
  // Build a body to track with: the skeleton's elbow and knee hinges are aligned to a rotation
  // channel first (AlignHingesForTracking, tracking_layout.h; joint positions unchanged, channel
  // values not, so a motion of the original skeleton does not play on it). Off for an actor.
  bool align_hinges = false;
};

// The skeleton named by a skeleton spec (see above).
Skeleton LoadSkeletonSpec(const std::string& spec, const BodySourceOptions& options = {});

// A body over `skeleton` with the skin named by `skin_spec`, bound at the rest pose, with the
// tracking layout of options.layout. InvalidInputError for an unknown spec.
BodyModel BuildBody(const Skeleton& skeleton, const std::string& skin_spec,
                    const BodySourceOptions& options = {});

// Whether a spec names a built-in skin rather than a file.
bool IsBuiltInSkinSpec(const std::string& spec);

// Throws InvalidInputError naming the first difference unless `motion_skeleton` has the same
// joints (names, parents) and channels as `body_skeleton`, so that its frames apply to the body.
void CheckSameSkeleton(const Skeleton& body_skeleton, const Skeleton& motion_skeleton);

}  // namespace markerless
