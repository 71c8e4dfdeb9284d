// `markerless pose --body B [--motion M] --out PREFIX`: flags onto PoseOptions
// (pipeline/body_tools.h), the summary line.
#include <CLI/CLI.hpp>

#include <cstdio>

#include "markerless/exe/cli_options.h"
#include "markerless/exe/commands.h"
#include "markerless/pipeline/body_tools.h"

namespace markerless {

int RunPose(int argc, char** argv) {
  CLI::App app(
      "Pose a body at frame k of a motion (or at its bind pose) and write it as PREFIX.obj and a "
      "shaded picture PREFIX.png (orthographic front/side/top view, or through a camera).",
      "markerless pose");
  PoseOptions options;
  AddBodyFlag(&app, &options.body,
              "The posed body; a built-in skin is built on the motion's skeleton (or --skeleton)");
  AddMotionFlags(&app, &options.motion, &options.skeleton, "none: the bind pose",
                 "without --motion, the skeleton of a built-in skin (humanoid, .asf, .bvh)");
  app.add_option("--frame,-k", options.frame, "Frame of the motion, 0-based")->capture_default_str();
  AddOutFlag(&app, &options.out, "Output prefix: writes PREFIX.obj, PREFIX.png");
  AddOverwriteFlag(&app, &options.overwrite, "PREFIX.obj and PREFIX.png");
  app.add_option("--view", options.view, "front, side, top (orthographic) or camera")
      ->capture_default_str()
      ->check(CLI::IsMember({"front", "side", "top", "camera"}));
  AddSizeFlag(&app, &options.size, "Picture size");
  app.add_flag("!--no-skeleton", options.draw_skeleton, "Do not draw the bones over the body");
  app.add_option("--makehuman-dir", options.source.makehuman_dir,
                 "Folder of the MakeHuman assets (for --body makehuman)");
  MARKERLESS_PARSE_FLAGS(app, argc, argv);

  const PoseResult result = WritePose(options);
  std::printf("posed %d vertices, %d triangles -> %s, %s\n", result.num_vertices,
              result.num_triangles, result.obj_path.string().c_str(),
              result.png_path.string().c_str());
  return 0;
}

}  // namespace markerless
