#include "markerless/io/trc.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <ostream>
#include <string_view>

#include <fmt/format.h>

#include "markerless/io/text_reader.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/require.h"
#include "markerless/util/strings.h"

namespace markerless {

namespace {

// The fields of a data row: tab-separated (empty fields kept) when the line has a tab, else
// whitespace-separated tokens. Empty fields past `expected` (trailing tabs) are dropped.
std::vector<std::string_view> SplitFields(const TextReader& reader, std::size_t expected) {
  std::vector<std::string_view> fields;
  const std::string_view line = reader.line();
  if (line.find('\t') == std::string_view::npos) {
    for (const std::string& token : reader.tokens()) fields.emplace_back(token);
    return fields;
  }
  std::size_t start = 0;
  while (true) {
    const std::size_t end = line.find('\t', start);
    fields.push_back(
        TrimWhitespace(line.substr(start, end == std::string_view::npos ? end : end - start)));
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  while (fields.size() > expected && fields.back().empty()) fields.pop_back();
  return fields;
}

// A coordinate: finite number, or NaN for a missing value (empty field or "nan").
double Coordinate(const TextReader& reader, std::string_view field, std::string_view what) {
  if (field.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::string lower = ToLowerAscii(field);
  if (lower == "nan" || lower == "-nan") return std::numeric_limits<double>::quiet_NaN();
  return reader.ParseNumber(field, what);
}

int HeaderInteger(const TextReader& reader, const std::string& text, std::string_view what) {
  const double value = reader.ParseNumber(text, what);
  if (value != std::floor(value) || value < 0 || value > std::numeric_limits<int>::max())
    reader.Fail(fmt::format("{}: '{}' is not a non-negative integer", what, text));
  return static_cast<int>(value);
}

}  // namespace

MarkerTrajectories ReadTrc(const std::filesystem::path& path) {
  return ParseTrc(ReadFileToString(path), path.string());
}

MarkerTrajectories ParseTrc(std::string text, const std::string& path) {
  TextReader reader(std::move(text), path);
  constexpr std::string_view kNoComments = "";
  auto next = [&](std::string_view what) {
    if (!reader.NextLine(kNoComments))
      reader.Fail(fmt::format("file ends before the {} (truncated .trc?)", what));
  };

  next("PathFileType line");
  if (reader.token(0) != "PathFileType")
    reader.Fail(
        fmt::format("not a .trc file: expected 'PathFileType', found '{}'", reader.token(0)));

  // Header keys and their values.
  next("header keys line");
  const std::vector<std::string> keys = reader.tokens();
  next("header values line");
  const std::vector<std::string>& values = reader.tokens();
  if (values.size() != keys.size()) {
    reader.Fail(fmt::format("the header has {} keys ({}...) but {} values", keys.size(),
                            keys.empty() ? std::string() : keys[0], values.size()));
  }
  auto header_value = [&](std::string_view key) -> const std::string& {
    for (std::size_t i = 0; i < keys.size(); ++i)
      if (keys[i] == key) return values[i];
    reader.Fail(fmt::format("the header has no '{}' key", key));
  };
  MarkerTrajectories trajectories;
  trajectories.frame_rate_hz = reader.ParseNumber(header_value("DataRate"), "DataRate");
  if (!(trajectories.frame_rate_hz > 0.0))
    reader.Fail(fmt::format("DataRate {} must be > 0", trajectories.frame_rate_hz));
  const int num_frames = HeaderInteger(reader, header_value("NumFrames"), "NumFrames");
  const int num_markers = HeaderInteger(reader, header_value("NumMarkers"), "NumMarkers");
  if (num_markers < 1) reader.Fail("NumMarkers must be at least 1");
  trajectories.units = header_value("Units");
  const std::string units = ToLowerAscii(trajectories.units);
  double scale = 0.0;
  if (units == "m") {
    scale = 1.0;
  } else if (units == "cm") {
    scale = 0.01;
  } else if (units == "mm") {
    scale = 0.001;
  } else {
    reader.Fail(fmt::format("Units '{}' is not one of m, cm, mm", trajectories.units));
  }

  // Marker names: "Frame# Time name1 name2 ...".
  next("marker names line");
  if (reader.NumTokens() < 2 || reader.token(0) != "Frame#" || reader.token(1) != "Time") {
    reader.Fail(fmt::format("expected the marker names line 'Frame# Time name...', found '{}'",
                            reader.line()));
  }
  trajectories.marker_names.assign(reader.tokens().begin() + 2, reader.tokens().end());
  if (trajectories.NumMarkers() != num_markers) {
    reader.Fail(
        fmt::format("{} marker names but NumMarkers = {}", trajectories.NumMarkers(), num_markers));
  }
  // Coordinate labels: X1 Y1 Z1 X2 ...
  next("coordinate labels line");
  if (reader.NumTokens() != static_cast<std::size_t>(3 * num_markers)) {
    reader.Fail(fmt::format("expected {} coordinate labels (X1 Y1 Z1 ...), found {}",
                            3 * num_markers, reader.NumTokens()));
  }
  for (int m = 0; m < num_markers; ++m) {
    for (int axis = 0; axis < 3; ++axis) {
      const std::string& label = reader.token(3 * m + axis);
      if (label.empty() || std::toupper(static_cast<unsigned char>(label[0])) != "XYZ"[axis]) {
        reader.Fail(fmt::format("coordinate label {} is '{}', expected {}{}", 3 * m + axis + 1,
                                label, "XYZ"[axis], m + 1));
      }
    }
  }

  // Data rows.
  const std::size_t expected_fields = 2 + 3 * static_cast<std::size_t>(num_markers);
  while (reader.NextLine(kNoComments)) {
    const std::vector<std::string_view> fields = SplitFields(reader, expected_fields);
    if (fields.size() != expected_fields) {
      reader.Fail(
          fmt::format("data row has {} values, expected {} (Frame#, Time and X Y Z for "
                      "{} markers)",
                      fields.size(), expected_fields, num_markers));
    }
    if (trajectories.NumFrames() >= num_frames)
      reader.Fail(fmt::format("more data rows than NumFrames = {}", num_frames));
    reader.ParseNumber(fields[0], "Frame#");
    trajectories.times_s.push_back(reader.ParseNumber(fields[1], "Time"));
    std::vector<Eigen::Vector3d>& frame = trajectories.positions.emplace_back(num_markers);
    for (int m = 0; m < num_markers; ++m) {
      int missing = 0;
      for (int axis = 0; axis < 3; ++axis) {
        const double value =
            Coordinate(reader, fields[2 + 3 * m + axis],
                       fmt::format("{} {}", trajectories.marker_names[m], "XYZ"[axis]));
        frame[m][axis] = value * scale;
        missing += std::isnan(value) ? 1 : 0;
      }
      if (missing != 0 && missing != 3) {
        reader.Fail(fmt::format("marker {} has only {} of its X Y Z values missing",
                                trajectories.marker_names[m], missing));
      }
    }
  }
  if (trajectories.NumFrames() != num_frames) {
    reader.Fail(fmt::format("{} data rows but NumFrames = {} (truncated file?)",
                            trajectories.NumFrames(), num_frames));
  }
  return trajectories;
}

void WriteTrc(const std::filesystem::path& path, const MarkerTrajectories& trajectories,
              const TrcWriteOptions& options) {
  const std::string name = path.filename().string();
  const std::string units = ToLowerAscii(options.units);
  const double metres_to_unit = units == "m" ? 1.0 : units == "cm" ? 100.0 : units == "mm" ? 1000.0 : 0.0;
  MARKERLESS_REQUIRE(metres_to_unit > 0.0, "{}: TRC units '{}' is not one of m, cm, mm", name,
                     options.units);
  MARKERLESS_REQUIRE(trajectories.NumMarkers() > 0, "{}: a TRC file needs at least one marker",
                     name);
  MARKERLESS_REQUIRE(trajectories.frame_rate_hz > 0.0 && std::isfinite(trajectories.frame_rate_hz),
                     "{}: frame rate {} must be > 0", name, trajectories.frame_rate_hz);
  MARKERLESS_REQUIRE(trajectories.times_s.empty() ||
                         trajectories.times_s.size() == trajectories.positions.size(),
                     "{}: {} times for {} frames", name, trajectories.times_s.size(),
                     trajectories.NumFrames());
  for (const std::string& marker : trajectories.marker_names) {
    // OpenSim refuses these characters in component names.
    MARKERLESS_REQUIRE(!marker.empty() && marker.find_first_of("\t\r\n \\/*+") == std::string::npos,
                       "{}: marker name '{}' is empty or holds a tab, space, newline or one of "
                       "\\ / * +",
                       name, marker);
  }
  for (double time : trajectories.times_s)
    MARKERLESS_REQUIRE(std::isfinite(time), "{}: a frame time is {}", name, time);
  const int num_markers = trajectories.NumMarkers();
  for (int k = 0; k < trajectories.NumFrames(); ++k) {
    const auto& frame = trajectories.positions[k];
    MARKERLESS_REQUIRE(static_cast<int>(frame.size()) == num_markers,
                       "{}: frame {} has {} markers, expected {}", name, k, frame.size(),
                       num_markers);
    for (int m = 0; m < num_markers; ++m) {
      const int nan = frame[m].array().isNaN().count();
      MARKERLESS_REQUIRE((nan == 0 && frame[m].allFinite()) || nan == 3,
                         "{}: marker {} at frame {} is ({}, {}, {}): each coordinate finite, or "
                         "all three NaN (missing)",
                         name, trajectories.marker_names[m], k, frame[m].x(), frame[m].y(),
                         frame[m].z());
    }
  }

  std::string text;
  const double rate = trajectories.frame_rate_hz;
  const int n = trajectories.NumFrames();
  text += fmt::format("PathFileType\t4\t(X/Y/Z)\t{}\n", name);
  text += "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\t"
          "OrigNumFrames\n";
  text += fmt::format("{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\n", rate, rate, n, num_markers, units, rate,
                      options.first_frame_number, n);
  text += "Frame#\tTime";
  for (const std::string& marker : trajectories.marker_names) text += fmt::format("\t{}\t\t", marker);
  text += "\n\t";
  for (int m = 1; m <= num_markers; ++m) text += fmt::format("\tX{}\tY{}\tZ{}", m, m, m);
  text += "\n\n";
  for (int k = 0; k < n; ++k) {
    const double time = trajectories.times_s.empty() ? k / rate : trajectories.times_s[k];
    text += fmt::format("{}\t{}", options.first_frame_number + k, time);
    for (const Eigen::Vector3d& p : trajectories.positions[k]) {
      if (std::isnan(p.x())) {
        text += "\t\t\t";
      } else {
        text += fmt::format("\t{}\t{}\t{}", p.x() * metres_to_unit, p.y() * metres_to_unit,
                            p.z() * metres_to_unit);
      }
    }
    text += '\n';
  }
  WriteFileAtomically(path, [&](std::ostream& out) { out << text; });
}

}  // namespace markerless
