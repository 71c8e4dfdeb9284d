// The tracking pipeline (`markerless track`, the demo and the experiment run it): the annealed
// particle filter (track/tracker.h) over every chosen frame of a capture, written as a
// tracking-result folder (io/tracking_result.h). exe/track_command.cc maps flags onto
// TrackingPipelineOptions and calls RunTrackingPipeline.
//
// Per frame: each camera's mask (pipeline/mask_source.h: from the capture's masks/, segmented on the fly from its
// background frames, or the ground-truth masks) is prepared once at the tracking resolution
// (track/observation.h); a view whose mask is empty is skipped with a warning naming camera and
// frame; the filter tracks the frame; only the frame's estimate, its 15 joints and its log row are
// kept (memory is flat over any sequence length).
//
// Body: a body file (.glb/.gltf, io/body_file.h), or a built-in skin (procedural, cylinders,
// makehuman[:PROXY], io/body_source.h) built on the capture's ground-truth skeleton: that of
// ground_truth/body.glb when the capture has one (synth writes it), else that of the
// ground-truth motion BVH; --skeleton SPEC overrides both. `auto`: the subject's body fitted to
// the silhouettes of the first tracked frames (pipeline/body_fit_pipeline.h: the template
// skeleton --skeleton, default the built-in humanoid, with the skin body_fit.skin); with init
// auto the fit's pose of the first frame starts the tracking (the fit searched it already).
// "" (the default): procedural on --skeleton when one is given, else on the ground-truth
// skeleton when the capture has one and ground truth is read, else auto.
//
// Initial state of the first tracked frame (pipeline/initial_state.h):
//   truth     the state fitted to the capture's ground-truth joints of that frame: the layout's
//             base state rigidly aligned to them (Kabsch over the 15 joints: root rotation and
//             translation), then FitStateToPositions; a mean joint error above
//             init_max_error_m means the body's skeleton does not match the ground truth
//             (InvalidInputError);
//   auto      AnnealedParticleFilter::InitialiseAuto: any pose and heading searched from the
//             first frame's silhouettes alone (AutoStartOptions);
//   standing  AnnealedParticleFilter::InitialiseStanding (the standing pose placed and turned
//             by the silhouettes);
//   FILE      a state file: state.csv format (first row) or JSON {"<dof name>": value, ...}
//             (DOFs not named keep the layout's base values);
//   ""        truth when the capture has ground-truth joints, else auto.
//
// Determinism: with the same seed, state.csv, joints.json/.csv, motion.bvh/.asf/.amc and body.glb
// are byte-identical for any --threads; log.csv (wall-clock seconds) and result.json (thread
// count, command line) record the run and differ.
//
// Output: RESULT (staged in RESULT.partial, renamed at the end). When tracking fails part-way
// (an exception after at least one frame was tracked), the frames tracked so far are written
// with result.json "complete": false, the folder is committed, and the exception is rethrown.
// `markerless track` turns SIGINT / SIGTERM into such a failure after the frame being tracked.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <utility>

#include "markerless/body/body_model.h"
#include "markerless/body/tracking_layout.h"
#include "markerless/pipeline/body_fit_pipeline.h"
#include "markerless/io/capture.h"
#include "markerless/segment/capture_segmenter.h"
#include "markerless/track/energy.h"
#include "markerless/track/observation.h"
#include "markerless/track/state_corruption.h"
#include "markerless/track/tracker.h"

namespace markerless {

struct TrackingPipelineOptions {
  std::filesystem::path capture;      // the capture folder
  std::filesystem::path out;          // the result folder
  bool overwrite = false;             // replace an existing result folder
  std::string body;                   // "" | auto | body file | procedural | cylinders | makehuman[:PROXY]
  std::string skeleton;               // skeleton spec for a built-in skin ("" = the capture's)
                                      // or auto's template ("" = humanoid)
  BodyFitSettings body_fit;           // body auto: skin, fit frames and search
  std::filesystem::path makehuman_dir;  // MakeHuman assets ("" = <shared data>/makehuman)
  std::filesystem::path joint_map;    // a rigged mesh skin's joint map (io/joint_map_file.h)
  // Tracking layout of a built-in body: the 25 DOF plus the mid-spine (28; on the CMU boxing take
  // the rigid torso could not follow the shoulders' twist: 130 -> 74 mm over its first 2 s, and
  // the walk 16_24 is unchanged, README).
  TrackingLayoutOptions layout{.spine = true};
  std::string masks = "auto";         // auto | capture | segment | truth
  std::string init;                   // "" (truth if known, else auto) | truth | auto | standing | FILE
  AutoStartOptions auto_start;        // init auto: the first pose search
  double init_max_error_m = 0.030;    // init truth: largest accepted mean joint error [m]
  std::string frames;                 // capture frames (pipeline/option_values.h): "" all | "N" | "A:B" (inclusive)
  AnnealingOptions annealing;         // particles, layers, survival rate, temporal, seed, threads
  InitialStddevOptions sigma;         // P_0 when annealing.initial_stddev is empty
  EnergyOptions energy;               // contour weight
  ObservationOptions observation;     // tracking resolution
  CaptureSegmenterOptions segmenter;  // for masks segmented on the fly (threads = annealing's)
  int log_every = 0;                  // log an info line every this many frames (0: never)
  // Recovery experiments (track/state_corruption.h): "" (none) or PART@FRAME, e.g. heading@60 —
  // before that capture frame is tracked, the filter is re-initialised at the previous estimate
  // put wrong by PART (heading, left_arm, right_arm, left_leg, right_leg); FRAME must be tracked
  // and not the first tracked frame.
  std::string corrupt;
  // Track as on a capture without any truth (`--no-ground-truth`): nothing under ground_truth/
  // is read (no joint errors in the log or summary), and what would need it is refused before
  // anything is written: init truth, masks truth, a built-in skin without `skeleton` (it would
  // be built on the ground-truth skeleton), a body file inside the capture's ground_truth/.
  bool no_ground_truth = false;
  std::string command_line;           // recorded in result.json's provenance

  // False (with the reason in *why) for an empty capture or out, bad tracker settings, a
  // negative log_every or a non-positive init_max_error_m.
  bool Check(std::string* why = nullptr) const;
};

// Reported after every tracked frame.
struct TrackingProgress {
  int done = 0;       // frames tracked
  int total = 0;      // frames to track
  int frame = 0;      // capture index of the frame just tracked
  double energy = 0;  // its estimate's energy
  bool lost = false;
};

struct TrackingPipelineSummary {
  std::filesystem::path result_dir;
  std::string masks;                  // where the masks came from: capture | segment | truth
  std::string init;                   // truth | auto | standing | file
  std::string body;                   // body description (file or spec + skeleton source)
  std::optional<BodyFitReport> body_fit;  // body auto: what the fit found
  std::string body_fit_table;         // body auto: DescribeBodyFit
  double init_error_m = 0;            // init truth: mean joint error of the fitted state [m]
  double init_energy = 0;             // init auto: energy of the pose found
  double init_seconds = 0;            // init auto: its search's wall time
  int init_evaluations = 0;           // init auto: its likelihood evaluations
  int first_frame = 0;
  int frames = 0;                     // tracked
  int lost_frames = 0;
  int empty_views = 0;                // (view, frame) pairs skipped for an empty mask
  double mean_energy = 0;
  double seconds = 0;                 // tracking wall time (without setup and writing)
  std::int64_t evaluations = 0;       // likelihood evaluations
  std::optional<double> mean_joint_error_m;  // vs ground-truth joints, when the capture has them
  std::optional<double> max_joint_error_m;   // worst frame's mean joint error
  std::string ToString() const;       // one line for the terminal
};

// PART@FRAME of TrackingPipelineOptions::corrupt; InvalidInputError naming the spec otherwise.
std::pair<StateCorruption, int> ParseCorruption(const std::string& spec);

// The body spec the options mean for this capture: options.body, or for "" procedural / auto
// (see the file comment).
std::string ResolvedBodySpec(const TrackingPipelineOptions& options, const Capture& capture);

// The body the tracker uses (see the file comment; not `auto`, which RunTrackingPipeline fits)
// and a description of where it came from.
BodyModel LoadTrackingBody(const TrackingPipelineOptions& options, const Capture& capture,
                           std::string* description);

// Tracks and writes the result folder (see the file comment). InvalidInputError (before anything
// is written) for bad options (Check), an existing --out without overwrite, a capture with
// neither masks nor background frames (masks auto / segment), --frames out of range, a body
// whose skeleton cannot be matched to the ground truth, an initial state outside the joint
// limits. progress is called after every frame on the calling thread; an exception it throws
// stops tracking like any other failure (partial output, rethrown).
TrackingPipelineSummary RunTrackingPipeline(
    const TrackingPipelineOptions& options,
    const std::function<void(const TrackingProgress&)>& progress = {});

}  // namespace markerless
