// `markerless track CAPTURE --body BODY --out RESULT`: flags onto TrackingPipelineOptions
// (pipeline/tracking_pipeline.h), a progress bar, the summary line.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <atomic>
#include <csignal>
#include <cstdio>

#include "markerless/exe/cli_options.h"
#include "markerless/exe/commands.h"
#include "markerless/pipeline/tracking_pipeline.h"
#include "markerless/util/error.h"

namespace markerless {

namespace {

// The signal (SIGINT, SIGTERM) that asked `markerless track` to stop, or 0. A lock-free atomic
// store is all the handler does (async-signal-safe).
std::atomic<int> stop_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);
extern "C" void RequestTrackStop(int signal) { stop_signal.store(signal); }

// Installs RequestTrackStop for SIGINT and SIGTERM while alive; restores the previous handlers.
class StopOnSignal {
 public:
  StopOnSignal()
      : previous_int_(std::signal(SIGINT, RequestTrackStop)),
        previous_term_(std::signal(SIGTERM, RequestTrackStop)) {
    stop_signal.store(0);
  }
  ~StopOnSignal() {
    std::signal(SIGINT, previous_int_);
    std::signal(SIGTERM, previous_term_);
  }
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;

 private:
  void (*previous_int_)(int);
  void (*previous_term_)(int);
};

}  // namespace

int RunTrack(int argc, char** argv) {
  CLI::App app(
      "Track the body pose of every frame of a capture from its multi-view silhouettes with the\n"
      "annealed particle filter (Deutscher & Reid): per frame, M layers of N particles weighted\n"
      "by exp(-lambda E), E = silhouette mismatch + alpha * contour distance, averaged over the\n"
      "views. Writes RESULT/: result.json, body.glb, state.csv, joints.json/.csv (15 HumanEva\n"
      "joints, metres), motion.bvh, motion.asf/.amc and log.csv (energy, ESS and lambda per\n"
      "layer, time per frame). The same --seed gives identical results for any --threads.",
      "markerless track");
  TrackingPipelineOptions options;
  AnnealingOptions& annealing = options.annealing;
  app.add_option("capture", options.capture, "Capture folder (docs/CAPTURE_FORMAT.md)")->required();
  AddOutFlag(&app, &options.out, "Result folder");
  AddOverwriteFlag(&app, &options.overwrite, "the result folder");
  AddBodyFlag(&app, &options.body,
              "Tracker body; a built-in skin is built on the capture's ground-truth skeleton "
              "(ground_truth/body.glb, else the ground-truth motion) or on --skeleton; auto: "
              "the subject's proportions fitted to the first frames' silhouettes (--skeleton "
              "the template, default humanoid; --skin its skin). Default: procedural on "
              "--skeleton, else on the ground-truth skeleton when the capture has one, else "
              "auto");
  app.add_option("--skeleton", options.skeleton,
                 "Skeleton for a built-in skin instead of the capture's, or the template of "
                 "--body auto: humanoid | S.asf | M.bvh");
  AddBodyFitFlags(&app, &options.body_fit);
  AddJointMapFlag(&app, &options.joint_map);
  app.add_option("--makehuman-dir", options.makehuman_dir,
                 "MakeHuman assets for --body makehuman (default: <shared data>/makehuman)");
  app.add_option("--masks", options.masks,
                 "Silhouettes: auto (the capture's masks, else segmented from its background "
                 "frames), capture, segment, truth (ground-truth masks, for experiments)")
      ->check(CLI::IsMember({"auto", "capture", "segment", "truth"}))
      ->capture_default_str();
  app.add_option("--init", options.init,
                 "Initial pose: truth (fit to the ground-truth joints of the first frame), auto "
                 "(any pose and heading searched from the first frame's silhouettes), standing "
                 "(the standing pose placed and turned by the silhouettes), or a pose file "
                 "(state.csv format or JSON {\"dof\": value}); default truth when the capture "
                 "has ground-truth joints, else auto");
  AddFramesFlag(&app, &options.frames, "Capture frames to track");
  app.add_flag("--no-ground-truth", options.no_ground_truth,
               "Read nothing of the capture's ground truth, as on a real capture (refuses --init "
               "truth, --masks truth, and a built-in skin without --skeleton)");
  app.add_option("--particles,-n", annealing.particles, "Particles per layer N")
      ->check(Positive())
      ->capture_default_str();
  app.add_option("--layers,-m", annealing.layers, "Annealing layers M")
      ->check(Positive())
      ->capture_default_str();
  app.add_option("--survival-rate", annealing.survival_rate,
                 "Survival rate alpha of every layer (ESS = alpha N), in (0, 1]")
      ->capture_default_str();
  std::string temporal = TemporalModelName(annealing.temporal);
  AddTrackerModelFlags(&app, &temporal, &options.sigma);
  AddRobustnessFlags(&app, &annealing);
  AddAutoStartFlags(&app, &options.auto_start);
  AddLayoutFlags(&app, &options.layout);
  std::string schedule = annealing.hierarchical ? "hierarchical" : "flat";
  app.add_option("--schedule", schedule,
                 "Annealing schedule: hierarchical (partitioned: root and torso in the first half "
                 "of the layers, then the limbs) or flat (every DOF in every layer); the same "
                 "evaluations")
      ->check(CLI::IsMember({"hierarchical", "flat"}))
      ->capture_default_str();
  app.add_option("--contour-weight", options.energy.contour_weight, "Weight alpha of the contour term")
      ->capture_default_str();
  app.add_option("--resolution", options.observation.tracking_size,
                 "Tracking resolution: longer image side [px] each camera is downsampled to "
                 "(integer factor)")
      ->check(Positive())
      ->capture_default_str();
  AddSeedFlag(&app, &annealing.seed);
  AddThreadsFlag(&app, &annealing.threads);
  app.add_option("--corrupt", options.corrupt,
                 "Recovery experiments: PART@FRAME (heading, left_arm, right_arm, left_leg, "
                 "right_leg): before FRAME the state is put wrong (track/state_corruption.h)");
  app.add_option("--log-every", options.log_every,
                 "Log energy (and joint error vs ground truth) every K frames; 0: never")
      ->check(NonNegative())
      ->capture_default_str();
  Verbosity verbosity;
  AddVerbosityFlags(&app, &verbosity);
  app.footer(
      "Examples:\n"
      "  markerless track walk_capture --body procedural --out walk_result\n"
      "  markerless track walk_capture --body makehuman:proxy741 --particles 200 --layers 10 \\\n"
      "      --resolution 160 --frames 0:299 --seed 3 --out walk_mh --overwrite\n"
      "  markerless track real_capture --body subject.glb --init auto --out real_result\n"
      "  markerless track real_capture --body auto --skin makehuman:proxy741 --out real_result");
  MARKERLESS_PARSE_FLAGS(app, argc, argv);
  ApplyVerbosity(verbosity);
  annealing.temporal = TemporalModelFromName(temporal);
  annealing.hierarchical = schedule == "hierarchical";
  options.command_line = CommandLine("markerless track", argc, argv);

  // Ctrl-C (or SIGTERM) stops after the frame being tracked; the frames tracked so far are
  // written (result.json "complete": false) and the command fails naming the signal.
  const StopOnSignal stop_on_signal;
  CommandProgress bar("track", verbosity);
  const TrackingPipelineSummary result = RunTrackingPipeline(options, [&](const TrackingProgress& p) {
    bar.Update(p.done, p.total, fmt::format("frame {} E={:.4f}{}", p.frame, p.energy, p.lost ? " LOST" : ""));
    if (const int signal = stop_signal.load())
      MARKERLESS_THROW(Error, "interrupted by signal {} after frame {} ({} of {} frames tracked)",
                       signal, p.frame, p.done, p.total);
  });
  bar.Finish();
  if (result.body_fit && verbosity.quiet) std::printf("%s\n", result.body_fit_table.c_str());
  std::printf("%s\n", result.ToString().c_str());
  return 0;
}

}  // namespace markerless
