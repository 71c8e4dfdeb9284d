// `markerless experiment --out DIR`: flags onto ExperimentOptions (pipeline/experiment.h), the
// steps' report lines, the table.
#include <CLI/CLI.hpp>

#include <cstdio>

#include "markerless/exe/cli_options.h"
#include "markerless/exe/commands.h"
#include "markerless/pipeline/experiment.h"
#include "markerless/util/data_path.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/require.h"

namespace markerless {

namespace fs = std::filesystem;

namespace {

// The motions of --motion / --skeleton: each M.amc takes the next --skeleton (or the only one);
// the row label is the file stem. No --motion: the defaults.
std::vector<ExperimentMotion> ExperimentMotionsFromFlags(
    const std::vector<std::filesystem::path>& motions,
    const std::vector<std::filesystem::path>& skeletons,
    const std::vector<ExperimentMotion>& defaults) {
  if (motions.empty()) return defaults;
  std::size_t amc = 0;
  for (const std::filesystem::path& motion : motions) amc += LowerExtension(motion) == ".amc";
  MARKERLESS_REQUIRE(skeletons.size() == amc || (skeletons.size() == 1 && amc >= 1),
                   "experiment: {} --skeleton files for {} AMC motions: give one for all, or one "
                   "per AMC motion in order",
                   skeletons.size(), amc);
  std::vector<ExperimentMotion> result;
  std::size_t next = 0;
  for (const std::filesystem::path& motion : motions) {
    ExperimentMotion m{motion.stem().string(), {}, motion, {}};
    if (LowerExtension(motion) == ".amc")
      m.skeleton = skeletons.size() == 1 ? skeletons[0] : skeletons[next++];
    result.push_back(std::move(m));
  }
  return result;
}

}  // namespace

int RunExperiment(int argc, char** argv) {
  CLI::App app(
      "The paper's experiment: synthetic captures of CMU walks (actor = the MakeHuman skin bound\n"
      "to the subject's skeleton), segmented, tracked with the skin and with cylinders over the\n"
      "same skeleton, several seeds, evaluated; writes OUT/table.md and OUT/runs.csv. Finished\n"
      "steps are reused, so an interrupted run continues; a finished step made with other settings\n"
      "is an error unless --overwrite, which redoes everything.\n"
      "--actor is the body rendered into the captures, --body the tracker bodies (repeat it or\n"
      "separate with commas).",
      "markerless experiment");
  ExperimentOptions options;
  const std::optional<fs::path> data = SharedDataDir();
  std::vector<std::filesystem::path> motion_files;
  std::vector<std::filesystem::path> skeleton_files;
  AddOutFlag(&app, &options.out, "Experiment folder");
  app.add_option("--motion", motion_files,
                 "Motions: M.bvh, or M.amc with --skeleton S.asf (repeat, or separate with "
                 "commas; the row label is the file name without extension; default: the shared "
                 "CMU walks 07_05, 16_24, 16_25)")
      ->delimiter(',');
  std::string preset = "walks";
  app.add_option("--preset", preset,
                 "Motions when no --motion is given: walks (the shared CMU walks 07_05, 16_24, "
                 "16_25) or accuracy (the walks and cmu_varied: 05_02 dance, 10_05 kick, 13_17 "
                 "boxing, 02_06 bend and pick up, 64_01 golf swing, 13_29 jumping jacks from its "
                 "second frame)")
      ->check(CLI::IsMember({"walks", "accuracy"}))
      ->capture_default_str();
  app.add_flag("!--no-centre", options.centre,
               "Place each motion as recorded (default: its root path centred in the rig, so that "
               "motions that wander stay in view)");
  app.add_option("--skeleton", skeleton_files,
                 "S.asf of the --motion M.amc files: one for all, or one per AMC motion in order")
      ->delimiter(',');
  app.add_option("--body", options.bodies,
                 "Tracker bodies, each built on the motion's skeleton: procedural | cylinders | "
                 "makehuman[:PROXY] | a mesh file (repeat, or separate with commas)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--actor", options.actor,
                 "The body rendered into the synthetic captures (same kinds as --body)")
      ->capture_default_str();
  app.add_option("--schedules", options.schedules, "flat and/or hierarchical (comma-separated)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--seeds", options.seeds, "Seeds per configuration")->capture_default_str();
  app.add_option("--first-seed", options.first_seed, "First seed")->capture_default_str();
  AddFramesFlag(&app, &options.frames, "Capture frames to track");
  app.add_option("--corrupt", options.corrupt,
                 "Recovery experiment: PART@FRAME (heading, left_arm, right_arm, left_leg, "
                 "right_leg), the state put wrong before FRAME in every run; the table counts the "
                 "runs back under 50 mm 25-30 frames later");
  app.add_option("--rig", options.rig, "Synth rig")->capture_default_str();
  AddSizeFlag(&app, &options.size, "Image size of the synthetic captures:");
  app.add_option("--rate", options.frame_rate_hz, "Capture rate [Hz]")->capture_default_str();
  app.add_option("--masks", options.masks, "segment | truth")->capture_default_str();
  app.add_option("--particles", options.annealing.particles, "N")->capture_default_str();
  app.add_option("--layers", options.annealing.layers, "M")->capture_default_str();
  app.add_option("--survival-rate", options.annealing.survival_rate, "alpha_m")
      ->capture_default_str();
  std::string temporal = TemporalModelName(options.annealing.temporal);
  AddTrackerModelFlags(&app, &temporal, &options.sigma);
  AddRobustnessFlags(&app, &options.annealing);
  AddLayoutFlags(&app, &options.layout);
  app.add_option("--resolution", options.observation.tracking_size,
                 "Tracking resolution (longer side) [px]")
      ->capture_default_str();
  app.add_option("--contour-weight", options.energy.contour_weight, "alpha of the contour term")
      ->capture_default_str();
  AddThreadsFlag(&app, &options.annealing.threads);
  app.add_option("--makehuman-dir", options.makehuman_dir, "MakeHuman assets");
  bool no_overlay = false;
  app.add_flag("--no-overlay", no_overlay, "Skip the overlay contact sheet");
  AddOverwriteFlag(&app, &options.overwrite, "every step (redo them all)");
  Verbosity verbosity;
  AddVerbosityFlags(&app, &verbosity);
  app.footer(
      "Example (the committed docs/results table; experiments/paper_comparison.sh):\n"
      "  markerless experiment --out paper_experiment --seeds 5");
  MARKERLESS_PARSE_FLAGS(app, argc, argv);
  ApplyVerbosity(verbosity);
  options.overlay = !no_overlay;
  options.annealing.temporal = TemporalModelFromName(temporal);
  options.command_line = CommandLine("markerless experiment", argc, argv);
  if (options.makehuman_dir.empty() && data) options.makehuman_dir = *data / "makehuman";
  if (motion_files.empty()) {
    MARKERLESS_REQUIRE(skeleton_files.empty(), "experiment: --skeleton needs --motion M.amc");
    MARKERLESS_REQUIRE(data.has_value(),
                     "experiment: the shared data folder {} is missing; give --motion M.amc "
                     "--skeleton S.asf",
                     SharedDataDirSetting().string());
    options.motions = preset == "accuracy" ? AccuracySetMotions(*data) : DefaultExperimentMotions(*data);
  } else {
    MARKERLESS_REQUIRE(preset == "walks", "experiment: --preset {} names its own motions; give "
                     "either --preset or --motion", preset);
  }
  options.motions = ExperimentMotionsFromFlags(motion_files, skeleton_files, options.motions);
  const ExperimentSummary result = RunExperimentPipeline(options, [&](const std::string& line) {
    if (!verbosity.quiet) std::printf("%s\n", line.c_str());
  });
  if (!verbosity.quiet) std::printf("%s\n", result.table.c_str());
  std::printf("experiment: %zu runs; wrote %s\n", result.runs.size(),
              (options.out / "table.md").string().c_str());
  return 0;
}

}  // namespace markerless
