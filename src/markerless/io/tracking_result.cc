#include "markerless/io/tracking_result.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <ostream>
#include <string_view>

#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/io/body_file.h"
#include "markerless/io/bvh.h"
#include "markerless/io/json_reader.h"
#include "markerless/io/motion_io.h"
#include "markerless/io/result_exports.h"
#include "markerless/io/text_reader.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"

namespace markerless {

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {


// A file name relative to the result folder: no absolute path, no "..".
std::string FileName(const JsonReader& file, const Json& value, const std::string& key,
                     bool may_be_empty) {
  std::string name = file.String(value, key);
  if (name.empty()) {
    if (!may_be_empty) file.Fail(key, "is empty");
    return name;
  }
  const fs::path path(name);
  if (path.is_absolute())
    file.Fail(key, fmt::format("'{}' must be relative to the result folder", name));
  for (const fs::path& part : path)
    if (part == "..") file.Fail(key, fmt::format("'{}' must not leave the result folder", name));
  return name;
}

// A finite double from a CSV field, else ParseError naming the column and the text.
double CsvNumber(const TextReader& reader, std::string_view field, std::string_view column) {
  return reader.ParseNumber(field, fmt::format("column '{}'", column));
}

int CsvInteger(const TextReader& reader, std::string_view field, std::string_view column) {
  int value = 0;
  const auto [end, error] = std::from_chars(field.data(), field.data() + field.size(), value);
  if (error != std::errc() || end != field.data() + field.size())
    reader.Fail(fmt::format("column '{}': '{}' is not an integer", column, field));
  return value;
}

void CheckFramesConsecutive(const std::vector<int>& frames, int first_frame, const std::string& what) {
  for (std::size_t k = 0; k < frames.size(); ++k)
    MARKERLESS_CHECK(frames[k] == first_frame + static_cast<int>(k),
                     "{}: frame {} is {}, expected {} (frames are consecutive from first_frame {})",
                     what, k, frames[k], first_frame + static_cast<int>(k), first_frame);
}

}  // namespace

fs::path TrackingResultInfo::Path(const std::string& file) const {
  return file.empty() ? fs::path() : dir / file;
}

GroundTruthJoints TrackedJoints(const BodyModel& body, const std::vector<Eigen::VectorXd>& states,
                                double frame_rate_hz) {
  GroundTruthJoints joints;
  for (int i = 0; i < kNumEvalJoints; ++i)
    joints.joint_names.emplace_back(EvalJointName(static_cast<EvalJoint>(i)));
  joints.frame_rate_hz = frame_rate_hz;
  const EvalJointSet set = MakeEvalJointSet(body.skeleton);
  JointTransforms world_from_joint;
  Eigen::VectorXd frame;
  joints.positions.reserve(states.size());
  for (const Eigen::VectorXd& state : states) {
    MARKERLESS_CHECK(state.size() == body.layout.Size(), "state of {} values for a layout of {}",
                     state.size(), body.layout.Size());
    body.layout.FrameFromState(state, &frame);
    ComputeJointTransforms(body.skeleton, frame, &world_from_joint);
    const auto points = EvalJointPositions(set, world_from_joint);
    joints.positions.emplace_back(points.begin(), points.end());
  }
  return joints;
}

// --- state.csv / log.csv ------------------------------------------------------------------------

void WriteStateCsv(const fs::path& path, const DofLayout& layout, const std::vector<int>& frames,
                   const std::vector<Eigen::VectorXd>& states) {
  MARKERLESS_CHECK(frames.size() == states.size(), "{}: {} frame indices for {} states",
                   path.string(), frames.size(), states.size());
  for (const StateDof& dof : layout.dofs)
    MARKERLESS_CHECK(!dof.name.empty() && dof.name.find_first_of(",\n\r") == std::string::npos,
                     "{}: DOF name '{}' is empty or has a comma", path.string(), dof.name);
  for (std::size_t k = 0; k < states.size(); ++k) {
    MARKERLESS_CHECK(states[k].size() == layout.Size(), "{}: state {} has {} values, layout {}",
                     path.string(), k, states[k].size(), layout.Size());
    MARKERLESS_CHECK(states[k].allFinite(), "{}: state of frame {} is not finite", path.string(),
                     frames[k]);
  }
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "frame";
    for (const StateDof& dof : layout.dofs) out << ',' << dof.name;
    out << '\n';
    std::string line;
    for (std::size_t k = 0; k < states.size(); ++k) {
      line = fmt::format("{}", frames[k]);
      // fmt's "{}" is the shortest text that reads back to the same double.
      for (Eigen::Index i = 0; i < states[k].size(); ++i) line += fmt::format(",{}", states[k][i]);
      out << line << '\n';
    }
  });
}

void ReadStateCsv(const fs::path& path, const DofLayout& layout, std::vector<int>* frames,
                  std::vector<Eigen::VectorXd>* states) {
  TextReader reader(ReadFileToString(path), path.string());
  frames->clear();
  states->clear();
  bool have_header = false;
  while (reader.NextLine("#")) {
    const std::vector<std::string_view> fields = SplitCsvLine(reader.line());
    if (!have_header) {
      if (fields.size() != static_cast<std::size_t>(layout.Size()) + 1)
        reader.Fail(fmt::format("header has {} columns; expected frame + the body's {} DOFs",
                                fields.size(), layout.Size()));
      if (fields[0] != "frame")
        reader.Fail(fmt::format("header must start with 'frame', found '{}'", fields[0]));
      for (int i = 0; i < layout.Size(); ++i)
        if (fields[i + 1] != layout.dofs[i].name)
          reader.Fail(fmt::format("column {}: expected DOF '{}' (the body's layout), found '{}'",
                                  i + 2, layout.dofs[i].name, fields[i + 1]));
      have_header = true;
      continue;
    }
    if (fields.size() != static_cast<std::size_t>(layout.Size()) + 1)
      reader.Fail(fmt::format("expected {} values (frame + {} DOFs), found {}", layout.Size() + 1,
                              layout.Size(), fields.size()));
    const int frame = CsvInteger(reader, fields[0], "frame");
    if (frame < 0) reader.Fail(fmt::format("column 'frame': {} is negative", frame));
    Eigen::VectorXd state(layout.Size());
    for (int i = 0; i < layout.Size(); ++i)
      state[i] = CsvNumber(reader, fields[i + 1], layout.dofs[i].name);
    frames->push_back(frame);
    states->push_back(std::move(state));
  }
  if (!have_header) throw ParseError(path.string(), 0, "no header line 'frame,<dof names>'");
}

void WriteTrackingLog(const fs::path& path, const std::vector<TrackingLogRow>& log) {
  std::size_t layers = 0;
  for (const TrackingLogRow& row : log) layers = std::max({layers, row.ess.size(), row.lambda.size()});
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "frame,energy,best_energy,silhouette,contour,views,evaluations,seconds,lost";
    out << ",unexplained";
    for (const char* part : kLogPartNames) out << ",off_" << part;
    out << ",suspect,recovered,recovery_evaluations";
    for (std::size_t m = 0; m < layers; ++m) out << ",ess_layer" << m + 1;
    for (std::size_t m = 0; m < layers; ++m) out << ",lambda_layer" << m + 1;
    out << '\n';
    std::string line;
    for (const TrackingLogRow& row : log) {
      line = fmt::format("{},{},{},{},{},{},{},{},{}", row.frame, row.energy, row.best_energy,
                         row.silhouette, row.contour, row.views, row.evaluations, row.seconds,
                         row.lost ? 1 : 0);
      // NaN (not diagnosed) is an empty cell.
      const auto number = [](double value) {
        return std::isnan(value) ? std::string(",") : fmt::format(",{}", value);
      };
      line += number(row.unexplained);
      for (const double off : row.off_silhouette) line += number(off);
      for (const std::string* flags : {&row.suspect, &row.recovered})
        MARKERLESS_CHECK(flags->find_first_of(",\n\r\"") == std::string::npos,
                         "{}: log flags '{}' of frame {} hold a comma or quote", path.string(),
                         *flags, row.frame);
      line += fmt::format(",{},{},{}", row.suspect, row.recovered, row.recovery_evaluations);
      // Rows with fewer layers (none: a frame not annealed) leave the extra cells empty.
      for (std::size_t m = 0; m < layers; ++m)
        line += m < row.ess.size() ? fmt::format(",{}", row.ess[m]) : std::string(",");
      for (std::size_t m = 0; m < layers; ++m)
        line += m < row.lambda.size() ? fmt::format(",{}", row.lambda[m]) : std::string(",");
      out << line << '\n';
    }
  });
}

std::vector<TrackingLogRow> ReadTrackingLog(const fs::path& path) {
  TextReader reader(ReadFileToString(path), path.string());
  // Logs written before the diagnosis columns existed have only the first 9 fixed columns.
  static const std::vector<std::string_view> kBase = {
      "frame", "energy", "best_energy", "silhouette", "contour",
      "views", "evaluations", "seconds", "lost"};
  static const std::vector<std::string_view> kWithDiagnosis = [] {
    std::vector<std::string_view> columns = kBase;
    columns.push_back("unexplained");
    for (const std::string_view part :
         {"off_torso", "off_left_arm", "off_right_arm", "off_left_leg", "off_right_leg"})
      columns.push_back(part);
    for (const std::string_view column : {"suspect", "recovered", "recovery_evaluations"})
      columns.push_back(column);
    return columns;
  }();
  std::vector<std::string_view> kFixed = kBase;
  std::vector<TrackingLogRow> log;
  std::vector<std::string> header;
  std::size_t layers = 0;
  bool diagnosis = false;
  while (reader.NextLine("#")) {
    const std::vector<std::string_view> fields = SplitCsvLine(reader.line());
    if (header.empty()) {
      diagnosis = fields.size() > kBase.size() && fields[kBase.size()] == "unexplained";
      if (diagnosis) kFixed = kWithDiagnosis;
      if (fields.size() < kFixed.size() || (fields.size() - kFixed.size()) % 2 != 0)
        reader.Fail(fmt::format("header has {} columns; expected {} plus ess and lambda per layer",
                                fields.size(), kFixed.size()));
      layers = (fields.size() - kFixed.size()) / 2;
      for (std::size_t c = 0; c < fields.size(); ++c) {
        const std::string expected =
            c < kFixed.size()            ? std::string(kFixed[c])
            : c < kFixed.size() + layers ? fmt::format("ess_layer{}", c - kFixed.size() + 1)
                                         : fmt::format("lambda_layer{}", c - kFixed.size() - layers + 1);
        if (fields[c] != expected)
          reader.Fail(fmt::format("column {}: expected '{}', found '{}'", c + 1, expected, fields[c]));
        header.push_back(expected);
      }
      continue;
    }
    if (fields.size() != header.size())
      reader.Fail(fmt::format("expected {} values, found {}", header.size(), fields.size()));
    TrackingLogRow row;
    row.frame = CsvInteger(reader, fields[0], "frame");
    row.energy = CsvNumber(reader, fields[1], "energy");
    row.best_energy = CsvNumber(reader, fields[2], "best_energy");
    row.silhouette = CsvNumber(reader, fields[3], "silhouette");
    row.contour = CsvNumber(reader, fields[4], "contour");
    row.views = CsvInteger(reader, fields[5], "views");
    row.evaluations = CsvInteger(reader, fields[6], "evaluations");
    row.seconds = CsvNumber(reader, fields[7], "seconds");
    const int lost = CsvInteger(reader, fields[8], "lost");
    if (lost != 0 && lost != 1) reader.Fail(fmt::format("column 'lost': {} is not 0 or 1", lost));
    row.lost = lost == 1;
    if (diagnosis) {
      const auto optional_number = [&](std::size_t c) {
        return fields[c].empty() ? std::numeric_limits<double>::quiet_NaN()
                                 : CsvNumber(reader, fields[c], header[c]);
      };
      row.unexplained = optional_number(9);
      for (std::size_t p = 0; p < row.off_silhouette.size(); ++p)
        row.off_silhouette[p] = optional_number(10 + p);
      row.suspect = std::string(fields[15]);
      row.recovered = std::string(fields[16]);
      row.recovery_evaluations = CsvInteger(reader, fields[17], "recovery_evaluations");
      if (row.recovery_evaluations < 0 || row.recovery_evaluations > row.evaluations)
        reader.Fail(fmt::format("column 'recovery_evaluations': {} outside [0, evaluations {}]",
                                row.recovery_evaluations, row.evaluations));
    }
    for (std::size_t m = 0; m < layers; ++m) {
      const std::string_view ess = fields[kFixed.size() + m];
      const std::string_view lambda = fields[kFixed.size() + layers + m];
      if (ess.empty() != lambda.empty())
        reader.Fail(fmt::format("layer {}: ess and lambda must both be given or both empty", m + 1));
      if (ess.empty()) continue;
      if (row.ess.size() != m) reader.Fail(fmt::format("layer {} given after an empty layer", m + 1));
      row.ess.push_back(CsvNumber(reader, ess, header[kFixed.size() + m]));
      row.lambda.push_back(CsvNumber(reader, lambda, header[kFixed.size() + layers + m]));
    }
    log.push_back(std::move(row));
  }
  if (header.empty()) throw ParseError(path.string(), 0, "no header line 'frame,energy,...'");
  return log;
}

// --- result.json ----------------------------------------------------------------------------------

TrackingResultInfo ReadTrackingResultInfo(const fs::path& result_dir) {
  const fs::path path = result_dir / kTrackingResultFile;
  if (!fs::exists(path))
    MARKERLESS_THROW(IoError, "{} is not a tracking result: {} is missing", result_dir.string(),
                     path.string());
  const JsonReader file(path, ReadFileToString(path));
  const Json root = file.Parse();
  file.Object(root, "(top level)");
  file.CheckKeys(root, "",
                 {"format", "format_version", "complete", "capture", "first_frame", "frame_count",
                  "frame_rate_hz", "body", "state", "joints", "joints_csv", "motion_bvh",
                  "motion_asf", "motion_amc", "log", "world_up", "motion_gltf", "joints_trc",
                  "joints_c3d", "options", "provenance"});
  const std::string format = file.String(file.Required(root, "", "format"), "format");
  if (format != kTrackingResultFormatName)
    file.Fail("format", fmt::format("'{}' is not \"{}\"", format, kTrackingResultFormatName));
  const int version = file.Integer(file.Required(root, "", "format_version"), "format_version");
  if (version < 1 || version > kTrackingResultFormatVersion)
    file.Fail("format_version", fmt::format("unsupported version {} (this build reads 1..{})",
                                            version, kTrackingResultFormatVersion));
  TrackingResultInfo info;
  info.dir = result_dir;
  info.complete = root.contains("complete") ? file.Bool(root["complete"], "complete") : true;
  info.capture = file.String(file.Required(root, "", "capture"), "capture");
  // Written relative to the result folder (so that a report moved as a whole still points at its
  // capture); absolute paths are kept as they are.
  if (info.capture.is_relative()) info.capture = (result_dir / info.capture).lexically_normal();
  info.first_frame = file.Integer(file.Required(root, "", "first_frame"), "first_frame");
  if (info.first_frame < 0) file.Fail("first_frame", fmt::format("{} is negative", info.first_frame));
  info.frame_count = file.Integer(file.Required(root, "", "frame_count"), "frame_count");
  if (info.frame_count < 0) file.Fail("frame_count", fmt::format("{} is negative", info.frame_count));
  info.frame_rate_hz = file.Number(file.Required(root, "", "frame_rate_hz"), "frame_rate_hz");
  if (info.frame_rate_hz <= 0)
    file.Fail("frame_rate_hz", fmt::format("{} is not positive", info.frame_rate_hz));
  info.body_file = FileName(file, file.Required(root, "", "body"), "body", false);
  info.state_file = FileName(file, file.Required(root, "", "state"), "state", false);
  info.joints_file = FileName(file, file.Required(root, "", "joints"), "joints", false);
  info.joints_csv_file =
      root.contains("joints_csv") ? FileName(file, root["joints_csv"], "joints_csv", true) : "";
  info.motion_bvh = FileName(file, file.Required(root, "", "motion_bvh"), "motion_bvh", true);
  info.motion_asf = FileName(file, file.Required(root, "", "motion_asf"), "motion_asf", true);
  info.motion_amc = FileName(file, file.Required(root, "", "motion_amc"), "motion_amc", true);
  if (info.motion_asf.empty() != info.motion_amc.empty())
    file.Fail("motion_amc", "motion_asf and motion_amc must both be given or both be \"\"");
  info.log_file = FileName(file, file.Required(root, "", "log"), "log", true);
  if (root.contains("world_up")) {
    const Json& up = root["world_up"];
    if (!up.is_array() || up.size() != 3)
      file.Fail("world_up", "must be an array of 3 numbers");
    Eigen::Vector3d world_up;
    for (int a = 0; a < 3; ++a) world_up[a] = file.Number(up[a], "world_up");
    if (!world_up.allFinite() || world_up.norm() == 0.0)
      file.Fail("world_up", "must be a finite non-zero vector");
    info.world_up = world_up;
  }
  // Version 1 results have no exports; "" reads as not written.
  info.motion_gltf =
      root.contains("motion_gltf") ? FileName(file, root["motion_gltf"], "motion_gltf", true) : "";
  info.joints_trc =
      root.contains("joints_trc") ? FileName(file, root["joints_trc"], "joints_trc", true) : "";
  info.joints_c3d =
      root.contains("joints_c3d") ? FileName(file, root["joints_c3d"], "joints_c3d", true) : "";
  if (root.contains("options")) {
    info.options_json = file.Object(root["options"], "options").dump();
  }
  if (root.contains("provenance")) {
    const Json& provenance = file.Object(root["provenance"], "provenance");
    for (const auto& [key, value] : provenance.items())
      info.provenance[key] = file.String(value, "provenance." + key);
  }
  return info;
}

TrackingResult ReadTrackingResult(const fs::path& result_dir) {
  TrackingResult result;
  result.info = ReadTrackingResultInfo(result_dir);
  const TrackingResultInfo& info = result.info;
  result.body = LoadBody(info.Path(info.body_file));
  const fs::path state_path = info.Path(info.state_file);
  ReadStateCsv(state_path, result.body.layout, &result.frames, &result.states);
  if (static_cast<int>(result.states.size()) != info.frame_count)
    throw ParseError(state_path.string(), 0,
                     fmt::format("{} state rows, but result.json has frame_count {}",
                                 result.states.size(), info.frame_count));
  for (std::size_t k = 0; k < result.frames.size(); ++k)
    if (result.frames[k] != info.first_frame + static_cast<int>(k))
      throw ParseError(state_path.string(), k + 2,
                       fmt::format("frame {} where {} was expected (first_frame {} + {})",
                                   result.frames[k], info.first_frame + static_cast<int>(k),
                                   info.first_frame, k));
  const fs::path joints_path = info.Path(info.joints_file);
  // GroundTruthJoints files need at least one frame; a result that failed at its first frame
  // has none to read.
  result.joints = info.frame_count == 0 ? TrackedJoints(result.body, {}, info.frame_rate_hz)
                                        : ReadGroundTruthJoints(joints_path);
  if (result.joints.NumFrames() != info.frame_count)
    throw ParseError(joints_path.string(), 0,
                     fmt::format("{} frames, but result.json has frame_count {}",
                                 result.joints.NumFrames(), info.frame_count));
  if (!info.log_file.empty()) {
    const fs::path log_path = info.Path(info.log_file);
    result.log = ReadTrackingLog(log_path);
    if (static_cast<int>(result.log.size()) != info.frame_count)
      throw ParseError(log_path.string(), 0,
                       fmt::format("{} rows, but result.json has frame_count {}", result.log.size(),
                                   info.frame_count));
  }
  return result;
}

void WriteTrackingResult(const fs::path& dir, const TrackingResult& result) {
  const TrackingResultInfo& info = result.info;
  MARKERLESS_CHECK(fs::is_directory(dir), "result folder {} does not exist", dir.string());
  MARKERLESS_CHECK(info.first_frame >= 0, "first_frame {} is negative", info.first_frame);
  MARKERLESS_CHECK(std::isfinite(info.frame_rate_hz) && info.frame_rate_hz > 0,
                   "frame rate {} is not positive", info.frame_rate_hz);
  MARKERLESS_CHECK(!info.body_file.empty() && !info.state_file.empty() && !info.joints_file.empty(),
                   "the body, state and joints file names must be given");
  MARKERLESS_CHECK(result.frames.size() == result.states.size(), "{} frame indices for {} states",
                   result.frames.size(), result.states.size());
  CheckFramesConsecutive(result.frames, info.first_frame, "tracking result");
  MARKERLESS_CHECK(result.log.empty() || result.log.size() == result.states.size(),
                   "{} log rows for {} states", result.log.size(), result.states.size());
  nlohmann::ordered_json options = nlohmann::ordered_json::object();
  try {
    options = nlohmann::ordered_json::parse(info.options_json.empty() ? std::string("{}") : info.options_json);
  } catch (const Json::exception& error) {
    MARKERLESS_THROW(InvalidInputError, "tracking result options are not JSON: {}", error.what());
  }
  MARKERLESS_CHECK(options.is_object(), "tracking result options must be a JSON object");
  const int n = static_cast<int>(result.states.size());

  GroundTruthJoints computed;
  const GroundTruthJoints* joints = &result.joints;
  if (result.joints.NumFrames() == 0) {
    computed = TrackedJoints(result.body, result.states, info.frame_rate_hz);
    joints = &computed;
  }
  MARKERLESS_CHECK(joints->NumFrames() == n, "{} joint frames for {} states", joints->NumFrames(), n);

  SaveBody(dir / info.body_file, result.body);
  WriteStateCsv(dir / info.state_file, result.body.layout, result.frames, result.states);
  WriteGroundTruthJoints(dir / info.joints_file, *joints);
  if (!info.joints_csv_file.empty()) WriteGroundTruthJoints(dir / info.joints_csv_file, *joints);

  Motion motion;
  motion.frame_time = 1.0 / info.frame_rate_hz;
  motion.frames.resize(n, result.body.skeleton.NumChannels());
  Eigen::VectorXd frame;
  for (int k = 0; k < n; ++k) {
    result.body.layout.FrameFromState(result.states[k], &frame);
    motion.frames.row(k) = frame.transpose();
  }
  std::string motion_bvh = info.motion_bvh, motion_asf = info.motion_asf, motion_amc = info.motion_amc;
  // BVH and AMC need at least one frame; an empty result (failed at the first frame) has none.
  if (n == 0) {
    motion_bvh.clear();
    motion_asf.clear();
    motion_amc.clear();
  }
  if (!motion_bvh.empty()) WriteBvh(dir / motion_bvh, result.body.skeleton, motion);
  if (!motion_asf.empty() && !motion_amc.empty()) {
    try {
      const SkeletonMotion writable = MakeAsfWritable(result.body.skeleton, motion);
      WriteAsf(dir / motion_asf, writable.skeleton);
      WriteAmc(dir / motion_amc, writable.skeleton, writable.motion);
    } catch (const InvalidInputError&) {
      // The skeleton cannot be held by ASF (e.g. joint names with spaces): BVH only.
      fs::remove(dir / motion_asf);
      motion_asf.clear();
      motion_amc.clear();
    }
  } else {
    motion_asf.clear();
    motion_amc.clear();
  }
  std::string log_file = info.log_file;
  if (!log_file.empty()) WriteTrackingLog(dir / log_file, result.log);

  // Exports for other tools (cheap: one pass over the frames each).
  std::string motion_gltf = info.motion_gltf, joints_trc = info.joints_trc,
              joints_c3d = info.joints_c3d;
  if (n == 0 || !info.world_up) {
    motion_gltf.clear();
    joints_trc.clear();
    joints_c3d.clear();
  }
  // An export a format cannot hold (e.g. C3D beyond 65535 frames) is left out ("" in
  // result.json), never the reason a run's other files are lost.
  for (auto [name, format] : {std::pair{&motion_gltf, ExportFormat::kGltf},
                              {&joints_trc, ExportFormat::kTrc}, {&joints_c3d, ExportFormat::kC3d}}) {
    if (name->empty()) continue;
    try {
      WriteResultExport(dir / *name, format, result, *joints, *info.world_up);
    } catch (const InvalidInputError&) {
      name->clear();
    }
  }

  nlohmann::ordered_json root;  // keys in the documented order
  root["format"] = kTrackingResultFormatName;
  root["format_version"] = kTrackingResultFormatVersion;
  root["complete"] = info.complete;
  // The capture relative to the result folder when both are on one tree (see the reader). The
  // folder written may be a staging sibling "RESULT.partial" of RESULT: same depth, same path.
  std::string capture_text = info.capture.string();
  if (info.capture.is_absolute()) {
    // Lexical (no symlink resolution), as the reader joins it back lexically.
    const std::filesystem::path relative = info.capture.lexically_normal().lexically_relative(
        std::filesystem::absolute(dir).lexically_normal());
    if (!relative.empty()) capture_text = relative.string();
  }
  root["capture"] = capture_text;
  root["first_frame"] = info.first_frame;
  root["frame_count"] = n;
  root["frame_rate_hz"] = info.frame_rate_hz;
  root["body"] = info.body_file;
  root["state"] = info.state_file;
  root["joints"] = info.joints_file;
  root["joints_csv"] = info.joints_csv_file;
  root["motion_bvh"] = motion_bvh;
  root["motion_asf"] = motion_asf;
  root["motion_amc"] = motion_amc;
  root["log"] = log_file;
  if (info.world_up)
    root["world_up"] = {info.world_up->x(), info.world_up->y(), info.world_up->z()};
  root["motion_gltf"] = motion_gltf;
  root["joints_trc"] = joints_trc;
  root["joints_c3d"] = joints_c3d;
  root["options"] = options;
  root["provenance"] = info.provenance;
  const std::string text = root.dump(2) + "\n";
  WriteFileAtomically(dir / kTrackingResultFile, [&](std::ostream& out) { out << text; });
}

}  // namespace markerless
