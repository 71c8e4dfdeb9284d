// The demo pipeline (`markerless demo`): the whole pipeline on data the project generates itself.
//
// It builds the sample humanoid, a circular walk, the procedural and cylinder bodies, writes them
// as files other tools open (glTF bodies, BVH and ASF/AMC motion), reads them back to check the
// round trip and renders posed pictures; then synthesises a 4-camera capture of the walk (the
// procedural body as the actor), segments it with the background model, tracks it with the
// annealed particle filter twice (the procedural skin and the cylinder baseline, both over the
// humanoid skeleton), evaluates both against the ground truth and draws overlays. The report
// folder gets report.md (what to look at, the figures), summary.json and everything made.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

namespace markerless {

struct DemoOptions {
  std::filesystem::path out = "markerless_demo";  // report folder
  bool overwrite = false;                         // replace an existing report folder
  double seconds = 2.0;                           // length of the walk [s], in (0, 60]
  int picture_frames = 4;                         // frames rendered per body, 1..12
  std::string size = "320x240";                   // camera images of the synthetic capture (WxH)
  std::uint64_t seed = 1;                         // seed of the capture and the tracker
  int particles = 200;                            // tracker N
  int layers = 10;                                // tracker M
  int threads = 0;                                // 0: all cores

  // False (with the reason in *why) for values outside the ranges above or bad tracker settings.
  bool Check(std::string* why = nullptr) const;
};

// Progress: a step starting (total == 0: "[step/steps] label"), or progress within it (done of
// total items of `label`, with an optional detail such as the energy).
struct DemoProgress {
  int step = 0;
  int steps = 9;
  std::string label;
  int done = 0;
  int total = 0;
  std::string detail;
};

struct DemoSummary {
  std::filesystem::path out;            // the report folder
  int frames = 0, cameras = 0;          // of the synthetic capture
  double segmentation_f1 = 0;
  int tracked_frames = 0;
  double skin_mpjpe_mm = 0, cylinders_mpjpe_mm = 0;
  double skin_orientation_deg = 0, cylinders_orientation_deg = 0;
  double bvh_round_trip_mm = 0, amc_round_trip_mm = 0;  // largest joint error of the round trips
  double seconds = 0;                   // wall time
  std::filesystem::path contact_sheet;  // the overlay contact sheet, relative to out
  std::string ToString() const;         // two lines for the terminal
};

// Runs the demo into options.out (staged: the folder appears complete or not at all).
// InvalidInputError for bad options or an existing folder without overwrite.
DemoSummary RunDemoPipeline(const DemoOptions& options,
                            const std::function<void(const DemoProgress&)>& progress = {});

}  // namespace markerless
