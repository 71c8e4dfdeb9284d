// `markerless demo`: the whole current pipeline on data the project generates itself.
//
// Today (body model stage) it builds the sample humanoid, a circular walk, the procedural and
// cylinder bodies, writes them as files other tools open (glTF bodies, BVH and ASF/AMC motion),
// reads them back to check the round trip, and renders posed pictures. Later stages (synthetic
// cameras, segmentation, tracking, evaluation) extend this report.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include "markerless/body/body_builders.h"
#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skinning.h"
#include "markerless/body/tracking_layout.h"
#include "markerless/camera/rig.h"
#include "markerless/camera/camera.h"
#include "markerless/exe/commands.h"
#include "markerless/exe/synth_command.h"
#include "markerless/image/image_io.h"
#include "markerless/io/body_file.h"
#include "markerless/io/mesh_io.h"
#include "markerless/io/motion_io.h"
#include "markerless/render/mesh_painter.h"
#include "markerless/synth/capture_synthesizer.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/staged_directory.h"
#include "markerless/util/progress.h"
#include "markerless/util/timer.h"

namespace markerless {

namespace {

struct DemoOptions {
  std::filesystem::path output = "markerless_demo";  // report folder
  bool overwrite = false;                            // replace an existing report folder
  double seconds = 2.0;                              // length of the walk
  int picture_frames = 4;                            // frames rendered per body
  std::string capture_size = "320x240";              // camera images of the synthetic capture
  std::uint64_t seed = 1;                            // seed of the synthetic capture
};

// Copies `tile` into `sheet` with its top-left corner at (x0, y0).
void Blit(const RgbImage& tile, int x0, int y0, RgbImage* sheet) {
  for (int y = 0; y < tile.height; ++y)
    for (int x = 0; x < tile.width; ++x)
      if (sheet->Contains(x0 + x, y0 + y))
        for (int c = 0; c < 3; ++c) sheet->at(x0 + x, y0 + y, c) = tile.at(x, y, c);
}

int RunDemoImpl(const DemoOptions& options) {
  const Timer timer;
  namespace fs = std::filesystem;
  MARKERLESS_CHECK(options.seconds > 0 && options.seconds <= 60, "--seconds {} is not in (0, 60]",
                   options.seconds);
  MARKERLESS_CHECK(options.picture_frames >= 1 && options.picture_frames <= 12,
                   "--pictures {} is not in 1..12", options.picture_frames);
  // Everything is written into a temporary folder that replaces the report at the end, so a
  // failure leaves no half-written report.
  StagedDirectory output(options.output, options.overwrite);
  const fs::path& staging = output.staging();
  fs::create_directories(staging / "poses");

  std::fprintf(stderr, "[1/5] skeleton and walk\n");
  const Skeleton skeleton = MakeSampleHumanoid();
  WalkMotionOptions walk;
  walk.duration_s = options.seconds;
  walk.path_radius_m = 1.0;
  const Motion motion = MakeWalkMotion(skeleton, walk);

  std::fprintf(stderr, "[2/5] bodies\n");
  struct NamedBody {
    std::string name;
    BodyModel body;
  };
  std::vector<NamedBody> bodies;
  bodies.push_back({"procedural", MakeProceduralBody(skeleton)});
  bodies.push_back({"cylinders", MakeCylinderBody(skeleton)});
  for (NamedBody& named : bodies) {
    named.body.layout = MakeTrackingLayout(skeleton);
    SaveBody(staging / ("body_" + named.name + ".glb"), named.body);
  }

  std::fprintf(stderr, "[3/5] motion files and round trip\n");
  WriteMotionFiles({staging / "walk.bvh"}, skeleton, motion);
  WriteMotionFiles({staging / "walk.asf", staging / "walk.amc"}, skeleton, motion);
  const SkeletonMotion from_bvh = ReadMotionFiles({staging / "walk.bvh"});
  const SkeletonMotion from_amc = ReadMotionFiles({staging / "walk.asf", staging / "walk.amc"});
  const double bvh_error =
      MaxJointPositionDifference(skeleton, motion, from_bvh.skeleton, from_bvh.motion);
  const double amc_error =
      MaxJointPositionDifference(skeleton, motion, from_amc.skeleton, from_amc.motion);

  std::fprintf(stderr, "[4/5] pictures\n");
  const int tile_width = 320, tile_height = 400;
  // No more pictures than frames: a short walk would otherwise render (and write) one frame
  // several times.
  const int num_pictures = std::min(options.picture_frames, motion.NumFrames());
  RgbImage sheet(tile_width * num_pictures, tile_height * static_cast<int>(bodies.size()));
  ProgressBar progress("render", num_pictures * bodies.size());
  nlohmann::json body_summaries = nlohmann::json::array();
  for (std::size_t b = 0; b < bodies.size(); ++b) {
    const BodyModel& body = bodies[b].body;
    const BodyModel loaded = LoadBody(staging / ("body_" + bodies[b].name + ".glb"));
    MARKERLESS_CHECK(loaded.skin.NumVertices() == body.skin.NumVertices(),
                     "body file round trip changed the vertex count");
    const SkinningModel model(loaded);
    SkinningScratch scratch(model);
    PaintOptions paint;
    paint.bone_width_px = 1.0;
    paint.joint_radius_px = 1.5;
    for (int p = 0; p < num_pictures; ++p) {
      const int frame = p * (motion.NumFrames() - 1) / std::max(1, num_pictures - 1);
      PoseSkin(model, motion.Frame(frame), &scratch);
      // A camera outside the walking circle at eye height, turned towards the walker.
      const Eigen::Vector3d target = scratch.world_from_joint[0].translation();
      const Camera camera =
          MakeLookAtCamera("demo", tile_width, tile_height, 36.0 * std::numbers::pi / 180.0,
                           Eigen::Vector3d(0.0, 1.5, 4.0),
                           Eigen::Vector3d(target.x(), 0.85, target.z()), Eigen::Vector3d::UnitY());
      const RgbImage picture = PaintMesh(camera, scratch.vertices, model.triangles(), paint,
                                         SkeletonBones(loaded.skeleton, scratch.world_from_joint));
      WritePng(staging / "poses" / fmt::format("{}_frame{:03d}.png", bodies[b].name, frame),
               picture);
      if (p == 0)
        WriteObj(staging / "poses" / fmt::format("{}_frame{:03d}.obj", bodies[b].name, frame),
                 scratch.vertices, model.triangles());
      Blit(picture, p * tile_width, static_cast<int>(b) * tile_height, &sheet);
      progress.Update(b * num_pictures + p + 1);
    }
    body_summaries.push_back({{"name", bodies[b].name},
                              {"file", "body_" + bodies[b].name + ".glb"},
                              {"vertices", body.skin.NumVertices()},
                              {"triangles", body.skin.NumTriangles()},
                              {"dof", body.layout.Size()}});
  }
  progress.Finish();
  WritePng(staging / "contact_sheet.png", sheet);

  std::fprintf(stderr, "[5/5] synthetic 4-camera capture\n");
  // A capture with exact ground truth (docs/CAPTURE_FORMAT.md): the procedural body walking in a
  // textured room seen by a 4-camera ring, background-only frames in 3 periods, noise, shadows.
  SynthOptions synth;
  synth.seed = options.seed;
  synth.background_frames_per_period = 10;
  synth.threads = 0;
  const auto [capture_width, capture_height] = ParseImageSize(options.capture_size);
  const Rig rig = MakePresetRig("ring:4", capture_width, capture_height);
  const SynthSummary capture = SynthesizeCapture(
      skeleton, motion, bodies[0].body, rig, synth, staging / "capture",
      [](int done, int total) { std::fprintf(stderr, "\r  capture %d/%d images", done, total); });
  std::fprintf(stderr, "\n");

  nlohmann::json summary;
  summary["capture"] = {{"folder", "capture"},
                        {"cameras", capture.cameras},
                        {"frames", capture.frames},
                        {"background_frames_per_camera", capture.background_frames},
                        {"ground_truth_joints_inside_masks", capture.mask_joint_hit_rate}};
  summary["skeleton"] = {{"joints", skeleton.NumJoints()}, {"channels", skeleton.NumChannels()}};
  summary["motion"] = {{"frames", motion.NumFrames()}, {"frame_rate_hz", 1.0 / motion.frame_time}};
  summary["pictures_per_body"] = num_pictures;
  summary["bodies"] = body_summaries;
  summary["round_trip_max_joint_error_mm"] = {{"bvh", bvh_error * 1e3},
                                              {"asf_amc", amc_error * 1e3}};
  summary["seconds"] = timer.ElapsedSeconds();
  WriteFileAtomically(staging / "summary.json",
                      [&](std::ostream& out) { out << summary.dump(2) << "\n"; });

  output.Commit();
  std::printf(
      "demo: %d-joint humanoid, %d-frame walk, bodies: procedural %d / cylinders %d vertices, "
      "tracking state %d DOF; BVH and ASF/AMC round trips within %.4f / %.4f mm; capture of %d "
      "frames x %d cameras, %.1f%% of ground-truth joints inside their masks; %.1f s.\n"
      "Look at %s/contact_sheet.png (and summary.json, poses/, body_*.glb, walk.*, capture/)\n",
      skeleton.NumJoints(), motion.NumFrames(), bodies[0].body.skin.NumVertices(),
      bodies[1].body.skin.NumVertices(), bodies[0].body.layout.Size(), bvh_error * 1e3,
      amc_error * 1e3, capture.frames, capture.cameras, 100.0 * capture.mask_joint_hit_rate,
      timer.ElapsedSeconds(), options.output.string().c_str());
  return 0;
}

}  // namespace

int RunDemo(int argc, char** argv) {
  CLI::App app(
      "Run the built-in demo: no external files needed. Builds a humanoid, a walk, the procedural "
      "and cylinder bodies, writes them as glTF/BVH/ASF+AMC, checks the round trip, renders "
      "pictures and synthesises a 4-camera capture with ground truth into a report folder.",
      "markerless demo");
  DemoOptions options;
  app.add_option("--out,-o", options.output, "Report folder")->capture_default_str();
  app.add_flag("--overwrite", options.overwrite, "Replace the report folder if it exists");
  app.add_option("--seconds", options.seconds, "Length of the walk [s]")->capture_default_str();
  app.add_option("--pictures", options.picture_frames, "Frames rendered per body")
      ->capture_default_str();
  app.add_option("--capture-size", options.capture_size,
                 "Image size WIDTHxHEIGHT of the synthetic capture's cameras")
      ->capture_default_str();
  app.add_option("--seed", options.seed, "Seed of the synthetic capture")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  return RunDemoImpl(options);
}

}  // namespace markerless
