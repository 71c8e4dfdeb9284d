#include "markerless/pipeline/tracking_pipeline.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <utility>
#include <vector>

#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/io/body_file.h"
#include "markerless/io/body_source.h"
#include "markerless/io/bvh.h"
#include "markerless/io/tracking_result.h"
#include "markerless/pipeline/body_tools.h"
#include "markerless/pipeline/initial_state.h"
#include "markerless/track/state_corruption.h"
#include "markerless/pipeline/mask_source.h"
#include "markerless/pipeline/option_values.h"
#include "markerless/util/data_path.h"
#include "markerless/util/error.h"
#include "markerless/util/staged_directory.h"
#include "markerless/util/timer.h"
#include "markerless/util/require.h"

namespace markerless {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

constexpr const char* kVersion = "0.1.0";
constexpr const char* kGroundTruthBody = "ground_truth/body.glb";

Json OptionsJson(const TrackingPipelineOptions& options, const Capture& capture,
                 const AnnealedParticleFilter& filter, const std::string& masks,
                 const std::string& init, int first, int last) {
  const AnnealingOptions& a = filter.options();
  std::vector<double> stddev(a.initial_stddev.data(), a.initial_stddev.data() + a.initial_stddev.size());
  Json json;
  json["body"] = options.body.empty() ? "(default)" : options.body;
  json["skeleton"] = options.skeleton;
  json["masks"] = masks;
  json["init"] = init;
  json["frames"] = fmt::format("{}:{}", first, last);
  json["particles"] = a.particles;
  json["layers"] = a.layers;
  json["survival_rate"] = a.survival_rate;
  json["temporal"] = TemporalModelName(a.temporal);
  json["hierarchical"] = a.hierarchical;
  json["seed"] = a.seed;
  json["threads"] = a.threads;
  json["initial_stddev"] = stddev;
  json["robustness"] = RobustnessSettings(a);
  json["contour_weight"] = filter.energy().options().contour_weight;
  json["closed_mesh"] = filter.energy().render_options().closed_mesh;
  json["tracking_size"] = options.observation.tracking_size;
  json["contour_truncation"] = options.observation.contour_truncation;
  json["init_max_error_m"] = options.init_max_error_m;
  json["no_ground_truth"] = options.no_ground_truth;
  if (init == "auto") {
    const AutoStartOptions& start = options.auto_start;
    json["auto_start"] = {{"headings", start.headings},       {"candidates", start.candidates},
                          {"refine_layers", start.refine_layers}, {"limb_rounds", start.limb_rounds},
                          {"anneal_passes", start.anneal_passes}, {"anneal_scale", start.anneal_scale},
                          {"max_lean", start.max_lean},         {"max_drop", start.max_drop},
                          {"twist_weight", start.twist_weight}, {"fold_weight", start.fold_weight},
                          {"torso_weight", start.torso_weight},
                          {"torso_full_weight", start.torso_full_weight},
                          {"unexplained_weight", start.unexplained_weight}};
  }
  if (!options.corrupt.empty()) json["corrupt"] = options.corrupt;
  if (ResolvedBodySpec(options, capture) == "auto") {
    const BodyFitSettings& fit = options.body_fit;
    json["body_fit"] = {{"skeleton", options.skeleton.empty() ? fit.skeleton : options.skeleton},
                        {"skin", fit.skin}, {"span_s", fit.span_s}, {"frames", fit.fit.frames},
                        {"steps", fit.fit.steps}, {"sweeps", fit.fit.sweeps},
                        {"min_gain", fit.fit.min_gain}, {"pose_passes", fit.fit.pose_passes},
                        {"min_factor", fit.fit.min_factor}, {"max_factor", fit.fit.max_factor},
                        {"min_overall", fit.fit.min_overall}, {"max_overall", fit.fit.max_overall}};
  }
  json["layout_ankles"] = options.layout.ankles;
  json["layout_wrists"] = options.layout.wrists;
  json["layout_spine"] = options.layout.spine;
  json["layout_limits"] = JointLimitSourceName(options.layout.limits);
  return json;
}


}  // namespace

std::pair<StateCorruption, int> ParseCorruption(const std::string& spec) {
  const std::size_t at = spec.find('@');
  MARKERLESS_REQUIRE(at != std::string::npos && at > 0 && at + 1 < spec.size(),
                     "--corrupt '{}': expected PART@FRAME, e.g. heading@60 (PART: heading, "
                     "left_arm, right_arm, left_leg, right_leg)",
                     spec);
  const StateCorruption part = StateCorruptionFromName(spec.substr(0, at));
  const std::string frame_text = spec.substr(at + 1);
  int frame = -1;
  const auto [end, error] =
      std::from_chars(frame_text.data(), frame_text.data() + frame_text.size(), frame);
  MARKERLESS_REQUIRE(error == std::errc() && end == frame_text.data() + frame_text.size() &&
                         frame >= 0,
                     "--corrupt '{}': the frame '{}' is not a capture frame index (0, 1, ...)",
                     spec, frame_text);
  return {part, frame};
}

bool TrackingPipelineOptions::Check(std::string* why) const {
  const auto fail = [why](std::string message) {
    if (why) *why = std::move(message);
    return false;
  };
  if (capture.empty()) return fail("no capture folder given");
  if (out.empty()) return fail("no result folder given (--out)");
  std::string reason;
  if (!annealing.Check(&reason) || !sigma.Check(&reason) || !energy.Check(&reason) ||
      !observation.Check(&reason) || !auto_start.Check(&reason))
    return fail(reason);
  if ((body == "auto" || body.empty()) && !body_fit.Check(&reason)) return fail(reason);
  if (log_every < 0) return fail(fmt::format("--log-every {} is negative", log_every));
  if (!corrupt.empty()) {
    try {
      ParseCorruption(corrupt);
    } catch (const InvalidInputError& error) {
      return fail(error.what());
    }
  }
  if (!(std::isfinite(init_max_error_m) && init_max_error_m > 0))
    return fail(fmt::format("init_max_error_m {} is not positive", init_max_error_m));
  return true;
}

std::string ResolvedBodySpec(const TrackingPipelineOptions& options, const Capture& capture) {
  if (!options.body.empty()) return options.body;
  if (!options.skeleton.empty()) return "procedural";  // a skeleton given: the built-in skin on it
  if (options.no_ground_truth) return "auto";
  const bool truth_skeleton = fs::exists(capture.dir() / kGroundTruthBody) ||
                              !capture.manifest().ground_truth_motion.empty();
  return truth_skeleton ? "procedural" : "auto";
}

BodyModel LoadTrackingBody(const TrackingPipelineOptions& options, const Capture& capture,
                           std::string* description) {
  const std::string spec = ResolvedBodySpec(options, capture);
  MARKERLESS_CHECK(spec != "auto", "LoadTrackingBody: body auto is fitted by the pipeline");
  if (!IsBuiltInSkinSpec(spec)) {
    MARKERLESS_REQUIRE(options.skeleton.empty(),
                     "--skeleton only applies to a built-in skin (procedural, cylinders, "
                     "makehuman) or to auto, not to the body file '{}'",
                     spec);
    if (options.no_ground_truth) {
      const fs::path file = fs::weakly_canonical(fs::absolute(spec));
      const fs::path truth_dir = fs::weakly_canonical(fs::absolute(capture.dir() / "ground_truth"));
      const auto [end, unused] =
          std::mismatch(truth_dir.begin(), truth_dir.end(), file.begin(), file.end());
      MARKERLESS_REQUIRE(end != truth_dir.end(),
                         "--body {} with --no-ground-truth: the file lies in the capture's "
                         "ground_truth folder",
                         spec);
    }
    *description = spec;
    BodyModel body = LoadBody(spec);
    body.Validate();
    return body;
  }
  BodySourceOptions source = MakeBodySourceOptions(options.layout, options.makehuman_dir);
  source.joint_map = options.joint_map;
  source.align_hinges = true;
  Skeleton skeleton;
  std::string skeleton_source;
  const fs::path truth_body = capture.dir() / kGroundTruthBody;
  MARKERLESS_REQUIRE(!options.no_ground_truth || !options.skeleton.empty(),
                     "--body {} with --no-ground-truth: a built-in skin would be built on the "
                     "capture's ground-truth skeleton; pass --body auto (fitted to the "
                     "silhouettes), --skeleton SPEC (e.g. humanoid, an ASF or BVH of your own) or "
                     "a body file",
                     spec);
  if (!options.skeleton.empty()) {
    skeleton = LoadSkeletonSpec(options.skeleton, source);
    skeleton_source = options.skeleton;
  } else if (fs::exists(truth_body)) {
    skeleton = LoadBody(truth_body).skeleton;
    skeleton_source = kGroundTruthBody;
  } else if (!capture.manifest().ground_truth_motion.empty()) {
    skeleton = ReadBvh(capture.dir() / capture.manifest().ground_truth_motion).skeleton;
    skeleton_source = capture.manifest().ground_truth_motion;
  } else {
    MARKERLESS_THROW(InvalidInputError,
                     "--body {}: capture {} has no ground-truth skeleton ({} or a ground-truth "
                     "motion) to build it on; pass --body auto (fitted to the silhouettes), "
                     "--skeleton SPEC or a body file",
                     spec, capture.dir().string(), kGroundTruthBody);
  }
  *description = fmt::format("{} on the skeleton of {}", spec, skeleton_source);
  return BuildBody(skeleton, spec, source);
}

std::string TrackingPipelineSummary::ToString() const {
  std::string text = fmt::format(
      "tracked {} frames ({}..{}) in {:.1f} s ({:.2f} fps, {} evaluations); mean energy {:.4f}",
      frames, first_frame, first_frame + frames - 1, seconds, seconds > 0 ? frames / seconds : 0.0,
      evaluations, mean_energy);
  if (mean_joint_error_m)
    text += fmt::format("; joint error {:.1f} mm mean, {:.1f} mm worst frame",
                        *mean_joint_error_m * 1e3, *max_joint_error_m * 1e3);
  if (lost_frames) text += fmt::format("; lost at {} frames", lost_frames);
  if (empty_views) text += fmt::format("; {} empty views skipped", empty_views);
  if (body_fit)
    text += fmt::format("; body fitted to frames {} in {:.1f} s", fmt::join(body_fit->frames, ", "),
                        body_fit->seconds);
  text += fmt::format("; masks {}, init {}; result in {}", masks, init, result_dir.string());
  return text;
}

TrackingPipelineSummary RunTrackingPipeline(
    const TrackingPipelineOptions& options,
    const std::function<void(const TrackingProgress&)>& progress) {
  if (std::string why; !options.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  // Cheap checks first: the output folder, then the capture.
  if (fs::exists(options.out) && !options.overwrite)
    MARKERLESS_THROW(InvalidInputError, "{} exists; pass --overwrite to replace it",
                     options.out.string());
  const Capture capture =
      Capture::Open(options.capture, CaptureOpenOptions{.ground_truth = !options.no_ground_truth});
  const FrameRange range = ParseFrameRange(options.frames, capture.NumFrames());
  const int first_frame = range.first, last_frame = range.last;
  const int total = last_frame - first_frame + 1;
  MARKERLESS_REQUIRE(!options.no_ground_truth || options.masks != "truth",
                     "--masks truth reads the capture's ground-truth masks, which "
                     "--no-ground-truth forbids; use auto, capture or segment");
  MARKERLESS_REQUIRE(!options.no_ground_truth || options.init != "truth",
                     "--init truth needs the capture's ground truth, which --no-ground-truth "
                     "forbids; use --init auto (the default), standing or a pose file");
  CaptureSegmenterOptions segmenter_options = options.segmenter;
  segmenter_options.threads = options.annealing.threads;
  MaskSource masks(capture, options.masks, segmenter_options);

  TrackingPipelineSummary result;
  result.masks = masks.kind();
  result.first_frame = first_frame;
  const std::string body_spec = ResolvedBodySpec(options, capture);
  const BodyModel body = [&] {
    if (body_spec != "auto") return LoadTrackingBody(options, capture, &result.body);
    BodyFitSettings settings = options.body_fit;
    if (!options.skeleton.empty()) settings.skeleton = options.skeleton;
    if (!options.joint_map.empty()) settings.joint_map = options.joint_map;
    const BodyModel template_body =
        BuildTemplateBody(settings, MakeBodySourceOptions(options.layout, options.makehuman_dir));
    AnnealingOptions fit_annealing = options.annealing;
    if (fit_annealing.initial_stddev.size() == 0)
      fit_annealing.initial_stddev = DefaultInitialStddev(template_body.layout, options.sigma);
    result.body_fit = FitBodyToCapture(capture, &masks, template_body, first_frame, last_frame,
                                       settings, fit_annealing, options.energy, options.observation);
    result.body_fit_table = DescribeBodyFit(*result.body_fit, template_body);
    result.body = fmt::format("auto: {} on the {} skeleton fitted to frames {}", settings.skin,
                              settings.skeleton, fmt::join(result.body_fit->frames, ", "));
    spdlog::info("body fitted to the silhouettes of frames {} in {:.1f} s:\n{}",
                 fmt::join(result.body_fit->frames, ", "), result.body_fit->seconds,
                 result.body_fit_table);
    return result.body_fit->body;
  }();
  // nullopt with --no-ground-truth too: the capture was opened as if it had no ground truth.
  const std::optional<GroundTruthJoints> truth = capture.ReadGroundTruthJoints();
  std::optional<EvalJointSet> eval_set;
  try {
    eval_set = MakeEvalJointSet(body.skeleton);
  } catch (const InvalidInputError& error) {
    MARKERLESS_THROW(InvalidInputError, "body {}: its skeleton has no evaluation joints: {}",
                     result.body, error.what());
  }
  AnnealingOptions annealing = options.annealing;
  if (annealing.initial_stddev.size() == 0)
    annealing.initial_stddev = DefaultInitialStddev(body.layout, options.sigma);
  AnnealedParticleFilter filter(body, annealing, options.energy);

  // Initial state (all but `standing`, which needs the first frame's observations).
  std::string init = options.init;
  if (init.empty()) init = truth ? "truth" : "auto";
  std::optional<Eigen::VectorXd> initial_state;
  if (init == "truth") {
    MARKERLESS_REQUIRE(truth.has_value(), "--init truth: capture {} has no ground-truth joints",
                     capture.dir().string());
    const auto target = TruthJointsOfFrame(*truth, first_frame);
    for (int i = 0; i < kNumEvalJoints; ++i)
      MARKERLESS_REQUIRE(target[i].allFinite(),
                       "--init truth: the ground truth of frame {} of capture {} lacks joint '{}' "
                       "(missing); start at another frame (--frames) or use --init standing",
                       first_frame, capture.dir().string(), EvalJointName(static_cast<EvalJoint>(i)));
    const Eigen::VectorXd start = AlignedBaseState(body, *eval_set, target);
    StateFitSummary fit;
    initial_state = FitStateToPositions(body.skeleton, body.layout, *eval_set, target, start,
                                        StateFitOptions{.max_iterations = 100}, &fit);
    result.init_error_m = fit.final_mean_error_m;
    if (fit.final_mean_error_m > options.init_max_error_m)
      MARKERLESS_THROW(InvalidInputError,
                       "body {}: its skeleton cannot be matched to the ground truth of capture {}: "
                       "fitted to the ground-truth joints of frame {}, the mean joint error is "
                       "{:.1f} mm (max {:.1f} mm) > {:.0f} mm; use a body with the subject's "
                       "skeleton (e.g. --body procedural on the capture's ground truth) or "
                       "--init standing",
                       result.body, capture.dir().string(), first_frame,
                       fit.final_mean_error_m * 1e3, fit.final_max_error_m * 1e3,
                       options.init_max_error_m * 1e3);
  } else if (init == "auto" && result.body_fit) {
    initial_state = result.body_fit->poses.front();  // searched and refined by the fit
    result.init_energy = result.body_fit->start.energy;
    result.init_seconds = result.body_fit->start.seconds;
    result.init_evaluations = result.body_fit->start.evaluations;
  } else if (init != "standing" && init != "auto") {
    initial_state = ReadInitialState(init, body.layout);
  }
  if (initial_state) filter.Initialise(*initial_state);  // InvalidInputError outside the limits
  std::optional<std::pair<StateCorruption, int>> corruption;
  if (!options.corrupt.empty()) {
    corruption = ParseCorruption(options.corrupt);
    MARKERLESS_REQUIRE(corruption->second > first_frame && corruption->second <= last_frame,
                       "--corrupt {}: frame {} is not among the tracked frames {}..{} after the "
                       "first",
                       options.corrupt, corruption->second, first_frame, last_frame);
  }
  result.init = init == "truth" || init == "standing" || init == "auto" ? init : "file";

  // Everything is valid: stage the output.
  StagedDirectory staged(options.out, options.overwrite);
  TrackingResult tracked;
  tracked.info.capture = fs::absolute(capture.dir()).lexically_normal();
  tracked.info.first_frame = first_frame;
  tracked.info.frame_rate_hz = capture.manifest().frame_rate_hz;
  tracked.info.world_up = capture.manifest().world_up;
  tracked.info.options_json = OptionsJson(options, capture, filter, result.masks, init, first_frame, last_frame).dump();
  tracked.info.provenance = {{"tool", "markerless track"},
                             {"version", kVersion},
                             {"command_line", options.command_line},
                             {"seed", std::to_string(options.annealing.seed)},
                             {"body", result.body},
                             {"masks", result.masks},
                             {"init", init},
                             {"ground_truth", options.no_ground_truth ? "not read" : "read"}};
  if (result.body_fit) {
    const BodyFitReport& fit = *result.body_fit;
    std::string factors = fmt::format("overall {:.4f}", fit.proportions.overall);
    for (int i = 0; i < kNumBodySegments; ++i)
      factors += fmt::format(", {} {:.4f}", BodySegmentName(static_cast<BodySegment>(i)),
                             fit.proportions.segment[i]);
    factors += fmt::format(", girth {:.4f}", fit.girth);
    tracked.info.provenance["body_fit_factors"] = factors;
    tracked.info.provenance["body_fit_seconds"] = fmt::format("{:.3f}", fit.seconds);
    tracked.info.provenance["init_energy"] = fmt::format("{:.6f}", fit.start.energy);
  }
  if (result.init == "truth")
    tracked.info.provenance["init_error_mm"] = fmt::format("{:.3f}", result.init_error_m * 1e3);
  tracked.body = body;
  tracked.states.reserve(total);
  tracked.frames.reserve(total);
  tracked.log.reserve(total);

  const std::vector<std::string> names = capture.rig().Names();
  FrameObservations observations;
  observations.views.resize(capture.NumCameras());
  GrayImage mask;
  double energy_sum = 0, joint_error_sum = 0, joint_error_max = 0;
  int joint_error_frames = 0;  // frames with complete ground truth
  JointTransforms world_from_joint;
  Eigen::VectorXd frame_values;
  const Timer timer;
  const auto write = [&](bool complete) {
    tracked.info.complete = complete;
    WriteTrackingResult(staged.staging(), tracked);
    staged.Commit();
  };
  try {
    for (int frame = first_frame; frame <= last_frame; ++frame) {
      for (int c = 0; c < capture.NumCameras(); ++c) {
        masks.Read(c, frame, &mask);
        ViewObservation& view = observations.views[c];
        PrepareViewObservation(capture.rig().cameras[c], mask, options.observation, &view);
        view.camera_name = names[c];
        // The tracker warns about each empty view, naming camera and frame.
        if (!view.usable) ++result.empty_views;
      }
      if (frame == first_frame && init == "standing") {
        filter.InitialiseStanding(observations, capture.manifest().world_up);
      } else if (frame == first_frame && init == "auto" && !result.body_fit) {
        const AutoStartReport start =
            filter.InitialiseAuto(observations, capture.manifest().world_up, options.auto_start);
        result.init_energy = start.energy;
        result.init_seconds = start.seconds;
        result.init_evaluations = start.evaluations;
        tracked.info.provenance["init_energy"] = fmt::format("{:.6f}", start.energy);
        tracked.info.provenance["init_evaluations"] = std::to_string(start.evaluations);
        spdlog::info("frame {}: first pose searched from the silhouettes (heading sector {} of "
                     "{}, energy {:.4f}, {} evaluations, {:.1f} s)",
                     frame, start.sector, start.sector_energy.size(), start.energy,
                     start.evaluations, start.seconds);
        spdlog::debug("first pose search: best energy per heading sector: {:.4f}",
                      fmt::join(start.sector_energy, ", "));
      }
      if (corruption && frame == corruption->second) {
        spdlog::info("frame {}: the state is put wrong ({}) before tracking it", frame,
                     StateCorruptionName(corruption->first));
        filter.Initialise(CorruptState(body.skeleton, body.layout, tracked.states.back(),
                                       corruption->first, capture.manifest().world_up));
      }
      FrameEstimate estimate;
      if (observations.NumUsable() == 0 && !tracked.states.empty()) {
        // Nothing to track from (every mask empty, e.g. the person left the rig's view): keep
        // the previous frame's pose, flagged lost, and go on with the next frame.
        spdlog::warn("frame {}: every view's mask is empty; keeping the previous pose (frame "
                     "flagged lost)",
                     frame);
        const FrameEstimate previous_like = [&] {
          FrameEstimate e;
          e.frame = frame;
          e.state = tracked.states.back();
          e.best_state = e.state;
          e.energy = e.best_energy = tracked.log.back().energy;
          e.lost = true;
          return e;
        }();
        estimate = previous_like;
      } else {
        estimate = filter.Track(observations, frame);  // warns when tracking is lost
      }
      tracked.frames.push_back(frame);
      tracked.states.push_back(estimate.state);
      TrackingLogRow& row = tracked.log.emplace_back();
      row.frame = frame;
      row.energy = estimate.energy;
      row.best_energy = estimate.best_energy;
      row.silhouette = estimate.terms.silhouette;
      row.contour = estimate.terms.contour;
      row.views = estimate.terms.views;
      row.evaluations = estimate.evaluations;
      row.seconds = estimate.seconds;
      row.lost = estimate.lost;
      row.unexplained = estimate.diagnostics.unexplained;
      for (int p = 0; p < kNumTrackedParts; ++p)
        row.off_silhouette[p] = estimate.diagnostics.off_silhouette[p];
      row.suspect = estimate.diagnostics.FlagsString();
      row.recovered = estimate.recovered;
      row.recovery_evaluations = estimate.recovery_evaluations;
      for (const LayerStats& layer : estimate.layers) {
        row.ess.push_back(layer.ess);
        row.lambda.push_back(layer.lambda);
      }
      energy_sum += estimate.energy;
      result.evaluations += estimate.evaluations;
      result.lost_frames += estimate.lost ? 1 : 0;
      ++result.frames;
      std::optional<double> joint_error;
      const bool truth_complete = truth && [&] {
        for (const Eigen::Vector3d& p : TruthJointsOfFrame(*truth, frame))
          if (!p.allFinite()) return false;  // a missing joint: no error for this frame
        return true;
      }();
      if (truth_complete) {
        body.layout.FrameFromState(estimate.state, &frame_values);
        ComputeJointTransforms(body.skeleton, frame_values, &world_from_joint);
        joint_error = MeanEvalJointError(EvalJointPositions(*eval_set, world_from_joint),
                                         TruthJointsOfFrame(*truth, frame));
        joint_error_sum += *joint_error;
        ++joint_error_frames;
        joint_error_max = std::max(joint_error_max, *joint_error);
      }
      if (options.log_every > 0 && result.frames % options.log_every == 0)
        spdlog::info("frame {}: E {:.4f} (silhouette {:.4f}, contour {:.4f}, {} views){}", frame,
                     estimate.energy, estimate.terms.silhouette, estimate.terms.contour,
                     estimate.terms.views,
                     joint_error ? fmt::format(", joint error {:.1f} mm", *joint_error * 1e3) : "");
      if (progress)
        progress(TrackingProgress{result.frames, total, frame, estimate.energy, estimate.lost});
    }
  } catch (...) {
    // Keep what was computed: the frames tracked so far, marked incomplete.
    if (!tracked.states.empty()) {
      try {
        write(false);
        spdlog::error("tracking failed after {} frames ({}..{}); they are in {} "
                      "(result.json \"complete\": false)",
                      tracked.states.size(), first_frame, tracked.frames.back(),
                      options.out.string());
      } catch (const std::exception& error) {
        spdlog::error("could not write the partial result: {}", error.what());
      }
    }
    throw;
  }
  result.seconds = timer.ElapsedSeconds();
  result.mean_energy = result.frames ? energy_sum / result.frames : 0.0;
  if (truth && joint_error_frames > 0) {
    result.mean_joint_error_m = joint_error_sum / joint_error_frames;
    result.max_joint_error_m = joint_error_max;
  }
  write(true);
  result.result_dir = options.out;
  return result;
}

}  // namespace markerless
