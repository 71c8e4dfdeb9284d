// The result folder of `markerless track`, read by `markerless eval` and `markerless overlay`.
//
//   RESULT/result.json   {"format": "markerless-tracking-result", "format_version": 1,
//                         "complete": true|false, "capture": "<path relative to RESULT>", "first_frame": f0,
//                         "frame_count": n, "frame_rate_hz": r, "body": "body.glb",
//                         "state": "state.csv", "joints": "joints.json", "joints_csv": "joints.csv",
//                         "motion_bvh": "motion.bvh", "motion_asf": "motion.asf" | "",
//                         "motion_amc": "motion.amc" | "", "log": "log.csv",
//                         "world_up": [x, y, z], "motion_gltf": "motion.glb" | "",
//                         "joints_trc": "joints.trc" | "", "joints_c3d": "joints.c3d" | "",
//                         "options": {...}, "provenance": {"key": "string", ...}}
//                        (format_version 2 added world_up and the three exports; version 1 files,
//                        without them, are still read)
//   RESULT/body.glb      the tracker's body (io/body_file.h): skeleton + skin + DOF layout
//   RESULT/state.csv     header "frame,<dof names>", then one row per tracked frame: the capture
//                        frame index, then the state (radians / metres, shortest exact text)
//   RESULT/joints.json   the 15 HumanEva joints per tracked frame (io/capture.h GroundTruthJoints;
//                        its frame k is capture frame first_frame + k), metres, world frame
//   RESULT/joints.csv    the same as CSV
//   RESULT/motion.bvh    the body skeleton's motion (io/bvh.h WriteBvh, centimetres)
//   RESULT/motion.asf/.amc  the same as ASF/AMC (io/motion_io.h MakeAsfWritable), "" when the
//                        skeleton cannot be written as ASF
//   RESULT/motion.glb    the body with the tracked animation, Y up (io/result_exports.h)
//   RESULT/joints.trc/.c3d  the 15 joints for OpenSim / C3D tools, mm (io/result_exports.h)
//   RESULT/log.csv       frame,energy,best_energy,silhouette,contour,views,evaluations,seconds,
//                        lost,ess_layer1..M,lambda_layer1..M
//
// Tracked frames are consecutive capture frames first_frame .. first_frame + frame_count - 1.
// "complete" is false when tracking stopped early with an error: the files then hold the frames
// tracked before it (frame_count of them).
#pragma once

#include <Eigen/Core>

#include <array>
#include <limits>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "markerless/body/body_model.h"
#include "markerless/io/capture.h"

namespace markerless {

inline constexpr std::string_view kTrackingResultFormatName = "markerless-tracking-result";
inline constexpr int kTrackingResultFormatVersion = 2;
inline constexpr std::string_view kTrackingResultFile = "result.json";

// result.json. File names are relative to dir ("" = not written).
struct TrackingResultInfo {
  std::filesystem::path dir;      // the result folder (where it was read from or written to)
  std::filesystem::path capture;  // the tracked capture (absolute when written by track)
  int first_frame = 0;            // capture frame index of the first tracked frame, >= 0
  int frame_count = 0;            // tracked frames, >= 0
  double frame_rate_hz = 0;       // the capture's rate [Hz], > 0
  bool complete = true;           // false: tracking stopped early with an error
  std::string body_file = "body.glb";
  std::string state_file = "state.csv";
  std::string joints_file = "joints.json";
  std::string joints_csv_file = "joints.csv";
  std::string motion_bvh = "motion.bvh";
  std::string motion_asf = "motion.asf";
  std::string motion_amc = "motion.amc";
  std::string log_file = "log.csv";
  // The capture's world_up (io/capture.h); the exports below need it and are "" without it.
  std::optional<Eigen::Vector3d> world_up;
  std::string motion_gltf = "motion.glb";  // io/result_exports.h
  std::string joints_trc = "joints.trc";
  std::string joints_c3d = "joints.c3d";
  std::string options_json = "{}";  // the "options" object (tracker settings) as JSON text
  std::map<std::string, std::string> provenance;  // command line, version, seed, ...

  // dir / file, or "" when file is "".
  std::filesystem::path Path(const std::string& file) const;
};

// One row of log.csv: what tracking one frame did.
// The body parts of log.csv's off_<part> columns, in order.
inline constexpr std::array<const char*, 5> kLogPartNames = {"torso", "left_arm", "right_arm",
                                                             "left_leg", "right_leg"};

struct TrackingLogRow {
  int frame = 0;                // capture frame index
  double energy = 0;            // E of the estimate
  double best_energy = 0;       // E of the best particle of the last layer
  double silhouette = 0;        // silhouette term of the estimate (mean over views)
  double contour = 0;           // contour term of the estimate (mean over views, unweighted)
  int views = 0;                // usable views
  int evaluations = 0;          // likelihood evaluations spent
  double seconds = 0;           // wall time of the frame [s]
  bool lost = false;            // the tracker flagged tracking as lost at this frame
  // Per-part diagnosis of the estimate (track/part_diagnostics.h), NaN when the frame was not
  // diagnosed (recovery off, or a log written before these columns existed): the unexplained
  // foreground share and, per part in kLogPartNames order, the share of its pixels on background.
  double unexplained = std::numeric_limits<double>::quiet_NaN();
  std::array<double, 5> off_silhouette = {
      std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
      std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
      std::numeric_limits<double>::quiet_NaN()};
  std::string suspect;          // suspect parts joined by '+' ("missing": unexplained foreground)
  std::string recovered;        // parts (or "heading") a recovery search re-found, joined by '+'
  int recovery_evaluations = 0;  // of `evaluations`, those spent by recovery searches
  std::vector<double> ess;      // effective sample size per layer (layer 1 first)
  std::vector<double> lambda;   // annealing exponent per layer
};

struct TrackingResult {
  TrackingResultInfo info;
  BodyModel body;
  std::vector<int> frames;              // capture frame indices, first_frame + k
  std::vector<Eigen::VectorXd> states;  // one per frame, body.layout.Size() values
  GroundTruthJoints joints;             // the 15 evaluation joints per frame
  std::vector<TrackingLogRow> log;      // one per frame (may be empty when writing)
};

// The 15 evaluation joints (body/joint_map.h order and names) of each state, at frame_rate_hz.
GroundTruthJoints TrackedJoints(const BodyModel& body, const std::vector<Eigen::VectorXd>& states,
                                double frame_rate_hz);

// Reads result.json only. IoError when it is missing; ParseError naming the file, the key (and
// its line) for malformed JSON, a wrong format / version, missing keys, wrong types, bad values.
TrackingResultInfo ReadTrackingResultInfo(const std::filesystem::path& result_dir);

// Reads result.json, body.glb, state.csv, joints.json and log.csv (when named). ParseError
// naming the file and line for a state.csv whose columns differ from the body layout's DOF names,
// whose frames are not first_frame, first_frame + 1, ..., whose row count differs from
// frame_count, or with a non-numeric / non-finite value; also when joints.json's frame count or
// joint names disagree.
TrackingResult ReadTrackingResult(const std::filesystem::path& result_dir);

// Writes every file of the folder `dir` (which must exist; the command stages it) from
// `result`: result.info gives the names, first_frame, rate, complete flag, options and
// provenance (info.dir and info.frame_count are taken from dir and states.size()); result.frames
// must be first_frame + k; result.joints is computed with TrackedJoints when it has no frames.
// motion_asf / motion_amc are written as "" when the skeleton cannot be made ASF-writable; the
// exports (motion_gltf, joints_trc, joints_c3d) as "" without world_up or frames.
// InvalidInputError for inconsistent sizes or non-finite states. Each file is written atomically.
void WriteTrackingResult(const std::filesystem::path& dir, const TrackingResult& result);

// state.csv and log.csv alone (used by WriteTrackingResult and for pose files).
// ReadStateCsv: ParseError naming file and line unless the header is "frame,<layout DOF names in
// layout order>" and every row has a frame index (integer >= 0) and finite values.
void ReadStateCsv(const std::filesystem::path& path, const DofLayout& layout,
                  std::vector<int>* frames, std::vector<Eigen::VectorXd>* states);
void WriteStateCsv(const std::filesystem::path& path, const DofLayout& layout,
                   const std::vector<int>& frames, const std::vector<Eigen::VectorXd>& states);
void WriteTrackingLog(const std::filesystem::path& path, const std::vector<TrackingLogRow>& log);
std::vector<TrackingLogRow> ReadTrackingLog(const std::filesystem::path& path);

}  // namespace markerless
