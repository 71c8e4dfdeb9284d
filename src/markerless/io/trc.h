// OpenSim .trc marker trajectory files (e.g. Pose2Sim's triangulated keypoints): read and write.
//
// Layout (tab-separated; the reader also accepts plain whitespace when a line has no tab):
//   line 1  PathFileType 4 (X/Y/Z) NAME.trc
//   line 2  DataRate CameraRate NumFrames NumMarkers Units OrigDataRate OrigDataStartFrame ...
//   line 3  the values of line 2's keys, e.g. 60 60 100 21 m 60 0 100
//   line 4  Frame# Time Marker1 Marker2 ...   (one name per X/Y/Z triple)
//   line 5  X1 Y1 Z1 X2 Y2 Z2 ...
//   then NumFrames data rows: frame number, time [s], X Y Z per marker.
// A missing marker is an empty field (or "nan") in all three of its columns; it reads as NaN.
// Units "m", "cm" or "mm" (case-insensitive); positions are converted to metres and kept in the
// file's axes (Pose2Sim writes Y-up; its calibration world is Z-up: world (X,Y,Z) = (z, x, y)).
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <vector>

namespace markerless {

struct MarkerTrajectories {
  double frame_rate_hz = 0;  // DataRate
  std::string units;         // as written ("m" or "mm"); positions are in metres
  std::vector<std::string> marker_names;
  std::vector<double> times_s;  // the Time column, one per frame [s]
  // [frame][marker], metres, file axes; NaN = missing.
  std::vector<std::vector<Eigen::Vector3d>> positions;

  int NumFrames() const { return static_cast<int>(positions.size()); }
  int NumMarkers() const { return static_cast<int>(marker_names.size()); }
};

// Throws IoError when the file cannot be read and ParseError(path, line, ...) naming the
// offending value for a malformed header or row: wrong field count, non-numeric value, a
// marker with only some of X/Y/Z missing, unknown units, names that disagree with NumMarkers,
// or a row count that disagrees with NumFrames (a truncated file).
MarkerTrajectories ReadTrc(const std::filesystem::path& path);
// The same from text already in memory; `path` is only used in messages.
MarkerTrajectories ParseTrc(std::string text, const std::string& path);

struct TrcWriteOptions {
  std::string units = "mm";    // "m", "cm" or "mm": the file's unit (OpenSim's examples use mm)
  int first_frame_number = 1;  // Frame# of the first row (OpenSim counts from 1)
};

// Writes the layout above, as OpenSim writes it: tab-separated, line 3 = rate, rate, frames,
// markers, units, rate, first frame number, frames; a blank line before the data rows; Time =
// times_s[k] when given (one per frame), else k / frame_rate_hz; coordinates converted from metres
// to `units` and written with the shortest text that reads back to the same double; a missing
// (NaN) marker as three empty fields. Atomic. InvalidInputError (before writing) for no markers, a
// rate <= 0, empty or tab/newline-containing names, a frame with the wrong marker count, an
// infinite coordinate or one with only some of X/Y/Z NaN, or other units.
void WriteTrc(const std::filesystem::path& path, const MarkerTrajectories& trajectories,
              const TrcWriteOptions& options = {});

}  // namespace markerless
