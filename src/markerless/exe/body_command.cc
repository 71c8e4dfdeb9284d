#include <CLI/CLI.hpp>

#include <cstdio>

#include "markerless/exe/body_commands.h"
#include "markerless/exe/commands.h"
#include "markerless/util/timer.h"

namespace markerless {

int RunBody(int argc, char** argv) {
  CLI::App app(
      "Build a body model from a skeleton and a skin and save it as one glTF file (.glb or "
      ".gltf) holding the skinned mesh, the skeleton, and the tracking DOF layout with limits.",
      "markerless body");
  BodyCommandOptions options;
  app.add_option("--skeleton", options.skeleton,
                 "Skeleton: 'humanoid' (built in), FILE.asf or FILE.bvh")
      ->capture_default_str();
  app.add_option("--skin", options.skin,
                 "Skin: 'procedural', 'cylinders', 'makehuman[:proxy741|male1591|female1605]' or "
                 "a mesh file (.glb .gltf .fbx .dae .obj)")
      ->capture_default_str();
  app.add_option("--makehuman-dir", options.source.makehuman_dir,
                 "Folder of the MakeHuman assets (e.g. ../shared/data/makehuman)");
  app.add_option("--bvh-scale", options.source.bvh_metres_per_unit,
                 "Metres per unit of a BVH skeleton (0: detect)")
      ->capture_default_str();
  app.add_flag("--ankles", options.source.layout.ankles, "Track the ankles (+2 DOF each)");
  app.add_flag("--wrists", options.source.layout.wrists, "Track the wrists");
  app.add_flag("--spine", options.source.layout.spine, "Track the lower spine (+3 DOF)");
  app.add_option("--out,-o", options.output, "Output body file (.glb or .gltf)")->required();
  CLI11_PARSE(app, argc, argv);

  const Timer timer;
  const BodyModel body = BuildBodyImpl(options);
  std::printf("body '%s': %d joints, %d DOF, %d vertices, %d triangles -> %s (%.2f s)\n",
              body.name.c_str(), body.skeleton.NumJoints(), body.layout.Size(),
              body.skin.NumVertices(), body.skin.NumTriangles(), options.output.string().c_str(),
              timer.ElapsedSeconds());
  return 0;
}

}  // namespace markerless
