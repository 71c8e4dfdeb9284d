#include "markerless/pipeline/demo.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <numbers>
#include <utility>
#include <vector>

#include "markerless/body/body_builders.h"
#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skinning.h"
#include "markerless/body/tracking_layout.h"
#include "markerless/camera/rig.h"
#include "markerless/camera/camera.h"
#include "markerless/eval/plots.h"
#include "markerless/image/image_io.h"
#include "markerless/io/body_file.h"
#include "markerless/io/mesh_io.h"
#include "markerless/io/motion_io.h"
#include "markerless/pipeline/eval_pipeline.h"
#include "markerless/pipeline/option_values.h"
#include "markerless/pipeline/overlay_pipeline.h"
#include "markerless/pipeline/segment_pipeline.h"
#include "markerless/pipeline/tracking_pipeline.h"
#include "markerless/render/mesh_painter.h"
#include "markerless/synth/capture_synthesizer.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/staged_directory.h"
#include "markerless/util/timer.h"

namespace markerless {

namespace {

// Copies `tile` into `sheet` with its top-left corner at (x0, y0).
void Blit(const RgbImage& tile, int x0, int y0, RgbImage* sheet) {
  for (int y = 0; y < tile.height; ++y)
    for (int x = 0; x < tile.width; ++x)
      if (sheet->Contains(x0 + x, y0 + y))
        for (int c = 0; c < 3; ++c) sheet->at(x0 + x, y0 + y, c) = tile.at(x, y, c);
}

}  // namespace

bool DemoOptions::Check(std::string* why) const {
  const auto fail = [why](std::string message) {
    if (why) *why = std::move(message);
    return false;
  };
  if (out.empty()) return fail("no report folder given (--out)");
  if (!(seconds > 0 && seconds <= 60)) return fail(fmt::format("--seconds {} is not in (0, 60]", seconds));
  if (picture_frames < 1 || picture_frames > 12)
    return fail(fmt::format("--pictures {} is not in 1..12", picture_frames));
  try {
    ParseImageSize(size);
  } catch (const InvalidInputError& error) {
    return fail(error.what());
  }
  AnnealingOptions tracker;
  tracker.particles = particles;
  tracker.layers = layers;
  tracker.threads = threads;
  std::string reason;
  if (!tracker.Check(&reason)) return fail("demo: " + reason);
  return true;
}

std::string DemoSummary::ToString() const {
  return fmt::format(
      "demo: {}-frame walk x {} cameras; segmentation F1 {:.3f}; tracked {} frames: joint error "
      "{:.1f} mm (procedural skin) vs {:.1f} mm (cylinders), orientation {:.1f} vs {:.1f} deg; BVH "
      "and ASF/AMC round trips within {:.4f} / {:.4f} mm; {:.1f} s.\n"
      "Look at {}/report.md and {}/{}",
      frames, cameras, segmentation_f1, tracked_frames, skin_mpjpe_mm, cylinders_mpjpe_mm,
      skin_orientation_deg, cylinders_orientation_deg, bvh_round_trip_mm, amc_round_trip_mm,
      seconds, out.string(), out.string(), contact_sheet.string());
}

DemoSummary RunDemoPipeline(const DemoOptions& options,
                            const std::function<void(const DemoProgress&)>& progress) {
  const auto notify = [&progress](DemoProgress p) {
    if (progress) progress(p);
  };
  const auto step = [&notify](int k, const std::string& stage) {
    notify(
        DemoProgress{.step = k, .steps = 9, .label = stage, .done = 0, .total = 0, .detail = {}});
  };
  const Timer timer;
  namespace fs = std::filesystem;
  if (std::string why; !options.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  // Plots need gnuplot (installed by scripts/install_dependencies.sh); without it the report has
  // every number but no plot.
  bool plots = true;
  try {
    FindGnuplot();
  } catch (const IoError& e) {
    plots = false;
    spdlog::warn("demo: no error plots: {}", e.what());
  }
  // Everything is written into a temporary folder that replaces the report at the end, so a
  // failure leaves no half-written report.
  StagedDirectory output(options.out, options.overwrite);
  const fs::path& staging = output.staging();
  fs::create_directories(staging / "poses");

  step(1, "skeleton and walk");
  const Skeleton skeleton = MakeSampleHumanoid();
  WalkMotionOptions walk;
  walk.duration_s = options.seconds;
  walk.path_radius_m = 1.0;
  const Motion motion = MakeWalkMotion(skeleton, walk);

  step(2, "bodies");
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
  // The tracker's skin: the same procedural surface polygonised coarser (about 1,000 vertices
  // instead of 11,000; the silhouette at the tracking resolution is the same to a pixel), so that
  // each of the N M likelihood evaluations per frame renders quickly. The cylinders are tracked
  // as they are.
  {
    ProceduralBodyOptions coarse;
    coarse.voxel_size_m = 0.05;
    BodyModel tracker_skin = MakeProceduralBody(skeleton, coarse);
    tracker_skin.layout = MakeTrackingLayout(skeleton);
    SaveBody(staging / "body_procedural_tracking.glb", tracker_skin);
  }

  step(3, "motion files and round trip");
  WriteMotionFiles({staging / "walk.bvh"}, skeleton, motion);
  WriteMotionFiles({staging / "walk.asf", staging / "walk.amc"}, skeleton, motion);
  const SkeletonMotion from_bvh = ReadMotionFiles({staging / "walk.bvh"});
  const SkeletonMotion from_amc = ReadMotionFiles({staging / "walk.asf", staging / "walk.amc"});
  const double bvh_error =
      MaxJointPositionDifference(skeleton, motion, from_bvh.skeleton, from_bvh.motion);
  const double amc_error =
      MaxJointPositionDifference(skeleton, motion, from_amc.skeleton, from_amc.motion);

  step(4, "pictures");
  const int tile_width = 320, tile_height = 400;
  // No more pictures than frames: a short walk would otherwise render (and write) one frame
  // several times.
  const int num_pictures = std::min(options.picture_frames, motion.NumFrames());
  RgbImage sheet(tile_width * num_pictures, tile_height * static_cast<int>(bodies.size()));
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
      notify(DemoProgress{.step = 4,
                          .steps = 9,
                          .label = "render",
                          .done = static_cast<int>(b) * num_pictures + p + 1,
                          .total = num_pictures * static_cast<int>(bodies.size()),
                          .detail = {}});
    }
    body_summaries.push_back({{"name", bodies[b].name},
                              {"file", "body_" + bodies[b].name + ".glb"},
                              {"vertices", body.skin.NumVertices()},
                              {"triangles", body.skin.NumTriangles()},
                              {"dof", body.layout.Size()}});
  }
  WritePng(staging / "contact_sheet.png", sheet);

  step(5, "synthetic 4-camera capture");
  // A capture with exact ground truth (docs/CAPTURE_FORMAT.md): the procedural body walking in a
  // textured room seen by a 4-camera ring, background-only frames in 3 periods, noise, shadows.
  SynthOptions synth;
  synth.seed = options.seed;
  synth.background_frames_per_period = 10;
  synth.threads = options.threads;
  const auto [capture_width, capture_height] = ParseImageSize(options.size);
  const Rig rig = MakePresetRig("ring:4", capture_width, capture_height);
  const SynthSummary capture = SynthesizeCapture(
      skeleton, motion, bodies[0].body, rig, synth, staging / "capture",
      [&notify](int done, int total) {
        notify(DemoProgress{
            .step = 5, .steps = 9, .label = "capture", .done = done, .total = total, .detail = {}});
      });

  const fs::path capture_dir = staging / "capture";

  step(6, "segmentation (Gaussian-mixture background model)");
  SegmentPipelineOptions segment;
  segment.capture = capture_dir;
  segment.eval = true;
  segment.segmenter.threads = options.threads;
  const SegmentPipelineSummary segmented = RunSegmentPipeline(segment);

  // Tracks the capture's masks with one body; eval and (for the first body) overlays.
  struct Tracked {
    std::string name;
    TrackingPipelineSummary track;
    EvalPipelineSummary eval;
  };
  std::vector<Tracked> tracked;
  for (std::size_t b = 0; b < bodies.size(); ++b) {
    const std::string& name = bodies[b].name;
    step(7 + static_cast<int>(b), "tracking with the " + name + " body (annealed particle filter)");
    TrackingPipelineOptions track;
    track.capture = capture_dir;
    track.out = staging / ("track_" + name);
    track.body = (staging / (b == 0 ? "body_procedural_tracking.glb" : "body_" + name + ".glb")).string();
    track.masks = "capture";
    track.init = "truth";
    track.annealing.particles = options.particles;
    track.annealing.layers = options.layers;
    track.annealing.seed = options.seed;
    track.annealing.threads = options.threads;
    track.command_line = "markerless demo";
    Tracked result{name,
                   RunTrackingPipeline(track,
                                       [&](const TrackingProgress& p) {
                                         notify(DemoProgress{.step = 7 + static_cast<int>(b),
                                                             .steps = 9,
                                                             .label = "track " + name,
                                                             .done = p.done,
                                                             .total = p.total,
                                                             .detail = fmt::format("E={:.3f}", p.energy)});
                                       }),
                   {}};
    EvalPipelineOptions eval;
    eval.capture = capture_dir;
    eval.result = track.out;
    eval.plots = plots;
    result.eval = RunEvalPipeline(eval);
    tracked.push_back(std::move(result));
  }
  step(9, "overlays");
  OverlayPipelineOptions overlay;
  overlay.capture = capture_dir;
  overlay.result = staging / ("track_" + bodies[0].name);
  overlay.overlay.threads = options.threads;
  const OverlayPipelineSummary drawn = RunOverlayPipeline(overlay);
  const fs::path sheet_path = fs::path("track_" + bodies[0].name) / "overlay" / "contact_sheet.png";

  nlohmann::json summary;
  summary["capture"] = {{"folder", "capture"},
                        {"cameras", capture.cameras},
                        {"frames", capture.frames},
                        {"background_frames_per_camera", capture.background_frames},
                        {"ground_truth_joints_inside_masks", capture.mask_joint_hit_rate}};
  summary["segmentation"] = {{"precision", segmented.overall.Precision()},
                             {"recall", segmented.overall.Recall()},
                             {"f1", segmented.overall.F1()},
                             {"iou", segmented.overall.Iou()}};
  nlohmann::json tracking = nlohmann::json::array();
  for (const Tracked& t : tracked) {
    const EvaluationSummary& e = t.eval.evaluation.summary;
    tracking.push_back({{"body", t.name},
                        {"result", "track_" + t.name},
                        {"frames", t.track.frames},
                        {"frames_per_second", t.track.seconds > 0 ? t.track.frames / t.track.seconds : 0.0},
                        {"mpjpe_mm", e.mpjpe_mm},
                        {"mpjpe_root_aligned_mm", e.root_aligned_mm},
                        {"orientation_error_deg", e.orientation_deg},
                        {"frames_over_100mm", e.frames_over_threshold},
                        {"lost_frames", t.track.lost_frames}});
  }
  summary["tracking"] = tracking;
  summary["skeleton"] = {{"joints", skeleton.NumJoints()}, {"channels", skeleton.NumChannels()}};
  summary["motion"] = {{"frames", motion.NumFrames()}, {"frame_rate_hz", 1.0 / motion.frame_time}};
  summary["pictures_per_body"] = num_pictures;
  summary["bodies"] = body_summaries;
  summary["round_trip_max_joint_error_mm"] = {{"bvh", bvh_error * 1e3},
                                              {"asf_amc", amc_error * 1e3}};
  summary["seconds"] = timer.ElapsedSeconds();
  WriteFileAtomically(staging / "summary.json",
                      [&](std::ostream& out) { out << summary.dump(2) << "\n"; });

  // report.md: what was done, the figures, where to look.
  std::string report = fmt::format(
      "# Markerless demo report\n\n"
      "A {}-frame circular walk of the sample humanoid ({} joints, {} tracking DOF), filmed by a "
      "4-camera ring at {} (procedural room, sensor noise, gain flicker, floor shadows), segmented "
      "by the Gaussian-mixture background model and tracked by the annealed particle filter "
      "(N = {}, M = {}, seed {}).\n\n"
      "## Segmentation (vs ground-truth masks)\n\nprecision {:.3f}, recall {:.3f}, F1 {:.3f}, IoU "
      "{:.3f}\n\n"
      "## Tracking (15 HumanEva joints vs ground truth)\n\n"
      "| body | joint error [mm] | root-aligned [mm] | orientation [deg] | frames > 100 mm | frames/s |\n"
      "|---|---|---|---|---|---|\n",
      capture.frames, skeleton.NumJoints(), bodies[0].body.layout.Size(), options.size,
      options.particles, options.layers, options.seed, segmented.overall.Precision(),
      segmented.overall.Recall(), segmented.overall.F1(), segmented.overall.Iou());
  for (const Tracked& t : tracked) {
    const EvaluationSummary& e = t.eval.evaluation.summary;
    report += fmt::format("| {} | {:.1f} | {:.1f} | {:.1f} | {} / {} | {:.1f} |\n", t.name,
                          e.mpjpe_mm, e.root_aligned_mm, e.orientation_deg,
                          e.frames_over_threshold, e.frames,
                          t.track.seconds > 0 ? t.track.frames / t.track.seconds : 0.0);
  }
  report += fmt::format(
      "\n## Where to look\n\n"
      "- `{}`: tracked (orange) and true (blue) silhouette outlines and skeletons, all views\n"
      "- `track_{}/overlay/`: every overlay frame and one video per camera\n"
      "- `track_*/eval/error_position.png`, `error_orientation.png`: error against frame\n"
      "- `track_*/`: the tracked motion (motion.bvh, motion.asf/.amc, joints.json, state.csv, "
      "log.csv)\n"
      "- `capture/`: the synthetic capture with its masks and ground truth\n"
      "- `contact_sheet.png`, `poses/`, `body_*.glb`, `walk.*`: the bodies and motion files\n",
      sheet_path.string(), bodies[0].name);
  WriteFileAtomically(staging / "report.md", [&](std::ostream& out) { out << report; });

  output.Commit();
  const EvaluationSummary& skin = tracked[0].eval.evaluation.summary;
  const EvaluationSummary& cylinders = tracked[1].eval.evaluation.summary;
  DemoSummary result;
  result.out = options.out;
  result.frames = capture.frames;
  result.cameras = capture.cameras;
  result.segmentation_f1 = segmented.overall.F1();
  result.tracked_frames = tracked[0].track.frames;
  result.skin_mpjpe_mm = skin.mpjpe_mm;
  result.cylinders_mpjpe_mm = cylinders.mpjpe_mm;
  result.skin_orientation_deg = skin.orientation_deg;
  result.cylinders_orientation_deg = cylinders.orientation_deg;
  result.bvh_round_trip_mm = bvh_error * 1e3;
  result.amc_round_trip_mm = amc_error * 1e3;
  result.seconds = timer.ElapsedSeconds();
  result.contact_sheet = sheet_path;
  (void)drawn;
  return result;
}

}  // namespace markerless
