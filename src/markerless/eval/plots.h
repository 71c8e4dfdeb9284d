// Line plots as PNG files, drawn by gnuplot (an external program: Debian package gnuplot-nox, see
// scripts/install_dependencies.sh), and the error-against-frame plots of `markerless eval` (like
// Figure 5 of the paper: joint-position error and body-orientation error per frame).
//
// Each plot is written through a data file and a script file in a fresh temporary folder; gnuplot
// renders into that folder, the PNG is decoded and its size checked, then copied to its path
// atomically (util/file_util.h), so a failure never leaves a partial or stale PNG. Errors:
// IoError when gnuplot is missing, exits non-zero (its last output lines are in the message) or
// writes no decodable PNG of the requested size; InvalidInputError for bad plot data or options.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "markerless/eval/evaluation.h"

namespace markerless {

struct PlotSeries {
  std::string title;      // legend entry
  std::vector<double> y;  // one value per LinePlot::x; NaN = no value (a gap)
};

struct LinePlot {
  std::string title;     // above the plot ("" for none)
  std::string x_label;   // e.g. "frame"
  std::string y_label;   // e.g. "error [mm]"
  std::vector<double> x;            // increasing, finite
  std::vector<PlotSeries> series;   // at least one
  std::optional<double> reference_y;  // a dashed horizontal line (e.g. the 100 mm threshold)
  std::string reference_title;        // its legend entry
  bool y_from_zero = true;            // y axis from 0 to 1.05 max(values, reference_y, y_min_top)
  double y_min_top = 0;               // with y_from_zero: the axis reaches at least this (so
                                      // noise-level values are not blown up to full height)
  bool integer_x = false;             // x are integers (frames): unit tics on short ranges
};

struct PlotOptions {
  int width = 960;                 // PNG width [px], >= 64
  int height = 480;                // PNG height [px], >= 64
  std::string gnuplot = "gnuplot"; // the program: a name looked up on PATH, or a path
  // "auto": pngcairo when this gnuplot has it, else png (libgd); or "pngcairo" / "png".
  std::string terminal = "auto";
  bool Check(std::string* why = nullptr) const;
};

// The full path of options.gnuplot (PATH lookup for a bare name); IoError saying how to install
// gnuplot when it is not found or not executable.
std::filesystem::path FindGnuplot(const PlotOptions& options = {});

// Renders `plot` into the PNG `png` (options.width x options.height). See the file comment.
void WriteLinePlotPng(const std::filesystem::path& png, const LinePlot& plot,
                      const PlotOptions& options = {});

// error_position.png: mpjpe(f) and root-aligned error [mm] against frame, with the threshold line;
// error_orientation.png: torso orientation error [deg] against frame. Excluded frames are gaps.
// `label` (e.g. the result folder's name) goes into the titles. Returns the two paths.
std::vector<std::filesystem::path> WriteErrorPlots(const Evaluation& evaluation,
                                                   const std::filesystem::path& dir,
                                                   const std::string& label = "",
                                                   const PlotOptions& options = {});

}  // namespace markerless
