#include <CLI/CLI.hpp>

#include <cstdio>

#include "markerless/exe/body_commands.h"
#include "markerless/exe/commands.h"

namespace markerless {

int RunPose(int argc, char** argv) {
  CLI::App app(
      "Pose a body at frame k of a motion (or at its bind pose) and write it as PREFIX.obj and a "
      "shaded picture PREFIX.png (orthographic front/side/top view, or through a camera).",
      "markerless pose");
  PoseCommandOptions options;
  app.add_option("--body", options.body,
                 "Body file (.glb/.gltf from `markerless body`) or a built-in skin: procedural, "
                 "cylinders, makehuman[:PROXY] (built on the motion's skeleton)")
      ->capture_default_str();
  app.add_option("--motion", options.motion,
                 "Motion: FILE.bvh, or SKELETON.asf MOTION.amc (none: the bind pose)")
      ->expected(1, 2);
  app.add_option("--skeleton", options.skeleton,
                 "Skeleton for a built-in skin when no motion is given (humanoid, .asf, .bvh)");
  app.add_option("--frame,-k", options.frame, "Frame of the motion, 0-based")->capture_default_str();
  app.add_option("--out,-o", options.output_prefix, "Output prefix: writes PREFIX.obj, PREFIX.png")
      ->required();
  app.add_option("--view", options.view, "front, side, top (orthographic) or camera")
      ->capture_default_str()
      ->check(CLI::IsMember({"front", "side", "top", "camera"}));
  app.add_option("--width", options.width, "Picture width [pixels]")->capture_default_str();
  app.add_option("--height", options.height, "Picture height [pixels]")->capture_default_str();
  app.add_flag("!--no-skeleton", options.draw_skeleton, "Do not draw the bones over the body");
  app.add_option("--makehuman-dir", options.source.makehuman_dir,
                 "Folder of the MakeHuman assets (for --body makehuman)");
  CLI11_PARSE(app, argc, argv);

  const PoseResult result = PoseImpl(options);
  std::printf("posed %d vertices, %d triangles -> %s, %s\n", result.num_vertices,
              result.num_triangles, result.obj_path.string().c_str(),
              result.png_path.string().c_str());
  return 0;
}

}  // namespace markerless
