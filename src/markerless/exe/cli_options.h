// The flags every command shares, defined once so that a flag means the same in every command
// (README "The markerless tool", "One grammar"):
//
//   --out PATH      what the command writes (a folder, a file or a file prefix)
//   --overwrite     replace an existing output; without it an existing output is an error. Every
//                   output appears complete or not at all (staged folders, atomic files)
//   --frames SPEC   N (the first N frames), A:B (0-based, BOTH ends included), A: or :B
//                   (pipeline/option_values.h ParseFrameRange)
//   --body SPEC     a body: a body file (.glb/.gltf from `markerless body`), a built-in skin
//                   (procedural | cylinders | makehuman[:PROXY]) or a mesh file, built on the
//                   skeleton the command has
//   --motion FILE   a .bvh, or an .amc with --skeleton FILE.asf (pipeline/motion_input.h)
//   --size WxH      image size in pixels
//   --threads N     worker threads (0: all cores); the output is identical for any N
//   --seed S        the seed of every random draw
//   --quiet / -q    no progress bar, no info lines: only the summary line (and warnings, errors)
//   --verbose / -v  debug-level log lines
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "markerless/util/progress.h"

namespace CLI {
class App;
class Validator;
}  // namespace CLI

namespace markerless {

struct InitialStddevOptions;

// The help text of the frame-range rule, for --frames and similar flags.
inline constexpr const char* kFrameRangeHelp =
    "N (the first N frames), A:B (0-based, both ends included), A: (A to the last) or :B";

// Flag checks for numbers of any type whose messages read well ("--threshold: -1 is not > 0";
// CLI11's PositiveNumber prints the whole double range, 1.8e308 written out). NaN is refused.
CLI::Validator Positive();     // > 0
CLI::Validator NonNegative();  // >= 0

void AddOutFlag(CLI::App* app, std::filesystem::path* out, const std::string& what,
                bool required = true);
void AddOverwriteFlag(CLI::App* app, bool* overwrite, const std::string& what);
void AddFramesFlag(CLI::App* app, std::string* frames, const std::string& what);
void AddBodyFlag(CLI::App* app, std::string* body, const std::string& what);
void AddThreadsFlag(CLI::App* app, int* threads);
void AddSeedFlag(CLI::App* app, std::uint64_t* seed);
void AddSizeFlag(CLI::App* app, std::string* size, const std::string& what);
// --motion FILE and --skeleton FILE; skeleton_help says what --skeleton means besides the ASF of
// an AMC motion.
void AddMotionFlags(CLI::App* app, std::filesystem::path* motion, std::string* skeleton,
                    const std::string& motion_help, const std::string& skeleton_help);

// The tracker-model flags `track` and `experiment` share: --temporal into *temporal (a
// TemporalModelName; its value on entry is the default shown) and --sigma-translation,
// --sigma-root, --sigma-joint into *sigma. Convert with TemporalModelFromName after parsing.
void AddTrackerModelFlags(CLI::App* app, std::string* temporal, InitialStddevOptions* sigma);

// The robustness flags `track` and `experiment` share (track/tracker.h): --velocity-noise G,
// --recovery, --recovery-attempts K, --recovery-candidates K, --no-heading-search, into
// *annealing.
struct AnnealingOptions;
struct AutoStartOptions;
void AddRobustnessFlags(CLI::App* app, AnnealingOptions* annealing);
// --start-headings, --start-limb-rounds, --start-passes, --start-candidates (--init auto).
void AddAutoStartFlags(CLI::App* app, AutoStartOptions* start);

// --joint-map FILE: the joint map of a rigged character used as a skin (io/joint_map_file.h).
void AddJointMapFlag(CLI::App* app, std::filesystem::path* joint_map);

// The body-fit flags `fit-body` and `track --body auto` share (pipeline/body_fit_pipeline.h):
// --skin SPEC, --fit-frames K, --fit-span S, --fit-sweeps K into *settings (the template
// skeleton is --skeleton, added by each command).
struct BodyFitSettings;
void AddBodyFitFlags(CLI::App* app, BodyFitSettings* settings);

// The tracking-layout flags of a body built for tracking (`body`, `track`, `experiment`):
// --spine / --no-spine, --ankles, --wrists into *layout (its values on entry are the defaults).
struct TrackingLayoutOptions;
void AddLayoutFlags(CLI::App* app, TrackingLayoutOptions* layout);

// --quiet / --verbose.
struct Verbosity {
  bool quiet = false;    // no progress bar or info lines; only the summary line
  bool verbose = false;  // debug log lines
};
void AddVerbosityFlags(CLI::App* app, Verbosity* verbosity);
// Sets the log level: warn when quiet, debug when verbose, else info.
void ApplyVerbosity(const Verbosity& verbosity);

// A progress bar that appears on the first report (when the total is known) unless quiet.
class CommandProgress {
 public:
  CommandProgress(std::string label, const Verbosity& verbosity)
      : label_(std::move(label)), enabled_(!verbosity.quiet) {}
  void Update(int done, int total, const std::string& extra = "");
  void Finish();

 private:
  std::string label_;
  bool enabled_;
  std::unique_ptr<ProgressBar> bar_;
};

// "markerless <name> arg..." with arguments quoted for a POSIX shell where needed (recorded in
// provenance).
std::string CommandLine(const std::string& program, int argc, char** argv);

}  // namespace markerless
