#include "markerless/io/capture.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <ostream>
#include <set>
#include <system_error>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "markerless/image/image_io.h"
#include "markerless/io/calibration_io.h"
#include "markerless/io/json_reader.h"
#include "markerless/io/text_reader.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"

namespace markerless {

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

// --- frame patterns ---------------------------------------------------------------------------

constexpr std::string_view kCameraField = "{camera}";
constexpr std::string_view kFrameField = "{frame}";

struct KeyProblem {
  std::string key;
  std::string message;
};

// Checks a pattern's placeholders; returns a problem description or "".
std::string PatternProblem(const FrameSequence& sequence) {
  const std::string& pattern = sequence.pattern;
  if (pattern.empty()) return "is empty";
  if (fs::path(pattern).is_absolute()) return fmt::format("'{}' must be a relative path", pattern);
  bool has_camera = false, has_frame = false;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    const std::string_view rest = std::string_view(pattern).substr(i);
    if (rest.starts_with(kCameraField)) {
      has_camera = true;
      i += kCameraField.size() - 1;
    } else if (rest.starts_with(kFrameField)) {
      has_frame = true;
      i += kFrameField.size() - 1;
    } else if (pattern[i] == '{' || pattern[i] == '}') {
      return fmt::format("'{}' has a brace that is not {{camera}} or {{frame}}", pattern);
    }
  }
  if (!has_camera) return fmt::format("'{}' has no {{camera}}", pattern);
  if (sequence.kind == "images" && !has_frame)
    return fmt::format("'{}' has no {{frame}} (kind images)", pattern);
  if (sequence.kind == "video" && has_frame)
    return fmt::format("'{}' has {{frame}}, but a video holds all frames (kind video)", pattern);
  return "";
}

std::optional<KeyProblem> SequenceProblem(const FrameSequence& sequence, const std::string& key,
                                          bool images_only, const std::vector<std::string>& cameras) {
  if (images_only && sequence.Shifted())
    return KeyProblem{key + ".start_frame", "masks are the capture's own files: no start_frame "
                                            "or camera_offsets"};
  if (sequence.start_frame < 0)
    return KeyProblem{key + ".start_frame", fmt::format("{} is negative", sequence.start_frame)};
  for (const auto& [camera, offset] : sequence.camera_offsets) {
    if (std::find(cameras.begin(), cameras.end(), camera) == cameras.end())
      return KeyProblem{key + ".camera_offsets",
                        fmt::format("'{}' is not one of the capture's cameras", camera)};
    if (sequence.start_frame + offset < 0)
      return KeyProblem{key + ".camera_offsets",
                        fmt::format("camera {}: start_frame {} + offset {} is before the first "
                                    "frame",
                                    camera, sequence.start_frame, offset)};
  }
  if (sequence.kind != "images" && sequence.kind != "video")
    return KeyProblem{key + ".kind",
                      fmt::format("'{}' is not \"images\" or \"video\"", sequence.kind)};
  if (images_only && sequence.kind != "images")
    return KeyProblem{key + ".kind",
                      fmt::format("'{}': masks must be \"images\" (lossless)", sequence.kind)};
  if (const std::string problem = PatternProblem(sequence); !problem.empty())
    return KeyProblem{key + ".pattern", problem};
  if (sequence.frame_count < 1)
    return KeyProblem{key + ".frame_count", fmt::format("{} is not >= 1", sequence.frame_count)};
  return std::nullopt;
}

std::optional<KeyProblem> FindManifestProblem(const CaptureManifest& m) {
  if (m.format_version < 1 || m.format_version > kCaptureFormatVersion)
    return KeyProblem{"format_version", fmt::format("unsupported version {} (this build reads 1..{})",
                                                    m.format_version, kCaptureFormatVersion)};
  if (!std::isfinite(m.frame_rate_hz) || m.frame_rate_hz <= 0)
    return KeyProblem{"frame_rate_hz", fmt::format("{} is not a positive rate", m.frame_rate_hz)};
  if (m.frame_count < 1)
    return KeyProblem{"frame_count", fmt::format("{} is not >= 1", m.frame_count)};
  if (m.length_unit != "m")
    return KeyProblem{"length_unit",
                      fmt::format("'{}' is not supported (only \"m\": metres)", m.length_unit)};
  if (!m.world_up.allFinite() || std::abs(m.world_up.norm() - 1.0) > 1e-6)
    return KeyProblem{"world_up", fmt::format("[{}, {}, {}] is not a unit vector", m.world_up.x(),
                                              m.world_up.y(), m.world_up.z())};
  if (m.calibration.empty()) return KeyProblem{"calibration", "is empty"};
  if (m.cameras.empty()) return KeyProblem{"cameras", "lists no camera"};
  std::set<std::string> seen;
  for (std::size_t i = 0; i < m.cameras.size(); ++i) {
    const std::string& name = m.cameras[i];
    const std::string key = fmt::format("cameras[{}]", i);
    if (name.empty() || name == "." || name == ".." ||
        name.find_first_of("/\\{}") != std::string::npos)
      return KeyProblem{key,
                        fmt::format("'{}' is not a usable camera name (used in file names)", name)};
    if (!seen.insert(name).second)
      return KeyProblem{key, fmt::format("camera '{}' is listed twice", name)};
  }
  if (!m.frames.present()) return KeyProblem{"frames.pattern", "is missing or empty"};
  if (auto problem = SequenceProblem(m.frames, "frames", false, m.cameras)) return problem;
  if (m.frames.frame_count != m.frame_count)
    return KeyProblem{"frames.frame_count", fmt::format("{} differs from frame_count {}",
                                                        m.frames.frame_count, m.frame_count)};
  if (m.background_periods < 1)
    return KeyProblem{"background_periods", fmt::format("{} is not >= 1", m.background_periods)};
  if (m.background.present()) {
    if (auto problem = SequenceProblem(m.background, "background", false, m.cameras))
      return problem;
    if (m.background.frame_count < m.background_periods)
      return KeyProblem{"background.frame_count",
                        fmt::format("{} background frames are fewer than background_periods {}",
                                    m.background.frame_count, m.background_periods)};
    if (m.background.frame_count % m.background_periods != 0)
      return KeyProblem{"background.frame_count",
                        fmt::format("{} background frames do not split into {} equal periods",
                                    m.background.frame_count, m.background_periods)};
  }
  const std::pair<const FrameSequence*, const char*> mask_sequences[] = {
      {&m.ground_truth_masks, "ground_truth_masks"}, {&m.masks, "masks"}};
  for (const auto& [sequence, key] : mask_sequences) {
    if (!sequence->present()) continue;
    if (auto problem = SequenceProblem(*sequence, key, true, m.cameras)) return problem;
    if (sequence->frame_count != m.frame_count)
      return KeyProblem{
          std::string(key) + ".frame_count",
          fmt::format("{} differs from frame_count {}", sequence->frame_count, m.frame_count)};
  }
  for (const auto& [key, value] : m.provenance)
    if (key.empty()) return KeyProblem{"provenance", "has an empty key"};
  return std::nullopt;
}

// --- JSON parsing with errors naming the key (json_reader.h) -----------------------------------

FrameSequence ReadSequence(const JsonReader& file, const Json& value, const std::string& key) {
  file.Object(value, key);
  file.CheckKeys(value, key + ".", {"kind", "pattern", "frame_count", "start_frame", "camera_offsets"});
  FrameSequence sequence;
  sequence.kind = file.String(file.Required(value, key + ".", "kind"), key + ".kind");
  sequence.pattern = file.String(file.Required(value, key + ".", "pattern"), key + ".pattern");
  sequence.frame_count =
      file.Integer(file.Required(value, key + ".", "frame_count"), key + ".frame_count");
  sequence.ranged = value.contains("start_frame") || value.contains("camera_offsets");
  if (value.contains("start_frame"))
    sequence.start_frame = file.Integer(value["start_frame"], key + ".start_frame");
  if (value.contains("camera_offsets")) {
    const Json& offsets = file.Object(value["camera_offsets"], key + ".camera_offsets");
    for (const auto& [camera, offset] : offsets.items())
      sequence.camera_offsets[camera] =
          file.Integer(offset, fmt::format("{}.camera_offsets.{}", key, camera));
  }
  if (sequence.pattern.empty()) file.Fail(key + ".pattern", "is empty");
  return sequence;
}

Json SequenceJson(const FrameSequence& sequence) {
  Json json{{"kind", sequence.kind},
            {"pattern", sequence.pattern},
            {"frame_count", sequence.frame_count}};
  if (sequence.Shifted()) json["start_frame"] = sequence.start_frame;
  if (!sequence.camera_offsets.empty()) json["camera_offsets"] = sequence.camera_offsets;
  return json;
}

// --- ground-truth joints ------------------------------------------------------------------------

void CheckJointsWritable(const fs::path& path, const GroundTruthJoints& joints) {
  const std::string name = path.string();
  MARKERLESS_CHECK(!joints.joint_names.empty(), "{}: no joint names", name);
  std::set<std::string> seen;
  for (const std::string& joint : joints.joint_names) {
    MARKERLESS_CHECK(!joint.empty() && joint.find_first_of(",\n\r\"") == std::string::npos,
                     "{}: joint name '{}' is empty or has a comma, quote or newline", name, joint);
    MARKERLESS_CHECK(seen.insert(joint).second, "{}: joint '{}' is listed twice", name, joint);
  }
  MARKERLESS_CHECK(std::isfinite(joints.frame_rate_hz) && joints.frame_rate_hz > 0,
                   "{}: frame rate {} is not positive", name, joints.frame_rate_hz);
  for (std::size_t f = 0; f < joints.positions.size(); ++f) {
    MARKERLESS_CHECK(joints.positions[f].size() == joints.joint_names.size(),
                     "{}: frame {} has {} joints, {} names", name, f, joints.positions[f].size(),
                     joints.joint_names.size());
    for (std::size_t j = 0; j < joints.positions[f].size(); ++j) {
      const Eigen::Vector3d& p = joints.positions[f][j];
      MARKERLESS_CHECK(p.allFinite() || p.array().isNaN().all(),
                       "{}: frame {} joint {} is not finite (a missing joint is NaN in all three "
                       "coordinates)",
                       name, f, joints.joint_names[j]);
    }
  }
}

GroundTruthJoints ParseJointsJson(const fs::path& path, std::string text) {
  const JsonReader file(path, std::move(text));
  const Json root = file.Parse();
  file.Object(root, "(top level)");
  file.CheckKeys(root, "", {"joint_names", "frame_rate_hz", "frames"});
  GroundTruthJoints joints;
  const Json& names = file.Array(file.Required(root, "", "joint_names"), "joint_names");
  if (names.empty()) file.Fail("joint_names", "is empty");
  std::set<std::string> seen;
  for (std::size_t j = 0; j < names.size(); ++j) {
    const std::string key = fmt::format("joint_names[{}]", j);
    std::string name = file.String(names[j], key);
    if (name.empty()) file.Fail(key, "is empty");
    if (!seen.insert(name).second) file.Fail(key, fmt::format("'{}' is listed twice", name));
    joints.joint_names.push_back(std::move(name));
  }
  joints.frame_rate_hz = file.Number(file.Required(root, "", "frame_rate_hz"), "frame_rate_hz");
  if (joints.frame_rate_hz <= 0)
    file.Fail("frame_rate_hz", fmt::format("{} is not positive", joints.frame_rate_hz));
  const Json& frames = file.Array(file.Required(root, "", "frames"), "frames");
  if (frames.empty()) file.Fail("frames", "has no frame");
  joints.positions.resize(frames.size());
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const std::string key = fmt::format("frames[{}]", f);
    const Json& frame = file.Array(frames[f], key);
    if (frame.size() != names.size())
      file.Fail(key, fmt::format("has {} joints, joint_names has {}", frame.size(), names.size()));
    joints.positions[f].resize(frame.size());
    for (std::size_t j = 0; j < frame.size(); ++j)
      joints.positions[f][j] =
          frame[j].is_null()  // a missing joint (e.g. occluded markers)
              ? Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN())
              : file.Vector3(frame[j],
                             fmt::format("frames[{}][{}] ({})", f, j, joints.joint_names[j]));
  }
  return joints;
}


GroundTruthJoints ParseJointsCsv(const fs::path& path, std::string text) {
  TextReader reader(std::move(text), path.string());
  GroundTruthJoints joints;
  constexpr std::string_view kRateKey = "frame_rate_hz";
  bool have_header = false;
  const char axes[3] = {'x', 'y', 'z'};
  while (reader.NextLine("")) {
    const std::string_view line = TrimBlanks(reader.line());
    if (line.starts_with('#')) {
      // "# frame_rate_hz=60" (only before the header; other comments are ignored).
      std::string_view comment = TrimBlanks(line.substr(1));
      if (!have_header && comment.starts_with(kRateKey)) {
        comment = TrimBlanks(comment.substr(kRateKey.size()));
        if (!comment.starts_with('=') && !comment.starts_with(':'))
          reader.Fail("expected '# frame_rate_hz=<rate>'");
        joints.frame_rate_hz = reader.ParseNumber(TrimBlanks(comment.substr(1)), "frame_rate_hz");
        if (joints.frame_rate_hz <= 0)
          reader.Fail(fmt::format("frame_rate_hz {} is not positive", joints.frame_rate_hz));
      }
      continue;
    }
    const std::vector<std::string_view> fields = SplitCsvLine(line);
    if (!have_header) {
      if (fields[0] != "frame")
        reader.Fail(fmt::format("header must start with 'frame', found '{}'", fields[0]));
      if (fields.size() < 4 || (fields.size() - 1) % 3 != 0)
        reader.Fail(
            fmt::format("header has {} columns; expected frame plus 3 per joint", fields.size()));
      std::set<std::string> seen;
      for (std::size_t j = 0; j + 1 < fields.size(); j += 3) {
        const std::string_view first = fields[j + 1];
        if (first.size() < 3 || !first.ends_with("_x"))
          reader.Fail(fmt::format("column {}: '{}' is not <joint>_x", j + 2, first));
        const std::string name(first.substr(0, first.size() - 2));
        for (int a = 0; a < 3; ++a) {
          const std::string expected = fmt::format("{}_{}", name, axes[a]);
          if (fields[j + 1 + a] != expected)
            reader.Fail(fmt::format("column {}: expected '{}', found '{}'", j + 2 + a, expected,
                                    fields[j + 1 + a]));
        }
        if (!seen.insert(name).second)
          reader.Fail(fmt::format("joint '{}' appears twice in the header", name));
        joints.joint_names.push_back(name);
      }
      have_header = true;
      continue;
    }
    const std::size_t expected = 1 + 3 * joints.joint_names.size();
    if (fields.size() != expected)
      reader.Fail(fmt::format("expected {} values (frame + 3 per joint), found {}", expected,
                              fields.size()));
    const int frame = joints.NumFrames();
    const double frame_value = reader.ParseNumber(fields[0], "frame");
    if (frame_value != frame)
      reader.Fail(fmt::format("frame column: expected {}, found '{}'", frame, fields[0]));
    std::vector<Eigen::Vector3d>& row = joints.positions.emplace_back(joints.joint_names.size());
    for (std::size_t j = 0; j < joints.joint_names.size(); ++j) {
      const std::size_t column = 1 + 3 * j;
      if (fields[column].empty() && fields[column + 1].empty() && fields[column + 2].empty()) {
        row[j] = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());  // missing
        continue;
      }
      for (int a = 0; a < 3; ++a)
        row[j][a] = reader.ParseNumber(fields[column + a],
                                       fmt::format("{}_{}", joints.joint_names[j], axes[a]));
    }
  }
  if (!have_header) throw ParseError(path.string(), 0, "no header line 'frame,<joint>_x,...'");
  if (joints.positions.empty())
    throw ParseError(path.string(), reader.line_number(), "no frame rows after the header");
  return joints;
}

std::string CapturePrefix(const fs::path& dir) { return fmt::format("capture {}", dir.string()); }

}  // namespace

// --- public: patterns, manifest
// -------------------------------------------------------------------

FrameSequence ImageSequence(std::string_view folder, int frame_count) {
  FrameSequence sequence;
  sequence.kind = "images";
  sequence.pattern = fmt::format("{}/{{camera}}/{{frame}}.png", folder);
  sequence.frame_count = frame_count;
  return sequence;
}

FrameSequence VideoSequence(std::string_view folder, int frame_count, std::string_view extension) {
  FrameSequence sequence;
  sequence.kind = "video";
  sequence.pattern = fmt::format("{}/{{camera}}.{}", folder, extension);
  sequence.frame_count = frame_count;
  return sequence;
}

std::string ExpandFramePattern(std::string_view pattern, std::string_view camera_name, int frame) {
  std::string out;
  out.reserve(pattern.size() + camera_name.size() + 8);
  for (std::size_t i = 0; i < pattern.size();) {
    const std::string_view rest = pattern.substr(i);
    if (rest.starts_with(kCameraField)) {
      out += camera_name;
      i += kCameraField.size();
    } else if (rest.starts_with(kFrameField)) {
      out += fmt::format("{:06d}", frame);
      i += kFrameField.size();
    } else {
      out += pattern[i++];
    }
  }
  return out;
}

void ValidateCaptureManifest(const CaptureManifest& manifest) {
  if (const auto problem = FindManifestProblem(manifest)) {
    MARKERLESS_THROW(InvalidInputError, "capture manifest key '{}': {}", problem->key,
                     problem->message);
  }
}

void WriteCaptureManifest(const fs::path& path, const CaptureManifest& manifest) {
  ValidateCaptureManifest(manifest);
  Json root;
  root["format"] = kCaptureFormatName;
  root["format_version"] = manifest.format_version;
  root["frame_rate_hz"] = manifest.frame_rate_hz;
  root["frame_count"] = manifest.frame_count;
  root["length_unit"] = manifest.length_unit;
  root["world_up"] = {manifest.world_up.x(), manifest.world_up.y(), manifest.world_up.z()};
  root["calibration"] = manifest.calibration;
  root["cameras"] = manifest.cameras;
  root["frames"] = SequenceJson(manifest.frames);
  if (manifest.background.present()) {
    root["background"] = SequenceJson(manifest.background);
    root["background_periods"] = manifest.background_periods;
  }
  if (manifest.ground_truth_masks.present())
    root["ground_truth_masks"] = SequenceJson(manifest.ground_truth_masks);
  if (manifest.masks.present()) root["masks"] = SequenceJson(manifest.masks);
  if (!manifest.ground_truth_motion.empty() || !manifest.ground_truth_joints.empty()) {
    Json truth = Json::object();
    if (!manifest.ground_truth_motion.empty()) truth["motion"] = manifest.ground_truth_motion;
    if (!manifest.ground_truth_joints.empty()) truth["joints"] = manifest.ground_truth_joints;
    root["ground_truth"] = truth;
  }
  root["provenance"] = manifest.provenance;  // std::map: sorted keys
  const std::string text = root.dump(2) + "\n";
  WriteFileAtomically(path, [&](std::ostream& out) { out << text; });
}

CaptureManifest ReadCaptureManifest(const fs::path& path) {
  const JsonReader file(path, ReadFileToString(path));
  const Json root = file.Parse();
  file.Object(root, "(top level)");
  file.CheckKeys(
      root, "",
      {"format", "format_version", "frame_rate_hz", "frame_count", "length_unit", "world_up",
       "calibration", "cameras", "frames", "background", "background_periods", "ground_truth_masks",
       "masks", "ground_truth", "provenance"});
  const std::string format = file.String(file.Required(root, "", "format"), "format");
  if (format != kCaptureFormatName)
    file.Fail("format", fmt::format("'{}' is not \"{}\"", format, kCaptureFormatName));
  CaptureManifest m;
  m.format_version = file.Integer(file.Required(root, "", "format_version"), "format_version");
  if (m.format_version < 1 || m.format_version > kCaptureFormatVersion)
    file.Fail("format_version", fmt::format("unsupported version {} (this build reads 1..{})",
                                            m.format_version, kCaptureFormatVersion));
  m.frame_rate_hz = file.Number(file.Required(root, "", "frame_rate_hz"), "frame_rate_hz");
  m.frame_count = file.Integer(file.Required(root, "", "frame_count"), "frame_count");
  m.length_unit = file.String(file.Required(root, "", "length_unit"), "length_unit");
  m.world_up = file.Vector3(file.Required(root, "", "world_up"), "world_up");
  m.calibration = file.String(file.Required(root, "", "calibration"), "calibration");
  const Json& cameras = file.Array(file.Required(root, "", "cameras"), "cameras");
  for (std::size_t i = 0; i < cameras.size(); ++i)
    m.cameras.push_back(file.String(cameras[i], fmt::format("cameras[{}]", i)));
  m.frames = ReadSequence(file, file.Required(root, "", "frames"), "frames");
  if (root.contains("background"))
    m.background = ReadSequence(file, root["background"], "background");
  if (root.contains("background_periods"))
    m.background_periods = file.Integer(root["background_periods"], "background_periods");
  if (root.contains("ground_truth_masks"))
    m.ground_truth_masks = ReadSequence(file, root["ground_truth_masks"], "ground_truth_masks");
  if (root.contains("masks")) m.masks = ReadSequence(file, root["masks"], "masks");
  if (root.contains("ground_truth")) {
    const Json& truth = file.Object(root["ground_truth"], "ground_truth");
    file.CheckKeys(truth, "ground_truth.", {"motion", "joints"});
    if (truth.contains("motion")) {
      m.ground_truth_motion = file.String(truth["motion"], "ground_truth.motion");
      if (m.ground_truth_motion.empty()) file.Fail("ground_truth.motion", "is empty");
    }
    if (truth.contains("joints")) {
      m.ground_truth_joints = file.String(truth["joints"], "ground_truth.joints");
      if (m.ground_truth_joints.empty()) file.Fail("ground_truth.joints", "is empty");
    }
  }
  if (root.contains("provenance")) {
    const Json& provenance = file.Object(root["provenance"], "provenance");
    for (const auto& [key, value] : provenance.items())
      m.provenance[key] = file.String(value, "provenance." + key);
  }
  if (m.format_version < 2) {
    for (const auto& [sequence, key] : {std::pair{&m.frames, "frames"}, {&m.background, "background"}})
      if (sequence->Shifted())
        file.Fail(std::string(key) + ".start_frame",
                  "start_frame and camera_offsets need format_version 2");
  }
  if (const auto problem = FindManifestProblem(m)) file.Fail(problem->key, problem->message);
  return m;
}

// --- public: ground-truth joints -----------------------------------------------------------------

void WriteGroundTruthJoints(const fs::path& path, const GroundTruthJoints& joints) {
  const std::string extension = LowerExtension(path);
  MARKERLESS_CHECK(extension == ".json" || extension == ".csv",
                   "{}: ground-truth joints are written as .json or .csv, not '{}'", path.string(),
                   extension);
  CheckJointsWritable(path, joints);
  if (extension == ".json") {
    Json frames = Json::array();
    for (const auto& frame : joints.positions) {
      Json row = Json::array();
      for (const Eigen::Vector3d& p : frame)
        row.push_back(p.allFinite() ? Json({p.x(), p.y(), p.z()}) : Json(nullptr));
      frames.push_back(std::move(row));
    }
    // One frame per line keeps the file readable without the size of a fully indented dump.
    WriteFileAtomically(path, [&](std::ostream& out) {
      out << "{\n  \"joint_names\": " << Json(joints.joint_names).dump() << ",\n"
          << "  \"frame_rate_hz\": " << Json(joints.frame_rate_hz).dump() << ",\n"
          << "  \"frames\": [";
      for (std::size_t f = 0; f < frames.size(); ++f)
        out << (f ? ",\n    " : "\n    ") << frames[f].dump();
      out << (frames.empty() ? "]\n}\n" : "\n  ]\n}\n");
    });
    return;
  }
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "# markerless ground-truth joints: positions in metres, calibration world frame\n";
    out << fmt::format("# frame_rate_hz={}\n", joints.frame_rate_hz);
    out << "frame";
    for (const std::string& name : joints.joint_names)
      out << fmt::format(",{0}_x,{0}_y,{0}_z", name);
    out << '\n';
    std::string line;
    for (std::size_t f = 0; f < joints.positions.size(); ++f) {
      line = fmt::format("{}", f);
      // fmt's "{}" for double is the shortest text that parses back to the same value.
      for (const Eigen::Vector3d& p : joints.positions[f])
        line += p.allFinite() ? fmt::format(",{},{},{}", p.x(), p.y(), p.z()) : std::string(",,,");
      out << line << '\n';
    }
  });
}

GroundTruthJoints ReadGroundTruthJoints(const fs::path& path) {
  const std::string extension = LowerExtension(path);
  if (extension != ".json" && extension != ".csv")
    throw ParseError(path.string(), 0,
                     fmt::format("ground-truth joints must be .json or .csv, not '{}'", extension));
  std::string text = ReadFileToString(path);
  return extension == ".json" ? ParseJointsJson(path, std::move(text))
                              : ParseJointsCsv(path, std::move(text));
}

// --- Capture ----------------------------------------------------------------------------------

Capture::Capture(Capture&&) noexcept = default;
Capture& Capture::operator=(Capture&&) noexcept = default;
Capture::~Capture() = default;

Capture Capture::Open(const fs::path& dir, const CaptureOpenOptions& options) {
  std::error_code error;
  if (!fs::is_directory(dir, error))
    MARKERLESS_THROW(IoError, "{}: no such capture folder", dir.string());
  const fs::path manifest_path = dir / kCaptureManifestFile;
  if (!fs::is_regular_file(manifest_path, error))
    MARKERLESS_THROW(IoError, "{}: not a capture: {} is missing", dir.string(),
                     manifest_path.string());
  Capture capture;
  capture.dir_ = dir;
  capture.manifest_ = ReadCaptureManifest(manifest_path);
  if (!options.ground_truth) {  // as if the manifest named no ground truth
    capture.manifest_.ground_truth_masks = FrameSequence{};
    capture.manifest_.ground_truth_motion.clear();
    capture.manifest_.ground_truth_joints.clear();
  }
  const CaptureManifest& m = capture.manifest_;
  const std::string prefix = CapturePrefix(dir);

  // Calibration, with cameras in manifest order.
  const fs::path calibration_path = dir / m.calibration;
  if (!fs::exists(calibration_path, error))
    MARKERLESS_THROW(IoError, "{}: calibration {} (capture.json key 'calibration') is missing",
                     prefix, calibration_path.string());
  const Rig calibration = ReadCalibration(calibration_path);
  calibration.Validate();
  std::vector<std::string> manifest_names = m.cameras, calibration_names = calibration.Names();
  std::sort(manifest_names.begin(), manifest_names.end());
  std::sort(calibration_names.begin(), calibration_names.end());
  if (manifest_names != calibration_names) {
    std::vector<std::string> not_calibrated, not_listed;
    std::set_difference(manifest_names.begin(), manifest_names.end(), calibration_names.begin(),
                        calibration_names.end(), std::back_inserter(not_calibrated));
    std::set_difference(calibration_names.begin(), calibration_names.end(), manifest_names.begin(),
                        manifest_names.end(), std::back_inserter(not_listed));
    MARKERLESS_THROW(InvalidInputError,
                     "{}: the cameras of capture.json [{}] differ from those of the calibration "
                     "{} [{}]: not in the calibration: [{}]; not in capture.json: [{}]",
                     prefix, fmt::join(m.cameras, ", "), calibration_path.string(),
                     fmt::join(calibration.Names(), ", "), fmt::join(not_calibrated, ", "),
                     fmt::join(not_listed, ", "));
  }
  for (const std::string& name : m.cameras) capture.rig_.cameras.push_back(*calibration.Find(name));
  capture.frame_readers_.resize(m.cameras.size());
  capture.background_readers_.resize(m.cameras.size());

  // Every frame sequence: files present, counts, first-frame sizes.
  struct NamedSequence {
    const FrameSequence* sequence;
    const char* key;   // manifest key
    const char* noun;  // what one of its frames is called in messages
  };
  const NamedSequence sequences[] = {
      {&m.frames, "frames", "frame"},
      {&m.background, "background", "background frame"},
      {&m.ground_truth_masks, "ground_truth_masks", "ground-truth mask"},
      {&m.masks, "masks", "mask"}};
  for (const auto& [sequence, key, noun] : sequences) {
    if (!sequence->present()) continue;
    const int count = sequence->frame_count;
    for (int k = 0; k < capture.NumCameras(); ++k) {
      const Camera& camera = capture.rig_.cameras[k];
      int width = 0, height = 0;
      const fs::path first = capture.FramePath(*sequence, k, 0);
      if (sequence->kind == "images") {
        for (int f = 0; f < count; ++f) {
          const fs::path file = capture.FramePath(*sequence, k, f);
          if (fs::is_regular_file(file, error)) continue;
          const std::string folder_note =
              fs::is_directory(file.parent_path(), error)
                  ? ""
                  : fmt::format("; the folder {} does not exist", file.parent_path().string());
          MARKERLESS_THROW(IoError,
                           "{}: camera {}: {} {} is missing: {} (the first missing one; "
                           "{}.frame_count is {}{})",
                           prefix, camera.name, noun, f, file.string(), key, count, folder_note);
        }
        const fs::path extra = capture.FramePath(*sequence, k, count);
        if (!sequence->Shifted() && fs::exists(extra, error))
          MARKERLESS_THROW(InvalidInputError,
                           "{}: camera {}: more {} files than {}.frame_count = {}: {} exists",
                           prefix, camera.name, noun, key, count, extra.string());
        const GrayImage image = ReadImageGray(first);
        width = image.width;
        height = image.height;
      } else {
        if (!fs::is_regular_file(first, error))
          MARKERLESS_THROW(IoError, "{}: camera {}: the video of {} is missing: {}", prefix,
                           camera.name, key, first.string());
        VideoReader reader(first);
        width = reader.width();
        height = reader.height();
        // The video holds exactly frame_count frames, or, for a range of it, at least up to the
        // range's last frame (needed = count when the sequence is not ranged).
        const bool exact = !sequence->Shifted();
        const int needed = sequence->FileFrame(camera.name, count - 1) + 1;
        if (exact ? reader.frame_count() != needed : reader.frame_count() < needed) {
          // The container's count may be approximate: count by decoding before complaining.
          int decoded = 0;
          RgbImage frame;
          while (decoded <= needed && reader.Read(&frame)) ++decoded;
          if (exact && decoded != needed)
            MARKERLESS_THROW(
                InvalidInputError, "{}: camera {}: video {} has {} frames, {}.frame_count is {}",
                prefix, camera.name, first.string(),
                decoded > count ? fmt::format("more than {}", count) : std::to_string(decoded), key,
                count);
          if (!exact && decoded < needed)
            MARKERLESS_THROW(InvalidInputError,
                             "{}: camera {}: video {} has {} frames, {} needs frames {}..{}",
                             prefix, camera.name, first.string(), decoded, key,
                             sequence->FileFrame(camera.name, 0), needed - 1);
        }
      }
      if (width != camera.width || height != camera.height)
        MARKERLESS_THROW(
            InvalidInputError, "{}: camera {}: {} 0 ({}) is {}x{}, the calibration says {}x{}",
            prefix, camera.name, noun, first.string(), width, height, camera.width, camera.height);
    }
  }

  if (!m.ground_truth_motion.empty() && !fs::is_regular_file(dir / m.ground_truth_motion, error))
    MARKERLESS_THROW(IoError,
                     "{}: ground-truth motion {} (capture.json key ground_truth.motion) "
                     "is missing",
                     prefix, (dir / m.ground_truth_motion).string());
  if (!m.ground_truth_joints.empty()) {
    const fs::path joints_path = dir / m.ground_truth_joints;
    if (!fs::is_regular_file(joints_path, error))
      MARKERLESS_THROW(IoError,
                       "{}: ground-truth joints {} (capture.json key ground_truth.joints) "
                       "is missing",
                       prefix, joints_path.string());
    const GroundTruthJoints joints = markerless::ReadGroundTruthJoints(joints_path);
    if (joints.NumFrames() != m.frame_count)
      MARKERLESS_THROW(InvalidInputError,
                       "{}: ground-truth joints {} have {} frames, frame_count "
                       "is {}",
                       prefix, joints_path.string(), joints.NumFrames(), m.frame_count);
    if (joints.frame_rate_hz > 0 &&
        std::abs(joints.frame_rate_hz - m.frame_rate_hz) > 1e-9 * m.frame_rate_hz)
      MARKERLESS_THROW(InvalidInputError,
                       "{}: ground-truth joints {} are at {} Hz, the capture "
                       "at {} Hz",
                       prefix, joints_path.string(), joints.frame_rate_hz, m.frame_rate_hz);
  }
  return capture;
}

fs::path Capture::FramePath(const FrameSequence& sequence, int camera, int frame) const {
  MARKERLESS_CHECK(camera >= 0 && camera < NumCameras(), "{}: camera index {} not in [0, {})",
                   CapturePrefix(dir_), camera, NumCameras());
  const std::string& name = rig_.cameras[camera].name;
  return dir_ / ExpandFramePattern(sequence.pattern, name, sequence.FileFrame(name, frame));
}

int FrameSequence::FileFrame(const std::string& camera, int frame) const {
  const auto it = camera_offsets.find(camera);
  return start_frame + (it == camera_offsets.end() ? 0 : it->second) + frame;
}

RgbImage Capture::ReadSequenceFrame(const FrameSequence& sequence, std::string_view what,
                                    std::vector<std::unique_ptr<VideoReader>>& readers, int camera,
                                    int frame) const {
  MARKERLESS_CHECK(sequence.present(), "{}: has no {} frames", CapturePrefix(dir_), what);
  MARKERLESS_CHECK(camera >= 0 && camera < NumCameras(), "{}: camera index {} not in [0, {})",
                   CapturePrefix(dir_), camera, NumCameras());
  MARKERLESS_CHECK(frame >= 0 && frame < sequence.frame_count, "{}: {} frame {} not in [0, {})",
                   CapturePrefix(dir_), what, frame, sequence.frame_count);
  const Camera& cam = rig_.cameras[camera];
  const fs::path path = FramePath(sequence, camera, frame);
  RgbImage image;
  if (sequence.kind == "images") {
    image = ReadImageRgb(path);
  } else {
    std::unique_ptr<VideoReader>& reader = readers[camera];
    if (!reader) reader = std::make_unique<VideoReader>(path);
    const int file_frame = sequence.FileFrame(cam.name, frame);
    if (reader->position() != file_frame) reader->Seek(file_frame);
    if (!reader->Read(&image))
      MARKERLESS_THROW(IoError, "{}: camera {}: video {} ended before {} frame {}",
                       CapturePrefix(dir_), cam.name, path.string(), what, frame);
  }
  if (image.width != cam.width || image.height != cam.height)
    MARKERLESS_THROW(InvalidInputError,
                     "{}: camera {}: {} frame {} ({}) is {}x{}, the "
                     "calibration says {}x{}",
                     CapturePrefix(dir_), cam.name, what, frame, path.string(), image.width,
                     image.height, cam.width, cam.height);
  return image;
}

RgbImage Capture::ReadFrame(int camera, int frame) const {
  return ReadSequenceFrame(manifest_.frames, "frames", frame_readers_, camera, frame);
}

RgbImage Capture::ReadBackgroundFrame(int camera, int index) const {
  return ReadSequenceFrame(manifest_.background, "background", background_readers_, camera, index);
}

GrayImage Capture::ReadGroundTruthMask(int camera, int frame) const {
  const FrameSequence& sequence = manifest_.ground_truth_masks;
  MARKERLESS_CHECK(sequence.present(), "{}: has no ground-truth masks", CapturePrefix(dir_));
  MARKERLESS_CHECK(frame >= 0 && frame < sequence.frame_count,
                   "{}: ground-truth mask frame {} not in [0, {})", CapturePrefix(dir_), frame,
                   sequence.frame_count);
  const fs::path path = FramePath(sequence, camera, frame);
  GrayImage mask = ReadImageGray(path);
  const Camera& cam = rig_.cameras[camera];
  if (mask.width != cam.width || mask.height != cam.height)
    MARKERLESS_THROW(InvalidInputError,
                     "{}: camera {}: ground-truth mask {} is {}x{}, the "
                     "calibration says {}x{}",
                     CapturePrefix(dir_), cam.name, path.string(), mask.width, mask.height,
                     cam.width, cam.height);
  return mask;
}

std::optional<GroundTruthJoints> Capture::ReadGroundTruthJoints() const {
  if (manifest_.ground_truth_joints.empty()) return std::nullopt;
  return markerless::ReadGroundTruthJoints(dir_ / manifest_.ground_truth_joints);
}

}  // namespace markerless
