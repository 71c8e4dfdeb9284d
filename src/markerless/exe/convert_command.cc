// `markerless convert --motion IN --out OUT`: flags onto ConvertOptions (pipeline/convert.h), the
// summary line.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>

#include "markerless/exe/cli_options.h"
#include "markerless/exe/commands.h"
#include "markerless/pipeline/convert.h"

namespace markerless {

int RunConvert(int argc, char** argv) {
  CLI::App app(
      "Convert a motion between ASF/AMC and BVH (also BVH -> BVH and ASF/AMC -> ASF/AMC).\n"
      "Joint world positions are kept at every frame: BVH output folds ASF rest rotations into\n"
      "the motion; ASF output adds channel-less connector joints where BVH siblings start at\n"
      "different points. AMC files carry no frame rate (read as 120 fps).",
      "markerless convert");
  ConvertOptions options;
  std::string skeleton;
  AddMotionFlags(&app, &options.motion, &skeleton,
                 "none: the rest pose of --skeleton S.asf (one frame)",
                 "alone, its rest pose");
  app.add_option("--out,-o", options.outputs,
                 "Output file(s): OUT.bvh | OUT.asf OUT.amc | OUT.asf | OUT.amc (for an "
                 "ASF-compatible skeleton, e.g. the input one); repeat --out or separate with "
                 "commas")
      ->required()
      ->delimiter(',');
  AddOverwriteFlag(&app, &options.overwrite, "existing output files");
  app.add_option("--bvh-scale", options.bvh_scale,
                 "Metres per unit of an input BVH file; 0 detects it from the skeleton size "
                 "(m, CMU units, inch, cm or mm)")
      ->check(NonNegative())
      ->capture_default_str();
  app.add_option("--out-unit", options.out_unit, "Length unit of an output BVH file")
      ->check(CLI::IsMember({"m", "cm", "mm", "inch", "cmu"}))
      ->capture_default_str();
  app.add_option("--rotation-order", options.rotation_order,
                 "Rotation channel order of an output BVH file, leftmost factor first "
                 "(ZYX: R = Rz Ry Rx, written 'Zrotation Yrotation Xrotation')")
      ->capture_default_str();
  AddFramesFlag(&app, &options.frames, "Frames to keep");
  app.footer(
      "Examples:\n"
      "  markerless convert --skeleton 07-walk.asf --motion 07_05-walk.amc --out walk.bvh\n"
      "  markerless convert --motion 131_01.bvh --out 131.asf,131_01.amc --frames 600\n"
      "  markerless convert --motion walk.bvh --out walk_m.bvh --out-unit m --rotation-order XYZ");
  MARKERLESS_PARSE_FLAGS(app, argc, argv);
  options.skeleton = skeleton;
  const ConvertSummary summary = ConvertMotion(options);
  std::printf("%s\n", summary.ToString().c_str());
  return 0;
}

}  // namespace markerless
