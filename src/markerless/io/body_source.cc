#include "markerless/io/body_source.h"

#include "markerless/body/body_builders.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/joint_map.h"
#include "markerless/body/skin_binding.h"
#include "markerless/body/tracking_layout.h"
#include "markerless/io/body_file.h"
#include "markerless/io/joint_map_file.h"
#include "markerless/io/makehuman.h"
#include "markerless/io/mesh_io.h"
#include "markerless/io/motion_io.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/require.h"

namespace markerless {

Skeleton LoadSkeletonSpec(const std::string& spec, const BodySourceOptions& options) {
  if (spec == "humanoid") return MakeSampleHumanoid();
  const std::string extension = LowerExtension(spec);
  MARKERLESS_REQUIRE(extension == ".asf" || extension == ".bvh",
                     "skeleton '{}' is neither 'humanoid' nor an .asf or .bvh file", spec);
  MotionReadOptions read_options;
  read_options.bvh_metres_per_unit = options.bvh_metres_per_unit;
  return ReadMotionFiles({spec}, read_options).skeleton;
}

bool IsBuiltInSkinSpec(const std::string& spec) {
  // Exactly "makehuman" or "makehuman:PROXY": a file such as makehuman_s07.glb is a path.
  return spec == "procedural" || spec == "cylinders" || spec == "makehuman" ||
         spec.rfind("makehuman:", 0) == 0;
}

BodyModel BuildBody(const Skeleton& given_skeleton, const std::string& skin_spec,
                    const BodySourceOptions& options) {
  MARKERLESS_CHECK(given_skeleton.NumJoints() > 0, "cannot build a body on an empty skeleton");
  Skeleton aligned;
  if (options.align_hinges) {
    Motion no_frames;
    no_frames.frames.resize(0, given_skeleton.NumChannels());
    aligned = AlignHingesForTracking(given_skeleton, no_frames).skeleton;
  }
  const Skeleton& skeleton = options.align_hinges ? aligned : given_skeleton;
  MARKERLESS_REQUIRE(options.joint_map.empty() || !IsBuiltInSkinSpec(skin_spec),
                     "--joint-map {} names the bones of a rigged mesh skin; skin '{}' is built "
                     "in (pass the character's mesh file as the skin)",
                     options.joint_map.string(), skin_spec);
  BodyModel body;
  if (skin_spec == "procedural") {
    body = MakeProceduralBody(skeleton);
  } else if (skin_spec == "cylinders") {
    body = MakeCylinderBody(skeleton);
  } else if (skin_spec == "makehuman" || skin_spec.rfind("makehuman:", 0) == 0) {
    MARKERLESS_REQUIRE(!options.makehuman_dir.empty(),
                       "skin '{}' needs the MakeHuman assets folder: pass --makehuman-dir DIR or "
                       "set MARKERLESS_DATA to the shared data (DIR/makehuman)",
                       skin_spec);
    MakeHumanBodyOptions makehuman;
    makehuman.data_dir = options.makehuman_dir;
    if (skin_spec.size() > 10) makehuman.proxy = skin_spec.substr(10);
    body = BindSkinToSkeleton(LoadMakeHumanBody(makehuman), skeleton);
    body.name = "makehuman" + (makehuman.proxy.empty() ? "" : "_" + makehuman.proxy);
  } else {
    const std::string extension = LowerExtension(skin_spec);
    MARKERLESS_REQUIRE(extension == ".glb" || extension == ".gltf" || extension == ".fbx" ||
                           extension == ".dae" || extension == ".obj",
                       "skin '{}' is not procedural, cylinders, makehuman[:PROXY] or a mesh file "
                       "(.glb .gltf .fbx .dae .obj)",
                       skin_spec);
    BodyModel imported = (extension == ".glb" || extension == ".gltf") ? LoadBody(skin_spec)
                                                                       : ImportMesh(skin_spec);
    const bool has_skin = imported.skeleton.NumJoints() > 0 &&
                          imported.skin.weights.NumVertices() == imported.skin.NumVertices() &&
                          !imported.skin.weights.joints.empty();
    if (has_skin) {
      if (!options.joint_map.empty())
        imported.skeleton = RenameJointsToCanonical(imported.skeleton,
                                                    ReadJointMapFile(options.joint_map),
                                                    options.joint_map.string());
      imported.name = std::filesystem::path(skin_spec).filename().string();
      body = BindSkinToSkeleton(imported, skeleton);
    } else {
      body.skeleton = skeleton;
      body.bind_frame = skeleton.RestFrame();
      body.skin = std::move(imported.skin);
      body.skin.weights = SkinWeights();
      AssignWeightsByDistance(skeleton, body.bind_frame, &body.skin);
    }
    body.name = std::filesystem::path(skin_spec).stem().string();
  }
  body.layout = MakeTrackingLayout(body.skeleton, options.layout);
  body.Validate();
  return body;
}

void CheckSameSkeleton(const Skeleton& body_skeleton, const Skeleton& motion_skeleton) {
  MARKERLESS_REQUIRE(body_skeleton.NumJoints() == motion_skeleton.NumJoints(),
                     "the motion's skeleton has {} joints, the body's {}: the motion must be for "
                     "the body's skeleton",
                     motion_skeleton.NumJoints(), body_skeleton.NumJoints());
  for (int j = 0; j < body_skeleton.NumJoints(); ++j) {
    const Joint& a = body_skeleton.joint(j);
    const Joint& b = motion_skeleton.joint(j);
    MARKERLESS_REQUIRE(a.name == b.name && a.parent == b.parent && a.channels == b.channels,
                       "the motion's joint {} ('{}') does not match the body's ('{}'): the motion "
                       "must be for the body's skeleton",
                       j, b.name, a.name);
  }
}

}  // namespace markerless
