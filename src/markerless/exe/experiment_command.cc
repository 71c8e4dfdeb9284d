#include "markerless/exe/experiment_command.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdio>
#include <map>
#include <sstream>
#include <tuple>

#include "markerless/exe/commands.h"
#include "markerless/exe/eval_command.h"
#include "markerless/exe/overlay_command.h"
#include "markerless/exe/segment_command.h"
#include "markerless/exe/synth_command.h"
#include "markerless/exe/track_command.h"
#include "markerless/io/body_file.h"
#include "markerless/io/body_source.h"
#include "markerless/io/capture.h"
#include "markerless/util/data_path.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/timer.h"

namespace markerless {

namespace fs = std::filesystem;

std::vector<ExperimentMotion> DefaultExperimentMotions(const fs::path& data_dir) {
  const fs::path cmu = data_dir / "cmu_asf_amc";
  return {{"07_05", cmu / "07-walk.asf", cmu / "07_05-walk.amc"},
          {"16_24", cmu / "16.asf", cmu / "16_24.amc"},
          {"16_25", cmu / "16.asf", cmu / "16_25.amc"}};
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

void CheckOptions(const ExperimentOptions& options) {
  MARKERLESS_CHECK(!options.out.empty(), "experiment: an output folder is required");
  MARKERLESS_CHECK(!options.motions.empty(), "experiment: no motion given");
  MARKERLESS_CHECK(!options.bodies.empty(), "experiment: no tracker body given");
  MARKERLESS_CHECK(options.seeds >= 1, "experiment: --seeds must be >= 1, not {}", options.seeds);
  MARKERLESS_CHECK(!options.schedules.empty(), "experiment: no schedule given");
  for (const std::string& schedule : options.schedules) {
    MARKERLESS_CHECK(schedule == "flat" || schedule == "hierarchical",
                     "experiment: unknown schedule '{}' (flat or hierarchical)", schedule);
  }
  MARKERLESS_CHECK(options.masks == "segment" || options.masks == "truth",
                   "experiment: --masks must be segment or truth, not '{}'", options.masks);
  MARKERLESS_CHECK(options.max_frames >= 0, "experiment: --max-frames must be >= 0");
  for (const ExperimentMotion& motion : options.motions) {
    MARKERLESS_CHECK(fs::exists(motion.skeleton), "experiment: skeleton file {} of motion {} not found",
                     motion.skeleton.string(), motion.name);
    MARKERLESS_CHECK(fs::exists(motion.motion), "experiment: motion file {} of motion {} not found",
                     motion.motion.string(), motion.name);
  }
  std::string why;
  MARKERLESS_CHECK(options.annealing.Check(&why), "experiment: {}", why);
  MARKERLESS_CHECK(options.sigma.Check(&why), "experiment: {}", why);
  MARKERLESS_CHECK(options.energy.Check(&why), "experiment: {}", why);
  MARKERLESS_CHECK(options.observation.Check(&why), "experiment: {}", why);
}

// The settings a capture depends on; a capture made with other settings is made again.
std::string CaptureSettings(const ExperimentMotion& motion, const ExperimentOptions& options) {
  return fmt::format("motion={} {}; actor={}; rig={}; size={}; rate={}; seed={}; masks={}",
                     motion.skeleton.string(), motion.motion.string(), options.actor, options.rig,
                     options.size, options.frame_rate_hz, options.capture_seed, options.masks);
}

// The settings a run depends on (besides its capture, body, schedule and seed).
std::string RunSettings(const std::string& capture_settings, const ExperimentOptions& options) {
  const AnnealingOptions& a = options.annealing;
  return fmt::format(
      "{}; N={}; M={}; alpha={}; temporal={}; sigma_0={}/{}/{}; resolution={}; contour_weight={}; "
      "truncation={}; max_frames={}",
      capture_settings, a.particles, a.layers, a.survival_rate, TemporalModelName(a.temporal),
      options.sigma.translation, options.sigma.root_rotation, options.sigma.joint_rotation,
      options.observation.tracking_size, options.energy.contour_weight,
      options.observation.contour_truncation, options.max_frames);
}

// Builds (or reuses) the body `skin` on `skeleton` as a body file.
fs::path EnsureBody(const fs::path& path, const fs::path& skeleton, const std::string& skin,
                    const ExperimentOptions& options) {
  if (fs::exists(path) && !options.overwrite) return path;
  fs::create_directories(path.parent_path());
  BodySourceOptions source;
  source.makehuman_dir = options.makehuman_dir;
  const BodyModel body = BuildBody(LoadSkeletonSpec(skeleton.string(), source), skin, source);
  SaveBody(path, body);
  return path;
}

// Synthesises and segments (or reuses) the capture of one motion.
fs::path EnsureCapture(const ExperimentMotion& motion, const fs::path& actor_body,
                       const ExperimentOptions& options) {
  const fs::path dir = options.out / "captures" / motion.name;
  const fs::path settings_file = options.out / "captures" / (motion.name + ".settings");
  const std::string settings = CaptureSettings(motion, options);
  bool reuse = !options.overwrite && fs::exists(dir / kCaptureManifestFile) &&
               fs::exists(settings_file) && ReadFileToString(settings_file) == settings;
  if (reuse && options.masks == "segment") {
    reuse = Capture::Open(dir).manifest().masks.present();
  }
  if (reuse) {
    spdlog::info("experiment: reusing capture {}", dir.string());
    return dir;
  }
  SynthCommandOptions synth;
  synth.skeleton = motion.skeleton.string();
  synth.motion = motion.motion;
  synth.body = actor_body.string();
  synth.rig = options.rig;
  synth.size = options.size;
  synth.out = dir;
  synth.source.makehuman_dir = options.makehuman_dir;
  synth.synth.frame_rate_hz = options.frame_rate_hz;
  synth.synth.seed = options.capture_seed;
  synth.synth.overwrite = true;
  synth.synth.threads = options.annealing.threads;
  synth.command_line = "markerless experiment (capture of " + motion.name + ")";
  const SynthSummary summary = RunSynthImpl(synth);
  std::printf("experiment: %s: %s\n", motion.name.c_str(), summary.ToString().c_str());
  if (options.masks == "segment") {
    SegmentCommandOptions segment;
    segment.capture = dir;
    segment.eval = true;
    segment.segmenter.threads = options.annealing.threads;
    const SegmentCommandResult result = RunSegmentImpl(segment);
    std::printf("experiment: %s: segmentation F1 %.3f IoU %.3f\n", motion.name.c_str(),
                result.overall.F1(), result.overall.Iou());
  }
  // Written last: its presence means the capture (and its masks) are complete.
  WriteFileAtomically(settings_file, [&](std::ostream& out) { out << settings; });
  return dir;
}

ExperimentRun TrackAndEvaluate(const ExperimentMotion& motion, const fs::path& capture,
                               const fs::path& body_file, const std::string& body,
                               const std::string& schedule, std::uint64_t seed,
                               const ExperimentOptions& options, fs::path* result_dir) {
  const fs::path dir =
      options.out / "results" / motion.name / (Label(body) + "_" + schedule) / fmt::format("seed{}", seed);
  *result_dir = dir;
  const fs::path run_file = dir / "run.json";
  const std::string settings = RunSettings(CaptureSettings(motion, options), options);
  if (!options.overwrite && fs::exists(run_file)) {
    try {
      ExperimentRun run = RunFromJson(nlohmann::json::parse(ReadFileToString(run_file)));
      if (run.settings == settings) return run;
      spdlog::info("experiment: redoing {} (made with other settings)", dir.string());
    } catch (const std::exception& e) {
      spdlog::warn("experiment: redoing {} ({} unreadable: {})", dir.string(), run_file.string(),
                   e.what());
    }
  }
  TrackCommandOptions track;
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
  if (options.max_frames > 0) track.frames = std::to_string(options.max_frames);
  track.command_line = fmt::format("markerless experiment ({} {} {} seed {})", motion.name, body,
                                   schedule, seed);
  const TrackCommandResult tracked = RunTrackImpl(track);
  std::printf("experiment: %s %s %s seed %llu: %s\n", motion.name.c_str(), body.c_str(),
              schedule.c_str(), static_cast<unsigned long long>(seed), tracked.ToString().c_str());

  EvalCommandOptions eval;
  eval.capture = capture;
  eval.result = dir;
  const EvalCommandResult evaluated = RunEvalImpl(eval);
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

  std::ostringstream table;
  table << "| motion | tracker body | schedule | seeds | frames | joint error [mm] | root-aligned "
           "[mm] | orientation [deg] | worst frame [mm] | frames > 100 mm | frames/s |\n"
        << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Key& key : order) {
    const std::vector<const ExperimentRun*>& group = groups[key];
    std::vector<double> mpjpe, aligned, orientation, fps;
    double worst = 0;
    int over = 0, frames = 0;
    std::vector<std::uint64_t> seeds;
    for (const ExperimentRun* run : group) {
      mpjpe.push_back(run->mpjpe_mm);
      aligned.push_back(run->root_aligned_mm);
      orientation.push_back(run->orientation_deg);
      fps.push_back(run->fps);
      worst = std::max(worst, run->max_frame_mm);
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
        "| {} | {} | {} | {} | {} | {:.1f} ± {:.1f} | {:.1f} ± {:.1f} | {:.1f} ± {:.1f} | {:.1f} | "
        "{} ({:.1f} %) | {:.1f} |\n",
        all ? "**all**" : std::get<0>(key), std::get<1>(key), std::get<2>(key), seeds.size(),
        frames, m, ms, a, as, o, os, worst, over, frames ? 100.0 * over / frames : 0.0, f);
  }
  return table.str();
}

ExperimentResult RunExperimentImpl(const ExperimentOptions& options) {
  CheckOptions(options);
  fs::create_directories(options.out);
  ExperimentResult result;
  const Timer timer;
  fs::path first_capture, first_result;
  for (const ExperimentMotion& motion : options.motions) {
    const fs::path actor = EnsureBody(options.out / "bodies" / (motion.name + "_actor.glb"),
                                      motion.skeleton, options.actor, options);
    const fs::path capture = EnsureCapture(motion, actor, options);
    for (const std::string& body : options.bodies) {
      // The actor's own skin is the tracker body "skin" (same file); others are built alike.
      const fs::path body_file =
          body == options.actor
              ? actor
              : EnsureBody(options.out / "bodies" / (motion.name + "_" + Label(body) + ".glb"),
                           motion.skeleton, body, options);
      for (const std::string& schedule : options.schedules) {
        for (int k = 0; k < options.seeds; ++k) {
          fs::path result_dir;
          result.runs.push_back(TrackAndEvaluate(motion, capture, body_file, body, schedule,
                                                 options.first_seed + k, options, &result_dir));
          if (first_result.empty()) {
            first_result = result_dir;
            first_capture = capture;
          }
          // Rewritten after every run, so an interrupted experiment keeps its table so far.
          result.table = ExperimentTable(result.runs);
          WriteFileAtomically(options.out / "runs.csv", [&](std::ostream& out) {
            out << "motion,body,schedule,seed,frames,mpjpe_mm,root_aligned_mm,orientation_deg,"
                   "max_frame_mm,frames_over_100mm,fps,evaluations\n";
            for (const ExperimentRun& r : result.runs) {
              out << fmt::format("{},{},{},{},{},{:.3f},{:.3f},{:.3f},{:.3f},{},{:.3f},{}\n",
                                 r.motion, r.body, r.schedule, r.seed, r.frames, r.mpjpe_mm,
                                 r.root_aligned_mm, r.orientation_deg, r.max_frame_mm,
                                 r.frames_over_100mm, r.fps, r.evaluations);
            }
          });
        }
      }
    }
  }
  const AnnealingOptions& a = options.annealing;
  std::ostringstream doc;
  doc << "# Skin vs cylinder body: the paper's comparison\n\n"
      << "Made by:\n\n```\n" << options.command_line << "\n```\n\n"
      << fmt::format(
             "Synthetic captures ({} at {}, {} Hz, procedural room with sensor noise, gain flicker "
             "and floor shadows) of each CMU motion with the actor = {} bound to the subject's "
             "ASF skeleton; masks from {}; tracker: N = {} particles, M = {} layers, survival "
             "rate {}, {} velocity, P_0 stddev {} m (root translation), {} rad (root rotation), {} "
             "rad (joints), tracking at {} px (longer side), contour weight {}, initialised from "
             "the ground truth at the first frame. Errors over the 15 HumanEva joints; mean ± std "
             "over seeds of each run's mean; frames/s is wall time on this machine with {} "
             "threads.\n\n",
             options.rig, options.size, options.frame_rate_hz, options.actor,
             options.masks == "segment" ? "our segmentation (markerless segment)"
                                        : "the ground-truth masks",
             a.particles, a.layers, a.survival_rate, TemporalModelName(a.temporal),
             options.sigma.translation, options.sigma.root_rotation, options.sigma.joint_rotation,
             options.observation.tracking_size, options.energy.contour_weight,
             a.threads == 0 ? std::string("all") : std::to_string(a.threads))
      << result.table
      << fmt::format("\nTotal wall time {:.0f} s.\n", timer.ElapsedSeconds());
  result.table = doc.str();

  if (options.overlay && !first_result.empty()) {
    OverlayCommandOptions overlay;
    overlay.capture = first_capture;
    overlay.result = first_result;
    overlay.out = first_result / "overlay";
    overlay.overwrite = true;
    overlay.overlay.video = false;
    overlay.overlay.sheet_scale = 0.3;  // a small picture for docs/results
    const OverlayCommandResult drawn = RunOverlayImpl(overlay);
    result.overlay_sheet = drawn.out / "contact_sheet.png";
    result.table += fmt::format("\nOverlay contact sheet: {}\n",
                                fs::relative(result.overlay_sheet, options.out).string());
  }
  WriteFileAtomically(options.out / "table.md", [&](std::ostream& out) { out << result.table; });
  return result;
}

int RunExperiment(int argc, char** argv) {
  CLI::App app(
      "The paper's experiment: synthetic captures of CMU walks (actor = the MakeHuman skin bound\n"
      "to the subject's skeleton), segmented, tracked with the skin and with cylinders over the\n"
      "same skeleton, several seeds, evaluated; writes OUT/table.md and OUT/runs.csv. Finished\n"
      "steps are reused, so an interrupted run continues (--overwrite redoes everything).",
      "markerless experiment");
  ExperimentOptions options;
  const std::optional<fs::path> data = SharedDataDir();
  std::vector<std::string> motion_specs;
  app.add_option("--out,-o", options.out, "Experiment folder")->required();
  app.add_option("--motion", motion_specs,
                 "NAME=SKELETON.asf,MOTION.amc (repeatable; default: the shared CMU walks 07_05, "
                 "16_24, 16_25)");
  app.add_option("--bodies", options.bodies, "Tracker skins (comma-separated)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--actor", options.actor, "The actor's skin")->capture_default_str();
  app.add_option("--schedules", options.schedules, "flat and/or hierarchical (comma-separated)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--seeds", options.seeds, "Seeds per configuration")->capture_default_str();
  app.add_option("--first-seed", options.first_seed, "First seed")->capture_default_str();
  app.add_option("--max-frames", options.max_frames, "Track at most this many frames (0: all)")
      ->capture_default_str();
  app.add_option("--rig", options.rig, "Synth rig")->capture_default_str();
  app.add_option("--size", options.size, "Synth image size")->capture_default_str();
  app.add_option("--rate", options.frame_rate_hz, "Capture rate [Hz]")->capture_default_str();
  app.add_option("--masks", options.masks, "segment | truth")->capture_default_str();
  app.add_option("--particles", options.annealing.particles, "N")->capture_default_str();
  app.add_option("--layers", options.annealing.layers, "M")->capture_default_str();
  app.add_option("--survival-rate", options.annealing.survival_rate, "alpha_m")
      ->capture_default_str();
  std::string temporal = TemporalModelName(options.annealing.temporal);
  AddTrackerModelFlags(&app, &temporal, &options.sigma);
  app.add_option("--resolution", options.observation.tracking_size,
                 "Tracking resolution (longer side) [px]")
      ->capture_default_str();
  app.add_option("--contour-weight", options.energy.contour_weight, "alpha of the contour term")
      ->capture_default_str();
  app.add_option("--threads", options.annealing.threads, "Worker threads (0: all cores)")
      ->capture_default_str();
  app.add_option("--makehuman-dir", options.makehuman_dir, "MakeHuman assets");
  bool no_overlay = false;
  app.add_flag("--no-overlay", no_overlay, "Skip the overlay contact sheet");
  app.add_flag("--overwrite", options.overwrite, "Redo every step");
  app.footer(
      "Example (the committed docs/results table; experiments/paper_comparison.sh):\n"
      "  markerless experiment --out paper_experiment --seeds 5");
  CLI11_PARSE(app, argc, argv);
  options.overlay = !no_overlay;
  options.annealing.temporal = TemporalModelFromName(temporal);
  options.command_line = "markerless experiment";
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool plain = !arg.empty() && arg.find_first_of(" \t'\"$\\;&|<>*?()") == std::string::npos;
    options.command_line += plain ? " " + arg : " '" + arg + "'";
  }
  if (options.makehuman_dir.empty() && data) options.makehuman_dir = *data / "makehuman";
  if (motion_specs.empty()) {
    MARKERLESS_CHECK(data.has_value(),
                     "experiment: the shared data folder {} is missing; give --motion NAME=ASF,AMC",
                     SharedDataDirSetting().string());
    options.motions = DefaultExperimentMotions(*data);
  }
  for (const std::string& spec : motion_specs) {
    const std::size_t eq = spec.find('='), comma = spec.find(',');
    MARKERLESS_CHECK(eq != std::string::npos && comma != std::string::npos && comma > eq,
                     "experiment: --motion '{}' is not NAME=SKELETON.asf,MOTION.amc", spec);
    options.motions.push_back({spec.substr(0, eq), spec.substr(eq + 1, comma - eq - 1),
                               spec.substr(comma + 1)});
  }
  const ExperimentResult result = RunExperimentImpl(options);
  std::printf("%s\nwrote %s\n", result.table.c_str(), (options.out / "table.md").string().c_str());
  return 0;
}

}  // namespace markerless
