// `markerless synth`: a synthetic multi-view capture with ground truth (synth/capture_synthesizer.h).
// RunSynth (synth_command.cc) maps flags onto SynthCommandOptions; RunSynthImpl loads the motion,
// body and rig and calls SynthesizeCapture, and is what tests call.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "markerless/io/body_source.h"
#include "markerless/synth/capture_synthesizer.h"

namespace markerless {

struct SynthCommandOptions {
  // Motion sources: --motion M.bvh alone; --skeleton S.asf --motion M.amc; or no motion, then the
  // built-in walk (body/builtin_motion.h, walk_seconds at 120 Hz on a 1 m circle) on --skeleton
  // ("humanoid" by default, or an ASF with CMU joint names).
  std::string skeleton;                 // "humanoid", S.asf; empty: humanoid (no motion) / none
  std::filesystem::path motion;         // M.bvh or M.amc; empty: the built-in walk
  double walk_seconds = 4.0;            // length of the built-in walk [s]
  std::string body = "procedural";      // procedural | cylinders | makehuman[:PROXY] | FILE
  std::string rig = "ring:4";           // preset ("ring:K[:key=value,...]") or calibration file
  std::string rig_up = "y";             // world up of the rig: y or z
  std::string frames;                   // source frames "A:B" (0-based, B excluded); empty: all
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
};

// "640x480" -> (640, 480); InvalidInputError for anything else (sizes 1..16384).
std::pair<int, int> ParseImageSize(const std::string& text);
// "a,b,c" -> three finite numbers; `what` names the flag in the error.
std::array<double, 3> ParseTriple(const std::string& text, const std::string& what);
// "y" -> +Y, "z" -> +Z; InvalidInputError otherwise.
Eigen::Vector3d ParseWorldUp(const std::string& text);

// Loads the inputs, checks every option and writes the capture (SynthesizeCapture).
SynthSummary RunSynthImpl(const SynthCommandOptions& options,
                          const std::function<void(int done, int total)>& progress = {});

}  // namespace markerless
