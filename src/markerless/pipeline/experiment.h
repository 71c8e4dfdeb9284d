// The experiment harness (`markerless experiment`): the paper's comparison, reproducible, run
// through the same pipelines as the commands. For each motion (by default the
// shared CMU walks 07_05, 16_24 and 16_25), it
//   1. builds the actor: the MakeHuman base mesh (13,380 vertices; not a tracker body's mesh)
//      bound to the motion's skeleton (the
//      subject's body dimensions are known, as in the paper and HumanEva);
//   2. synthesises a capture of the motion through a camera ring (synth_pipeline.h: procedural
//      room, sensor noise, gain flicker, floor shadows) and segments it (segment_pipeline.h), so
//      the tracker sees the masks a real user would get;
//   3. tracks it with each tracker body (by default the MakeHuman proxy741, and the cylinder
//      baseline over
//      the same skeleton), each schedule (flat and/or hierarchical annealing) and several seeds
//      (tracking_pipeline.h), and evaluates every run (eval_pipeline.h);
//   4. writes OUT/table.md (mean +- std over seeds of the joint error, root-aligned error,
//      orientation error, frames over 100 mm, frames per second), OUT/runs.csv (one row per run),
//      and an overlay contact sheet of the first motion tracked with the first body and seed.
// Every step is resumable: a finished capture (with its .settings file) or run (with its
// run.json) made with the same settings (rig, size, rate, N, M, resolution, ...) is reused, so an
// interrupted experiment continues where it stopped, and adding seeds, bodies or motions only
// runs the new steps. A finished step made with OTHER settings is an error unless overwrite,
// which redoes every step. Nothing already written is lost on failure.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "markerless/body/tracking_layout.h"
#include "markerless/track/energy.h"
#include "markerless/track/observation.h"
#include "markerless/track/tracker.h"

namespace markerless {

struct ExperimentMotion {
  std::string name;                // row label and folder name, e.g. "07_05"
  std::filesystem::path skeleton;  // S.asf of an AMC motion; empty for a BVH motion
  std::filesystem::path motion;    // M.amc or M.bvh
  std::string source_frames;       // frames of the source motion synthesised (option_values.h;
                                   // "": all), e.g. "1:" to skip a leading reference T-pose
};

// The three shared CMU walks under data_dir/cmu_asf_amc.
std::vector<ExperimentMotion> DefaultExperimentMotions(const std::filesystem::path& data_dir);
// The accuracy set (issue 12): the three walks and the varied motions of data_dir/cmu_varied —
// 05_02 dance, 10_05 kick, 13_17 boxing, 02_06 bend and pick up, 64_01 golf swing, and the BVH
// 13_29 jumping jacks from its second frame (its first is a reference T-pose, not motion).
std::vector<ExperimentMotion> AccuracySetMotions(const std::filesystem::path& data_dir);

struct ExperimentOptions {
  std::filesystem::path out;                // the experiment folder
  std::filesystem::path makehuman_dir;      // MakeHuman assets (for makehuman skins)
  std::vector<ExperimentMotion> motions;    // at least one
  // The rendered actor's body spec (built on each motion's skeleton): the MakeHuman base mesh,
  // never a tracker body's mesh (a result on renderings of the tracker's own mesh flatters it).
  std::string actor = "makehuman";  // the rendered actor's body spec (built on each
                                             // motion's skeleton)
  std::vector<std::string> bodies = {"makehuman:proxy741", "cylinders"};  // tracker body specs
  std::vector<std::string> schedules = {"hierarchical"};  // "flat" and/or "hierarchical"
  int seeds = 5;                            // seeds first_seed .. first_seed + seeds - 1
  std::uint64_t first_seed = 1;
  std::string frames;                       // capture frames to track (option_values.h; "": all)
  // Recovery experiment: "" or PART@FRAME (TrackingPipelineOptions::corrupt) for every run; each
  // run then reports its mean joint error over frames FRAME+25..FRAME+30 (recovered: < 50 mm).
  std::string corrupt;
  std::string rig = "ring:4";               // synth rig
  std::string size = "640x480";             // synth image size
  double frame_rate_hz = 60.0;              // capture rate
  std::uint64_t capture_seed = 1;           // seed of the synthetic captures
  std::string masks = "segment";            // segment (our segmentation) | truth (ground-truth masks)
  bool centre = true;                       // centre each motion's root path in the rig (synth
                                            // --centre: motions that wander stay in view)
  AnnealingOptions annealing;               // particles, layers, survival rate, temporal, threads
  TrackingLayoutOptions layout{.spine = true};  // of the tracker bodies (tracking_pipeline.h)
  InitialStddevOptions sigma;               // P_0 of the tracker
  EnergyOptions energy;
  ObservationOptions observation;           // tracking resolution
  bool overlay = true;                      // overlay contact sheet of the first run
  bool overwrite = false;                   // redo every step (default: reuse finished steps)
  std::string command_line;                 // recorded in table.md

  // False (with the reason in *why) for no out, motion or body, seeds < 1, an unknown schedule
  // or mask source, a motion whose files are missing or are not M.bvh / S.asf + M.amc, or bad
  // tracker settings.
  bool Check(std::string* why = nullptr) const;
};

// One (motion, body, schedule, seed) run.
struct ExperimentRun {
  std::string motion, body, schedule;
  std::uint64_t seed = 0;
  int frames = 0;
  double mpjpe_mm = 0, root_aligned_mm = 0, orientation_deg = 0, max_frame_mm = 0;
  int frames_over_100mm = 0;
  double fps = 0;                           // tracked frames per second of wall time
  std::int64_t evaluations = 0;             // likelihood evaluations
  // With ExperimentOptions::corrupt: mean joint error [mm] over frames FRAME+25..FRAME+30 (those
  // tracked; NaN without corruption or when none of them was tracked).
  double recovery_error_mm = std::numeric_limits<double>::quiet_NaN();
  std::string settings;                     // what the run depended on (resuming redoes a run
                                            // whose settings differ)
};

struct ExperimentSummary {
  std::vector<ExperimentRun> runs;
  std::string table;                        // the Markdown table (also in OUT/table.md)
  std::filesystem::path overlay_sheet;      // empty without overlay
};

// Runs the experiment (see the file comment). report receives one line per finished step (capture,
// segmentation, run). InvalidInputError for bad options (Check) and for a finished step made with
// other settings without overwrite; the steps' own errors otherwise.
ExperimentSummary RunExperimentPipeline(
    const ExperimentOptions& options,
    const std::function<void(const std::string& line)>& report = {});

// The Markdown table of runs: one row per (motion, body, schedule) with mean +- std over seeds,
// then one "all" row per (body, schedule) over every run.
std::string ExperimentTable(const std::vector<ExperimentRun>& runs);

}  // namespace markerless
