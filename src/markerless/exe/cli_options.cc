#include "markerless/exe/cli_options.h"

#include <algorithm>
#include <cctype>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "markerless/body/tracking_layout.h"
#include "markerless/pipeline/body_fit_pipeline.h"
#include "markerless/track/tracker.h"
#include "markerless/util/error.h"

namespace markerless {

namespace {

// An option whose value names an enum, in any letter case: parsed by from_name (whose
// InvalidInputError message is the flag's error), its default shown by to_name. The names live
// only beside the enum, so the flag cannot drift from them.
template <typename Enum>
void AddNamedEnumOption(CLI::App* app, const std::string& flag, Enum* target,
                        Enum (*from_name)(const std::string&), const char* (*to_name)(Enum),
                        const std::string& help) {
  const auto lower = [](std::string text) {
    std::transform(text.begin(), text.end(), text.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return text;
  };
  app->add_option_function<std::string>(
         flag, [=](const std::string& value) { *target = from_name(lower(value)); }, help)
      ->check(CLI::Validator(
          [=](std::string& value) -> std::string {
            try {
              from_name(lower(value));
              return {};
            } catch (const InvalidInputError& error) {
              return error.what();
            }
          },
          "NAME"))
      ->default_str(to_name(*target));
}

// A validator accepting numbers for which accept(value) holds; `rule` completes the message.
CLI::Validator NumberValidator(bool (*accept)(double), const char* rule, const char* name) {
  return CLI::Validator(
      [accept, rule](std::string& input) -> std::string {
        double value = 0;
        if (!CLI::detail::lexical_cast(input, value)) return "'" + input + "' is not a number";
        if (!accept(value)) return input + " is not " + rule;
        return {};
      },
      name);
}

}  // namespace

CLI::Validator Positive() {
  return NumberValidator([](double v) { return v > 0; }, "> 0", "POSITIVE");
}

CLI::Validator NonNegative() {
  return NumberValidator([](double v) { return v >= 0; }, ">= 0", "NONNEGATIVE");
}

void AddOutFlag(CLI::App* app, std::filesystem::path* out, const std::string& what,
                bool required) {
  CLI::Option* option = app->add_option("--out,-o", *out, what);
  if (required) option->required();
}

void AddOverwriteFlag(CLI::App* app, bool* overwrite, const std::string& what) {
  app->add_flag("--overwrite", *overwrite,
                "Replace " + what + " if it exists (without --overwrite an existing output is an "
                "error)");
}

void AddFramesFlag(CLI::App* app, std::string* frames, const std::string& what) {
  app->add_option("--frames", *frames, what + ": " + kFrameRangeHelp + "; default all");
}

void AddBodyFlag(CLI::App* app, std::string* body, const std::string& what) {
  app->add_option("--body", *body,
                  what + ": a body file (.glb/.gltf from `markerless body`), procedural | "
                  "cylinders | makehuman[:proxy741|male1591|female1605], or a mesh file "
                  "(.glb .gltf .fbx .dae .obj)")
      ->capture_default_str();
}

void AddThreadsFlag(CLI::App* app, int* threads) {
  app->add_option("--threads", *threads, "Worker threads (0: all cores); output identical")
      ->check(NonNegative())
      ->capture_default_str();
}

void AddSeedFlag(CLI::App* app, std::uint64_t* seed) {
  app->add_option("--seed", *seed, "Seed of every random draw")->capture_default_str();
}

void AddSizeFlag(CLI::App* app, std::string* size, const std::string& what) {
  app->add_option("--size", *size, what + " WIDTHxHEIGHT [px]")->capture_default_str();
}

void AddMotionFlags(CLI::App* app, std::filesystem::path* motion, std::string* skeleton,
                    const std::string& motion_help, const std::string& skeleton_help) {
  app->add_option("--motion", *motion, "Motion: M.bvh, or M.amc with --skeleton S.asf; " + motion_help);
  app->add_option("--skeleton", *skeleton,
                  "Skeleton: S.asf of an --motion M.amc" +
                      (skeleton_help.empty() ? std::string() : "; " + skeleton_help));
}

// The sigma flags are checked by InitialStddevOptions::Check (finite, >= 0), whose message names
// the value; CLI11's range check would print the bound as a 300-digit number.
void AddTrackerModelFlags(CLI::App* app, std::string* temporal, InitialStddevOptions* sigma) {
  app->add_option("--temporal", *temporal,
                  "Temporal model: root (constant velocity of the root translation, zero for the "
                  "rest), root_pose (the root translation and rotations), zero (velocity: the paper's) or "
                  "constant (velocity of every DOF)")
      ->check(CLI::IsMember({"zero", "constant", "root", "root_pose"}))
      ->capture_default_str();
  app->add_option("--sigma-translation", sigma->translation,
                  "P_0: stddev of the root translation in the first layer [m]")
      ->capture_default_str();
  app->add_option("--sigma-root", sigma->root_rotation, "P_0: stddev of the root rotations [rad]")
      ->capture_default_str();
  app->add_option("--sigma-joint", sigma->joint_rotation,
                  "P_0: stddev of the other joints' rotations [rad] (each capped at a quarter of "
                  "its limit range)")
      ->capture_default_str();
}

void AddAutoStartFlags(CLI::App* app, AutoStartOptions* start) {
  app->add_option("--start-headings", start->headings,
                  "--init auto: heading sectors searched (each 360/H degrees wide)")
      ->check(CLI::Range(1, 72))
      ->capture_default_str();
  app->add_option("--start-limb-rounds", start->limb_rounds,
                  "--init auto: rounds of the four limb searches per heading sector")
      ->check(CLI::Range(0, 8))
      ->capture_default_str();
  app->add_option("--start-passes", start->anneal_passes,
                  "--init auto: full-state annealing passes per heading sector")
      ->check(CLI::Range(0, 8))
      ->capture_default_str();
  app->add_option("--start-candidates", start->candidates,
                  "--init auto: candidates drawn per search (0: 2 N)")
      ->check(NonNegative())
      ->capture_default_str();
}

void AddJointMapFlag(CLI::App* app, std::filesystem::path* joint_map) {
  app->add_option("--joint-map", *joint_map,
                  "A rigged character as the skin whose bone names follow no known convention "
                  "(CMU, MakeHuman, Mixamo, H-Anim): a JSON file {\"l_hip\": \"<its bone>\", "
                  "...} naming its bones by H-Anim joint (README)");
}

void AddBodyFitFlags(CLI::App* app, BodyFitSettings* settings) {
  app->add_option("--skin", settings->skin,
                  "Body fit: the template's skin, procedural | cylinders | "
                  "makehuman[:proxy741|male1591|female1605] | a mesh or body file")
      ->capture_default_str();
  app->add_option("--fit-frames", settings->fit.frames, "Body fit: frames fitted on (spread over --fit-span)")
      ->check(CLI::Range(1, 32))
      ->capture_default_str();
  app->add_option("--fit-span", settings->span_s,
                  "Body fit: seconds from the first frame over which the fit frames are spread")
      ->check(Positive())
      ->capture_default_str();
  app->add_option("--fit-prior", settings->fit.prior_weight,
                  "Body fit: weight of the prior keeping proportions near the template's")
      ->check(NonNegative())
      ->capture_default_str();
  app->add_option("--fit-sweeps", settings->fit.sweeps,
                  "Body fit: sweeps over the proportions per step size")
      ->check(CLI::Range(1, 8))
      ->capture_default_str();
}

void AddRobustnessFlags(CLI::App* app, AnnealingOptions* annealing) {
  app->add_option("--velocity-noise", annealing->velocity_noise_gain,
                  "Adaptive proposals: the first layer's stddev of each DOF is max(P_0, G |last "
                  "step|) (capped at a quarter of its range); 0: P_0 only")
      ->capture_default_str();
  app->add_flag("--root-turns", annealing->turn_root,
                "The root's rotation steps as one rotation (no axis is lost near gimbal lock) "
                "instead of per Euler channel (the default, which tracked CMU boxing better; "
                "track/tracker.h)");
  app->add_flag("--limb-layers,!--no-limb-layers", annealing->limb_layers,
                "Hierarchical schedule: the limb layers move one limb each, in turn (left arm, right "
                "arm, left leg, right leg)");
  app->add_option("--limb-scale", annealing->limb_stddev_scale,
                  "With --limb-layers: factor on the first-layer stddev of each limb's first layer")
      ->capture_default_str();
  app->add_option("--torso-layers", annealing->torso_layers,
                  "Hierarchical schedule: layers of the root and torso stage (0: half the layers)")
      ->capture_default_str();
  app->add_option("--refine", annealing->refine.rounds,
                  "Rounds of local refinement (pattern search) of each estimate after the annealing "
                  "(0: none)")
      ->capture_default_str();
  app->add_option("--refine-step", annealing->refine.rotation_step,
                  "First refinement round's step of the rotations [rad]; translations step a quarter of it in m")
      ->capture_default_str();
  app->add_flag("--recovery,!--no-recovery", annealing->recovery.enabled,
                "Search the heading (and with --recovery-attempts > 0 suspect limbs) from the "
                "silhouettes when a part looks wrong (track/tracker.h); default on");
  app->add_option("--recovery-attempts", annealing->recovery.max_attempts,
                  "Limb searches per frame at most (0..4; 0: the heading only). Default 2, arms "
                  "only: on the CMU accuracy set they lowered the dance's error from 139 to 42 mm "
                  "and the kick's, golf's and bending's, and raised boxing's from 61 to 77 mm")
      ->capture_default_str();
  AddNamedEnumOption(app, "--leg-searches", &annealing->recovery.legs, LegSearchFromName,
                     LegSearchName,
                     "Which legs the limb searches (--recovery-attempts > 0) search: never (arms "
                     "only, the default: on the CMU walk 07_05 they put a right leg wrong), "
                     "suspect (a leg whose own pixels lie off the silhouettes), always (like the "
                     "arms)");
  app->add_option("--recovery-candidates", annealing->recovery.candidates,
                  "Candidates drawn per recovery search (0: 2 N)")
      ->capture_default_str();
  app->add_option("--recovery-min-gain", annealing->recovery.min_gain,
                  "A search's state replaces the estimate when its energy is lower by more than this")
      ->capture_default_str();
  app->add_option("--recovery-retry", annealing->recovery.retry_frames,
                  "Frames before a part whose search found nothing better is searched again")
      ->capture_default_str();
  app->add_flag("!--no-heading-search", annealing->recovery.heading,
                "Recovery does not search the heading (180, +-90 and +-45 degrees about the spine)");
  app->add_option("--part-threshold", annealing->recovery.diagnostics.off_threshold,
                  "A part is suspect when this share of its pixels lies on background in two views")
      ->capture_default_str();
  app->add_option("--unexplained-threshold", annealing->recovery.diagnostics.unexplained_threshold,
                  "Foreground share left unexplained (in two views) that triggers a search of every "
                  "limb")
      ->capture_default_str();
}

void AddLayoutFlags(CLI::App* app, TrackingLayoutOptions* layout) {
  app->add_flag("--spine,!--no-spine", layout->spine,
                fmt::format("Track the mid-spine (+3 DOF); default {}", layout->spine ? "on" : "off"));
  app->add_flag("--ankles", layout->ankles, "Track the ankles (+2 DOF each)");
  app->add_flag("--wrists", layout->wrists, "Track the wrists (+1 or 2 DOF each)");
  AddNamedEnumOption(app, "--joint-limits", &layout->limits, JointLimitSourceFromName,
                     JointLimitSourceName,
                     "Joint limits of the tracked joints: skeleton (the skeleton's own where it "
                     "has them, e.g. an ASF's, else anatomical defaults), widest (the wider of the "
                     "two), anatomical (the defaults alone); body/tracking_layout.h");
}

void AddVerbosityFlags(CLI::App* app, Verbosity* verbosity) {
  CLI::Option* quiet = app->add_flag(
      "--quiet,-q", verbosity->quiet,
      "No progress bar and no info lines: print only the summary line (warnings and errors "
      "still appear)");
  app->add_flag("--verbose,-v", verbosity->verbose, "Print debug log lines")->excludes(quiet);
}

void ApplyVerbosity(const Verbosity& verbosity) {
  spdlog::set_level(verbosity.quiet     ? spdlog::level::warn
                    : verbosity.verbose ? spdlog::level::debug
                                        : spdlog::level::info);
}

void CommandProgress::Update(int done, int total, const std::string& extra) {
  if (!bar_) {
    // Created on the first report, when the total is known; a first report of 0 done only
    // starts the clock, so the rate counts from the start of the work.
    bar_ = std::make_unique<ProgressBar>(label_, total, enabled_);
    if (done == 0) return;
  }
  bar_->Update(done, extra);
}

void CommandProgress::Finish() {
  if (bar_) bar_->Finish();
}

std::string CommandLine(const std::string& program, int argc, char** argv) {
  std::string line = program;
  for (int i = 1; i < argc; ++i) {
    const std::string argument = argv[i];
    if (!argument.empty() &&
        argument.find_first_of(" \t\"'\\$;&|<>*?()") == std::string::npos) {
      line += " " + argument;
      continue;
    }
    std::string quoted = "'";
    for (char c : argument) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
    line += " " + quoted + "'";
  }
  return line;
}

}  // namespace markerless
