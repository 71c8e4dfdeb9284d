// `markerless body --skeleton S --body B --out BODY.glb`: flags onto BodyFileOptions
// (pipeline/body_tools.h), the summary line.
#include <CLI/CLI.hpp>

#include <cstdio>

#include "markerless/exe/cli_options.h"
#include "markerless/exe/commands.h"
#include "markerless/pipeline/body_tools.h"
#include "markerless/util/timer.h"

namespace markerless {

int RunBody(int argc, char** argv) {
  CLI::App app(
      "Build a body model from a skeleton and a body (skin) spec and save it as one glTF file "
      "(.glb or .gltf) holding the skinned mesh, the skeleton, and the tracking DOF layout with "
      "limits.",
      "markerless body");
  BodyFileOptions options;
  app.add_option("--skeleton", options.skeleton,
                 "Skeleton: 'humanoid' (built in), FILE.asf or FILE.bvh")
      ->capture_default_str();
  app.add_option("--body", options.body,
                 "Body built on the skeleton: procedural | cylinders | "
                 "makehuman[:proxy741|male1591|female1605] | a mesh file (.glb .gltf .fbx .dae "
                 ".obj; bound to the skeleton)")
      ->capture_default_str();
  app.add_option("--makehuman-dir", options.source.makehuman_dir,
                 "Folder of the MakeHuman assets (e.g. ../shared/data/makehuman)");
  app.add_option("--bvh-scale", options.source.bvh_metres_per_unit,
                 "Metres per unit of a BVH skeleton (0: detect)")
      ->capture_default_str();
  AddLayoutFlags(&app, &options.source.layout);
  AddJointMapFlag(&app, &options.source.joint_map);
  AddOutFlag(&app, &options.out, "Output body file (.glb or .gltf)");
  AddOverwriteFlag(&app, &options.overwrite, "the body file");
  MARKERLESS_PARSE_FLAGS(app, argc, argv);

  const Timer timer;
  const BodyModel body = BuildBodyFile(options);
  std::printf("body '%s': %d joints, %d DOF, %d vertices, %d triangles -> %s (%.2f s)\n",
              body.name.c_str(), body.skeleton.NumJoints(), body.layout.Size(),
              body.skin.NumVertices(), body.skin.NumTriangles(), options.out.string().c_str(),
              timer.ElapsedSeconds());
  return 0;
}

}  // namespace markerless
