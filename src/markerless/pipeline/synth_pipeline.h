// The synthesis pipeline (`markerless synth`, the experiment): a synthetic multi-view capture with
// ground truth (synth/capture_synthesizer.h). RunSynthPipeline loads the motion, body and rig and
// calls SynthesizeCapture.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "markerless/io/body_source.h"
#include "markerless/pipeline/option_values.h"
#include "markerless/synth/capture_synthesizer.h"

namespace markerless {

struct SynthPipelineOptions {
  // Motion sources: --motion M.bvh alone; --skeleton S.asf --motion M.amc; or no motion, then the
  // built-in walk (body/builtin_motion.h, walk_seconds at 120 Hz on a 1 m circle) on --skeleton
  // ("humanoid" by default, or an ASF with CMU joint names).
  std::string skeleton;                 // "humanoid", S.asf; empty: humanoid (no motion) / none
  std::filesystem::path motion;         // M.bvh or M.amc; empty: the built-in walk
  double walk_seconds = 4.0;            // length of the built-in walk [s]
  std::string body = "procedural";      // procedural | cylinders | makehuman[:PROXY] | FILE
  std::string rig = "ring:4";           // preset ("ring:K[:key=value,...]") or calibration file
  std::string rig_up = "y";             // world up of the rig: y or z
  std::string frames;                   // source frames (option_values.h): "N" | "A:B" (inclusive); empty: all
  std::string size = "640x480";         // WxH for preset rigs (a calibration file keeps its sizes)
  std::string calib_error;              // "ROT_DEG,TRANS_MM,FOCAL_FRACTION"; empty: none
  std::string offset;                   // "X,Y,Z" [m] added to the placed motion; empty: none
  // Placement for calibration-file rigs (presets look at the origin, where motions are): unless
  // --offset or --no-centre is given, the motion's root path is centred over the floor point
  // below the rig's gaze point (camera/rig.h RigGazePoint), so that the actor is in view.
  bool no_centre = false;
  BodySourceOptions source;             // --makehuman-dir, --bvh-scale
  std::filesystem::path out;            // the capture folder
  SynthOptions synth;                   // everything else (rate, seed, noise, overwrite, ...)
  std::string command_line;             // recorded in capture.json's provenance

  // False (with the reason in *why) for an empty out, a malformed size, rig-up, calibration
  // error or offset, or bad synthesis options (SynthOptions::Check).
  bool Check(std::string* why = nullptr) const;
};

// Loads the inputs, checks every option and writes the capture (SynthesizeCapture).
// InvalidInputError for bad options (Check), an existing out without synth.overwrite, a motion
// input that is not --motion M.bvh / --motion M.amc --skeleton S.asf, a frame range outside the
// motion; the readers' and SynthesizeCapture's errors otherwise.
SynthSummary RunSynthPipeline(const SynthPipelineOptions& options,
                              const std::function<void(int done, int total)>& progress = {});

}  // namespace markerless
