#include "markerless/pipeline/experiment.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <tuple>
#include <utility>

#include "markerless/io/body_file.h"
#include "markerless/io/body_source.h"
#include "markerless/io/capture.h"
#include "markerless/pipeline/eval_pipeline.h"
#include "markerless/pipeline/motion_input.h"
#include "markerless/pipeline/overlay_pipeline.h"
#include "markerless/pipeline/segment_pipeline.h"
#include "markerless/pipeline/synth_pipeline.h"
#include "markerless/pipeline/tracking_pipeline.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/timer.h"

namespace markerless {

namespace fs = std::filesystem;

std::vector<ExperimentMotion> DefaultExperimentMotions(const fs::path& data_dir) {
  const fs::path cmu = data_dir / "cmu_asf_amc";
  return {{"07_05", cmu / "07-walk.asf", cmu / "07_05-walk.amc", ""},
          {"16_24", cmu / "16.asf", cmu / "16_24.amc", ""},
          {"16_25", cmu / "16.asf", cmu / "16_25.amc", ""}};
}

std::vector<ExperimentMotion> AccuracySetMotions(const fs::path& data_dir) {
  std::vector<ExperimentMotion> motions = DefaultExperimentMotions(data_dir);
  const fs::path varied = data_dir / "cmu_varied";
  motions.push_back({"05_02", varied / "05.asf", varied / "05_02-dance.amc", ""});
  motions.push_back({"10_05", varied / "10.asf", varied / "10_05-kick.amc", ""});
  motions.push_back({"13_17", varied / "13.asf", varied / "13_17-boxing.amc", ""});
  motions.push_back({"02_06", varied / "02.asf", varied / "02_06-bend_pickup.amc", ""});
  motions.push_back({"64_01", varied / "64.asf", varied / "64_01-golf_swing.amc", ""});
  motions.push_back({"13_29", "", varied / "13_29-jumping_jacks.bvh", "1:"});
  return motions;
}

bool ExperimentOptions::Check(std::string* why) const {
  const auto fail = [why](std::string message) {
    if (why) *why = "experiment: " + std::move(message);
    return false;
  };
  if (out.empty()) return fail("an output folder is required");
  if (motions.empty()) return fail("no motion given");
  if (bodies.empty()) return fail("no tracker body given");
  if (seeds < 1) return fail(fmt::format("--seeds must be >= 1, not {}", seeds));
  if (schedules.empty()) return fail("no schedule given");
  for (const std::string& schedule : schedules) {
    if (schedule != "flat" && schedule != "hierarchical")
      return fail(fmt::format("unknown schedule '{}' (flat or hierarchical)", schedule));
  }
  if (masks != "segment" && masks != "truth")
    return fail(fmt::format("--masks must be segment or truth, not '{}'", masks));
  if (!corrupt.empty()) {
    try {
      ParseCorruption(corrupt);
    } catch (const InvalidInputError& error) {
      return fail(error.what());
    }
  }
  for (const ExperimentMotion& motion : motions) {
    try {
      MotionInput{.motion = motion.motion, .skeleton = motion.skeleton}.Files();
    } catch (const InvalidInputError& error) {
      return fail(fmt::format("motion {}: {}", motion.name, error.what()));
    }
    if (!motion.skeleton.empty() && !fs::exists(motion.skeleton))
      return fail(fmt::format("skeleton file {} of motion {} not found", motion.skeleton.string(),
                              motion.name));
    if (!fs::exists(motion.motion))
      return fail(fmt::format("motion file {} of motion {} not found", motion.motion.string(),
                              motion.name));
  }
  std::string reason;
  if (!annealing.Check(&reason) || !sigma.Check(&reason) || !energy.Check(&reason) ||
      !observation.Check(&reason))
    return fail(reason);
  return true;
}

namespace {

// "makehuman:proxy741" -> "makehuman_proxy741": a folder-safe label.
std::string Label(const std::string& spec) {
  std::string label = spec;
  for (char& c : label) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return label;
}

// A number, or null when it is not finite (e.g. an undefined orientation error).
nlohmann::json NumberOrNull(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
}
double NumberOrNaN(const nlohmann::json& value) {
  return value.is_null() ? std::numeric_limits<double>::quiet_NaN() : value.get<double>();
}

nlohmann::json RunToJson(const ExperimentRun& run) {
  return {{"motion", run.motion},         {"body", run.body},
          {"schedule", run.schedule},     {"seed", run.seed},
          {"frames", run.frames},         {"mpjpe_mm", NumberOrNull(run.mpjpe_mm)},
          {"root_aligned_mm", NumberOrNull(run.root_aligned_mm)},
          {"orientation_deg", NumberOrNull(run.orientation_deg)},
          {"max_frame_mm", NumberOrNull(run.max_frame_mm)},
          {"frames_over_100mm", run.frames_over_100mm},
          {"fps", run.fps},               {"evaluations", run.evaluations},
          {"recovery_error_mm", NumberOrNull(run.recovery_error_mm)},
          {"settings", run.settings}};
}

ExperimentRun RunFromJson(const nlohmann::json& j) {
  ExperimentRun run;
  run.motion = j.at("motion").get<std::string>();
  run.body = j.at("body").get<std::string>();
  run.schedule = j.at("schedule").get<std::string>();
  run.seed = j.at("seed").get<std::uint64_t>();
  run.frames = j.at("frames").get<int>();
  run.mpjpe_mm = NumberOrNaN(j.at("mpjpe_mm"));
  run.root_aligned_mm = NumberOrNaN(j.at("root_aligned_mm"));
  run.orientation_deg = NumberOrNaN(j.at("orientation_deg"));
  run.max_frame_mm = NumberOrNaN(j.at("max_frame_mm"));
  run.frames_over_100mm = j.at("frames_over_100mm").get<int>();
  run.fps = j.at("fps").get<double>();
  run.evaluations = j.at("evaluations").get<std::int64_t>();
  run.settings = j.at("settings").get<std::string>();
  if (j.contains("recovery_error_mm")) run.recovery_error_mm = NumberOrNaN(j.at("recovery_error_mm"));
  return run;
}

// Mean and population standard deviation of the finite values (NaN when there is none).
std::pair<double, double> MeanStd(std::vector<double> values) {
  std::erase_if(values, [](double v) { return !std::isfinite(v); });
  if (values.empty()) return {std::numeric_limits<double>::quiet_NaN(), 0.0};
  double sum = 0;
  for (double v : values) sum += v;
  const double mean = sum / values.size();
  double squares = 0;
  for (double v : values) squares += (v - mean) * (v - mean);
  return {mean, std::sqrt(squares / values.size())};
}

// A report line (nothing without a report callback).
void Report(const std::function<void(const std::string&)>& report, const std::string& line) {
  if (report) report(line);
}

// The settings a capture depends on; a capture made with other settings is made again.
std::string CaptureSettings(const ExperimentMotion& motion, const ExperimentOptions& options) {
  // (Source frames and centring only when set, so that older captures keep their settings.)
  return fmt::format("motion={} {}; actor={}; rig={}; size={}; rate={}; seed={}; masks={}{}{}",
                     motion.skeleton.string(), motion.motion.string(), options.actor, options.rig,
                     options.size, options.frame_rate_hz, options.capture_seed, options.masks,
                     motion.source_frames.empty() ? "" : "; source_frames=" + motion.source_frames,
                     options.centre ? "; centre" : "");
}

// The settings a run depends on (besides its capture, body, schedule and seed).
std::string RunSettings(const std::string& capture_settings, const ExperimentOptions& options) {
  const AnnealingOptions& a = options.annealing;
  return fmt::format(
             "{}; N={}; M={}; alpha={}; temporal={}; sigma_0={}/{}/{}; resolution={}; "
             "contour_weight={}; "
             "truncation={}; {}{}{}",
             capture_settings, a.particles, a.layers, a.survival_rate,
             TemporalModelName(a.temporal), options.sigma.translation, options.sigma.root_rotation,
             options.sigma.joint_rotation, options.observation.tracking_size,
             options.energy.contour_weight, options.observation.contour_truncation,
             // "max_frames=0" (all frames) keeps the fingerprints of experiments made before
             // --frames.
             options.frames.empty() ? std::string("max_frames=0") : "frames=" + options.frames,
             // The 25-DOF layout keeps older fingerprints.
             fmt::format(
                 "{}{}{}{}", options.layout.spine ? "; spine" : "",
                 options.layout.ankles ? "; ankles" : "", options.layout.wrists ? "; wrists" : "",
                 options.layout.limits == JointLimitSource::kSkeleton
                     ? std::string()
                     : std::string("; limits=") + JointLimitSourceName(options.layout.limits)),
             // The paper's filter (no adaptive proposals, no recovery) keeps older fingerprints.
             a.velocity_noise_gain == 0 && !a.recovery.enabled ? std::string()
                                                               : "; " + RobustnessSettings(a)) +
         (options.corrupt.empty() ? std::string() : "; corrupt=" + options.corrupt);
}

// The skeleton spec of a motion: its ASF, or the BVH itself.
std::string SkeletonSpec(const ExperimentMotion& motion) {
  return (motion.skeleton.empty() ? motion.motion : motion.skeleton).string();
}

// Builds (or reuses) the body `skin` on the motion's skeleton as a body file.
// `layout`: the tracking layout (the actor's does not matter).
// `tracker`: a body to track with (its hinges aligned, BodySourceOptions::align_hinges).
fs::path EnsureBody(const fs::path& path, const ExperimentMotion& motion, const std::string& skin,
                    const ExperimentOptions& options, bool tracker,
                    const TrackingLayoutOptions& layout = {}) {
  if (fs::exists(path) && !options.overwrite) return path;
  fs::create_directories(path.parent_path());
  BodySourceOptions source;
  source.makehuman_dir = options.makehuman_dir;
  source.layout = layout;
  source.align_hinges = tracker;
  const BodyModel body = BuildBody(LoadSkeletonSpec(SkeletonSpec(motion), source), skin, source);
  SaveBody(path, body);
  return path;
}

// Synthesises and segments (or reuses) the capture of one motion.
fs::path EnsureCapture(const ExperimentMotion& motion, const fs::path& actor_body,
                       const ExperimentOptions& options,
                       const std::function<void(const std::string&)>& report) {
  const fs::path dir = options.out / "captures" / motion.name;
  const fs::path settings_file = options.out / "captures" / (motion.name + ".settings");
  const std::string settings = CaptureSettings(motion, options);
  const bool finished = fs::exists(dir / kCaptureManifestFile) && fs::exists(settings_file);
  if (finished && !options.overwrite && ReadFileToString(settings_file) != settings)
    MARKERLESS_THROW(InvalidInputError,
                     "experiment: capture {} was made with other settings ({}: '{}', now '{}'); "
                     "pass --overwrite to redo every step, or use another --out",
                     dir.string(), settings_file.string(), ReadFileToString(settings_file),
                     settings);
  bool reuse = !options.overwrite && finished;
  if (reuse && options.masks == "segment") {
    reuse = Capture::Open(dir).manifest().masks.present();
  }
  if (reuse) {
    spdlog::info("experiment: reusing capture {}", dir.string());
    return dir;
  }
  SynthPipelineOptions synth;
  synth.skeleton = motion.skeleton.string();
  synth.motion = motion.motion;
  synth.body = actor_body.string();
  synth.rig = options.rig;
  synth.size = options.size;
  synth.out = dir;
  synth.source.makehuman_dir = options.makehuman_dir;
  synth.synth.frame_rate_hz = options.frame_rate_hz;
  synth.frames = motion.source_frames;
  synth.synth.centre_motion = options.centre;
  synth.synth.seed = options.capture_seed;
  synth.synth.overwrite = true;
  synth.synth.threads = options.annealing.threads;
  synth.command_line = "markerless experiment (capture of " + motion.name + ")";
  const SynthSummary summary = RunSynthPipeline(synth);
  Report(report, fmt::format("experiment: {}: {}", motion.name, summary.ToString()));
  if (options.masks == "segment") {
    SegmentPipelineOptions segment;
    segment.capture = dir;
    segment.eval = true;
    segment.segmenter.threads = options.annealing.threads;
    const SegmentPipelineSummary result = RunSegmentPipeline(segment);
    Report(report, fmt::format("experiment: {}: segmentation F1 {:.3f} IoU {:.3f}", motion.name,
                               result.overall.F1(), result.overall.Iou()));
  }
  // Written last: its presence means the capture (and its masks) are complete.
  WriteFileAtomically(settings_file, [&](std::ostream& out) { out << settings; });
  return dir;
}

ExperimentRun TrackAndEvaluate(const ExperimentMotion& motion, const fs::path& capture,
                               const fs::path& body_file, const std::string& body,
                               const std::string& schedule, std::uint64_t seed,
                               const ExperimentOptions& options,
                               const std::function<void(const std::string&)>& report,
                               fs::path* result_dir) {
  const fs::path dir =
      options.out / "results" / motion.name / (Label(body) + "_" + schedule) / fmt::format("seed{}", seed);
  *result_dir = dir;
  const fs::path run_file = dir / "run.json";
  const std::string settings = RunSettings(CaptureSettings(motion, options), options);
  if (!options.overwrite && fs::exists(run_file)) {
    try {
      ExperimentRun run = RunFromJson(nlohmann::json::parse(ReadFileToString(run_file)));
      if (run.settings == settings) return run;
      MARKERLESS_THROW(InvalidInputError,
                       "experiment: run {} was made with other settings ('{}', now '{}'); pass "
                       "--overwrite to redo every step, or use another --out",
                       dir.string(), run.settings, settings);
    } catch (const InvalidInputError&) {
      throw;
    } catch (const std::exception& e) {
      spdlog::warn("experiment: redoing {} ({} unreadable: {})", dir.string(), run_file.string(),
                   e.what());
    }
  }
  TrackingPipelineOptions track;
  track.capture = capture;
  track.out = dir;
  track.overwrite = true;
  track.body = body_file.string();
  track.masks = options.masks == "truth" ? "truth" : "capture";
  track.init = "truth";
  track.annealing = options.annealing;
  track.annealing.seed = seed;
  track.annealing.hierarchical = schedule == "hierarchical";
  track.sigma = options.sigma;
  track.energy = options.energy;
  track.observation = options.observation;
  track.frames = options.frames;
  track.corrupt = options.corrupt;
  track.command_line = fmt::format("markerless experiment ({} {} {} seed {})", motion.name, body,
                                   schedule, seed);
  const TrackingPipelineSummary tracked = RunTrackingPipeline(track);
  Report(report, fmt::format("experiment: {} {} {} seed {}: {}", motion.name, body, schedule, seed,
                             tracked.ToString()));

  EvalPipelineOptions eval;
  eval.capture = capture;
  eval.result = dir;
  const EvalPipelineSummary evaluated = RunEvalPipeline(eval);
  const EvaluationSummary& summary = evaluated.evaluation.summary;

  ExperimentRun run;
  run.motion = motion.name;
  run.body = body;
  run.schedule = schedule;
  run.seed = seed;
  run.frames = summary.frames;
  run.mpjpe_mm = summary.mpjpe_mm;
  run.root_aligned_mm = summary.root_aligned_mm;
  run.orientation_deg = summary.orientation_deg;
  run.max_frame_mm = summary.max_frame_error_mm;
  run.frames_over_100mm = summary.frames_over_threshold;
  run.fps = tracked.seconds > 0 ? tracked.frames / tracked.seconds : 0.0;
  run.evaluations = tracked.evaluations;
  if (!options.corrupt.empty()) {
    const int corrupt_frame = ParseCorruption(options.corrupt).second;
    double sum = 0;
    int count = 0;
    for (const FrameEvaluation& frame : evaluated.evaluation.frames)
      if (frame.evaluated && frame.frame >= corrupt_frame + 25 && frame.frame <= corrupt_frame + 30) {
        sum += frame.mpjpe_mm;
        ++count;
      }
    if (count > 0) run.recovery_error_mm = sum / count;
  }
  run.settings = settings;
  WriteFileAtomically(run_file, [&](std::ostream& out) { out << RunToJson(run).dump(2) << "\n"; });
  return run;
}

}  // namespace

std::string ExperimentTable(const std::vector<ExperimentRun>& runs) {
  // Groups in first-seen order: (motion, body, schedule), then (all, body, schedule).
  using Key = std::tuple<std::string, std::string, std::string>;
  std::vector<Key> order;
  std::map<Key, std::vector<const ExperimentRun*>> groups;
  auto add = [&](const Key& key, const ExperimentRun& run) {
    if (!groups.count(key)) order.push_back(key);
    groups[key].push_back(&run);
  };
  for (const ExperimentRun& run : runs) add({run.motion, run.body, run.schedule}, run);
  std::vector<Key> all_keys;
  for (const ExperimentRun& run : runs) {
    const Key key{"all", run.body, run.schedule};
    if (!groups.count(key)) all_keys.push_back(key);
    groups[key].push_back(&run);
  }
  order.insert(order.end(), all_keys.begin(), all_keys.end());

  const bool corrupted = std::any_of(runs.begin(), runs.end(), [](const ExperimentRun& run) {
    return std::isfinite(run.recovery_error_mm);
  });
  std::ostringstream table;
  table << "| motion | tracker body | schedule | seeds | frames | joint error [mm] | worst seed "
           "[mm] | root-aligned [mm] | orientation [deg] | worst frame [mm] | frames > 100 mm | "
           "frames/s |"
        << (corrupted ? " back < 50 mm 25-30 frames after the corruption |\n" : "\n")
        << "|---|---|---|---|---|---|---|---|---|---|---|---|" << (corrupted ? "---|\n" : "\n");
  for (const Key& key : order) {
    const std::vector<const ExperimentRun*>& group = groups[key];
    std::vector<double> mpjpe, aligned, orientation, fps;
    double worst = 0, worst_run = 0;
    int over = 0, frames = 0;
    std::vector<std::uint64_t> seeds;
    int recovered = 0, corrupted_runs = 0;
    for (const ExperimentRun* run : group) {
      if (std::isfinite(run->recovery_error_mm)) {
        ++corrupted_runs;
        recovered += run->recovery_error_mm < 50.0;
      }
      mpjpe.push_back(run->mpjpe_mm);
      aligned.push_back(run->root_aligned_mm);
      orientation.push_back(run->orientation_deg);
      fps.push_back(run->fps);
      worst = std::max(worst, run->max_frame_mm);
      worst_run = std::max(worst_run, run->mpjpe_mm);
      over += run->frames_over_100mm;
      frames += run->frames;
      if (std::find(seeds.begin(), seeds.end(), run->seed) == seeds.end()) seeds.push_back(run->seed);
    }
    const auto [m, ms] = MeanStd(mpjpe);
    const auto [a, as] = MeanStd(aligned);
    const auto [o, os] = MeanStd(orientation);
    const auto [f, fs_] = MeanStd(fps);
    const bool all = std::get<0>(key) == "all";
    table << fmt::format(
        "| {} | {} | {} | {} | {} | {:.1f} ± {:.1f} | {:.1f} | {:.1f} ± {:.1f} | {:.1f} ± {:.1f} | "
        "{:.1f} | {} ({:.1f} %) | {:.1f} |",
        all ? "**all**" : std::get<0>(key), std::get<1>(key), std::get<2>(key), seeds.size(),
        frames, m, ms, worst_run, a, as, o, os, worst, over, frames ? 100.0 * over / frames : 0.0,
        f);
    if (corrupted) table << fmt::format(" {} of {} |", recovered, corrupted_runs);
    table << "\n";
  }
  return table.str();
}

ExperimentSummary RunExperimentPipeline(
    const ExperimentOptions& options, const std::function<void(const std::string& line)>& report) {
  if (std::string why; !options.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  fs::create_directories(options.out);
  ExperimentSummary result;
  const Timer timer;
  fs::path first_capture, first_result;
  for (const ExperimentMotion& motion : options.motions) {
    const fs::path actor = EnsureBody(options.out / "bodies" / (motion.name + "_actor.glb"), motion,
                                      options.actor, options, /*tracker=*/false);
    const fs::path capture = EnsureCapture(motion, actor, options, report);
    for (const std::string& body : options.bodies) {
      // Tracker bodies carry the tracking layout (in the file name too); the actor's does not
      // matter, so even the actor's own skin is built again for tracking.
      const TrackingLayoutOptions& l = options.layout;
      const std::string layout_label = fmt::format(
          "{}{}{}{}", l.spine ? "_spine" : "", l.ankles ? "_ankles" : "", l.wrists ? "_wrists" : "",
          l.limits == JointLimitSource::kSkeleton
              ? std::string()
              : std::string("_limits_") + JointLimitSourceName(l.limits));
      const fs::path body_file = EnsureBody(
          options.out / "bodies" / (motion.name + "_" + Label(body) + layout_label + ".glb"),
          motion, body, options, /*tracker=*/true, options.layout);
      for (const std::string& schedule : options.schedules) {
        for (int k = 0; k < options.seeds; ++k) {
          fs::path result_dir;
          result.runs.push_back(TrackAndEvaluate(motion, capture, body_file, body, schedule,
                                                 options.first_seed + k, options, report,
                                                 &result_dir));
          if (first_result.empty()) {
            first_result = result_dir;
            first_capture = capture;
          }
          // Rewritten after every run, so an interrupted experiment keeps its table so far.
          result.table = ExperimentTable(result.runs);
          WriteFileAtomically(options.out / "runs.csv", [&](std::ostream& out) {
            out << "motion,body,schedule,seed,frames,mpjpe_mm,root_aligned_mm,orientation_deg,"
                   "max_frame_mm,frames_over_100mm,fps,evaluations"
                << (options.corrupt.empty() ? "\n" : ",recovery_error_mm\n");
            for (const ExperimentRun& r : result.runs) {
              out << fmt::format("{},{},{},{},{},{:.3f},{:.3f},{:.3f},{:.3f},{},{:.3f},{}",
                                 r.motion, r.body, r.schedule, r.seed, r.frames, r.mpjpe_mm,
                                 r.root_aligned_mm, r.orientation_deg, r.max_frame_mm,
                                 r.frames_over_100mm, r.fps, r.evaluations);
              if (!options.corrupt.empty()) out << fmt::format(",{:.3f}", r.recovery_error_mm);
              out << "\n";
            }
          });
        }
      }
    }
  }
  const AnnealingOptions& a = options.annealing;
  std::ostringstream doc;
  doc << "# Tracking accuracy on synthetic captures of CMU motions\n\n"
      << "Made by:\n\n```\n" << options.command_line << "\n```\n\n"
      << fmt::format(
             "Synthetic captures ({} at {}, {} Hz, procedural room with sensor noise, gain flicker "
             "and floor shadows{}) of each CMU motion with the actor = {} bound to the subject's "
             "skeleton; masks from {}; tracker: N = {} particles, M = {} layers, survival "
             "rate {}, {} velocity, P_0 stddev {} m (root translation), {} rad (root rotation), {} "
             "rad (joints), tracking at {} px (longer side), contour weight {}, tracking layout "
             "{}, {}, initialised from the ground truth at the first frame. Errors over the 15 "
             "HumanEva joints; mean ± std over seeds of each run's mean; frames/s is wall time on "
             "this machine with {} threads.\n\n",
             options.rig, options.size, options.frame_rate_hz,
             options.centre ? "; each motion's root path centred in the rig" : "", options.actor,
             options.masks == "segment" ? "our segmentation (markerless segment)"
                                        : "the ground-truth masks",
             a.particles, a.layers, a.survival_rate, TemporalModelName(a.temporal),
             options.sigma.translation, options.sigma.root_rotation, options.sigma.joint_rotation,
             options.observation.tracking_size, options.energy.contour_weight,
             fmt::format("25 DOF{}{}{}", options.layout.spine ? " + mid-spine" : "",
                         options.layout.ankles ? " + ankles" : "",
                         options.layout.wrists ? " + wrists" : ""),
             RobustnessSettings(a), a.threads == 0 ? std::string("all") : std::to_string(a.threads))
      << result.table
      << fmt::format("\nTotal wall time {:.0f} s.\n", timer.ElapsedSeconds());
  result.table = doc.str();

  if (options.overlay && !first_result.empty()) {
    OverlayPipelineOptions overlay;
    overlay.capture = first_capture;
    overlay.result = first_result;
    overlay.out = first_result / "overlay";
    overlay.overwrite = true;
    overlay.overlay.video = false;
    overlay.overlay.sheet_scale = 0.3;  // a small picture for docs/results
    const OverlayPipelineSummary drawn = RunOverlayPipeline(overlay);
    result.overlay_sheet = drawn.out / "contact_sheet.png";
    result.table += fmt::format("\nOverlay contact sheet: {}\n",
                                fs::relative(result.overlay_sheet, options.out).string());
  }
  WriteFileAtomically(options.out / "table.md", [&](std::ostream& out) { out << result.table; });
  return result;
}

}  // namespace markerless
