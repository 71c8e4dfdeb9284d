// `markerless view RESULT`: one self-contained HTML page to look at a tracking result in 3D —
// the animated body (the glTF export of io/result_exports.h), the ground truth when the capture
// has it (blue dots), the cameras' frusta, a timeline with play/pause and frame stepping (also
// the arrow keys and space), and the per-frame mean joint error when known. three.js (npm) and
// the page's script (src/markerless/viewer/viewer.js) are bundled at build time and embedded in
// the page with the data, so it opens from disk without network. Positions are turned to the
// page's +Y up as in the glTF export.
//
// The capture (for cameras, truth and errors) is --capture, else the result's own when it can
// still be opened; without one the page shows the body alone (a warning says so).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace markerless {

struct ViewPipelineOptions {
  std::filesystem::path result;   // the tracking result folder
  std::filesystem::path capture;  // "" = the result's capture, when it opens
  std::filesystem::path out;      // "" = RESULT/view.html; must end in .html
  bool overwrite = false;         // replace an existing page
};

struct ViewPipelineSummary {
  std::filesystem::path out;
  int frames = 0;
  int cameras = 0;                // frusta drawn
  bool truth = false;             // ground-truth joints shown
  std::uintmax_t bytes = 0;       // size of the page
  std::vector<std::string> warnings;
  std::string ToString() const;
};

ViewPipelineSummary RunViewPipeline(const ViewPipelineOptions& options);

// The bundled script (generated from src/markerless/viewer/ at build time).
extern const char kViewerBundle[];

}  // namespace markerless
