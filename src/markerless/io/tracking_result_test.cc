#include "markerless/io/tracking_result.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "markerless/body/humanoid.h"
#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/io/asf_amc.h"
#include "markerless/io/body_source.h"
#include "markerless/io/bvh.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/random.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;

const BodyModel& SampleBody() {
  static const BodyModel body = BuildBody(MakeSampleHumanoid(), "cylinders");
  return body;
}

// States drawn within the layout's limits (unbounded: +-0.5), with awkward doubles.
std::vector<Eigen::VectorXd> RandomStates(const DofLayout& layout, int count, std::uint64_t seed) {
  RandomStream random(seed, 0);
  std::vector<Eigen::VectorXd> states;
  for (int k = 0; k < count; ++k) {
    Eigen::VectorXd state(layout.Size());
    for (int i = 0; i < layout.Size(); ++i) {
      const ChannelLimits& limits = layout.dofs[i].limits;
      const double low = std::isfinite(limits.lower) ? limits.lower : -0.5;
      const double high = std::isfinite(limits.upper) ? limits.upper : 0.5;
      state[i] = random.Uniform(low, high);
    }
    states.push_back(state);
  }
  return states;
}

TrackingResult MakeResult(int first_frame, int count) {
  TrackingResult result;
  result.info.capture = "/data/some capture";
  result.info.first_frame = first_frame;
  result.info.frame_rate_hz = 60;
  result.info.complete = true;
  result.info.options_json = R"({"particles": 30, "layers": 3, "temporal": "zero"})";
  result.info.provenance = {{"command_line", "markerless track x --body cylinders"}, {"seed", "7"}};
  result.body = SampleBody();
  result.states = RandomStates(result.body.layout, count, 11);
  for (int k = 0; k < count; ++k) {
    result.frames.push_back(first_frame + k);
    TrackingLogRow row;
    row.frame = first_frame + k;
    row.energy = 0.1 + 0.01 * k;
    row.best_energy = 0.09 + 0.01 * k;
    row.silhouette = 0.07;
    row.contour = 0.06 + 1e-17;
    row.views = 4;
    row.evaluations = 90;
    row.seconds = 0.123456789;
    row.lost = k == 1;
    row.ess = {15.0, 14.9, 1.0 / 3.0};
    row.lambda = {2.5, 7.25, 1e-300};
    if (k > 0) {  // frame 0 not diagnosed (NaN, empty cells)
      row.unexplained = 0.05 * k;
      row.off_silhouette = {0.01, 0.2 + 1e-16, 0.0, 0.5, 1.0};
      row.suspect = k == 1 ? "left_arm+missing" : "";
      row.recovered = k == 1 ? "heading+left_arm" : "";
      row.recovery_evaluations = k == 1 ? 40 : 0;
    }
    result.log.push_back(row);
  }
  return result;
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string ReplaceFirst(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(TrackingResultTest, RoundTripThroughFolder) {
  const fs::path dir = testing::MakeTempDir();
  const TrackingResult written = MakeResult(5, 4);
  WriteTrackingResult(dir, written);
  for (const char* name : {"result.json", "body.glb", "state.csv", "joints.json", "joints.csv",
                           "motion.bvh", "motion.asf", "motion.amc", "log.csv"})
    EXPECT_TRUE(fs::exists(dir / name)) << name;

  const TrackingResult read = ReadTrackingResult(dir);
  EXPECT_EQ(read.info.dir, dir);
  EXPECT_EQ(read.info.capture, written.info.capture);
  EXPECT_EQ(read.info.first_frame, 5);
  EXPECT_EQ(read.info.frame_count, 4);
  EXPECT_EQ(read.info.frame_rate_hz, 60);
  EXPECT_TRUE(read.info.complete);
  EXPECT_EQ(read.info.motion_asf, "motion.asf");
  EXPECT_EQ(read.info.provenance, written.info.provenance);
  EXPECT_NE(read.info.options_json.find("\"particles\":30"), std::string::npos)
      << read.info.options_json;
  EXPECT_EQ(read.frames, written.frames);
  ASSERT_EQ(read.states.size(), written.states.size());
  for (std::size_t k = 0; k < read.states.size(); ++k)
    EXPECT_EQ(read.states[k], written.states[k]) << "state " << k << " not bit-exact";
  EXPECT_EQ(read.body.layout.dofs, written.body.layout.dofs);
  EXPECT_EQ(read.body.skeleton.NumJoints(), written.body.skeleton.NumJoints());

  // The joints are the forward kinematics of each state, bit-exact through the file.
  const GroundTruthJoints expected = TrackedJoints(written.body, written.states, 60);
  ASSERT_EQ(read.joints.NumFrames(), 4);
  EXPECT_EQ(read.joints.joint_names, expected.joint_names);
  EXPECT_EQ(read.joints.joint_names.front(), "pelvis");
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < kNumEvalJoints; ++j)
      EXPECT_EQ(read.joints.positions[k][j], expected.positions[k][j]);
  const GroundTruthJoints csv = ReadGroundTruthJoints(dir / "joints.csv");
  EXPECT_EQ(csv.positions, expected.positions);

  ASSERT_EQ(read.log.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(read.log[k].frame, written.log[k].frame);
    EXPECT_EQ(read.log[k].energy, written.log[k].energy);
    EXPECT_EQ(read.log[k].contour, written.log[k].contour);
    EXPECT_EQ(read.log[k].seconds, written.log[k].seconds);
    EXPECT_EQ(read.log[k].lost, written.log[k].lost);
    EXPECT_EQ(read.log[k].ess, written.log[k].ess);
    EXPECT_EQ(std::isnan(read.log[k].unexplained), k == 0);
    if (k > 0) {
      EXPECT_EQ(read.log[k].unexplained, written.log[k].unexplained);
    }
    for (int p = 0; p < 5; ++p) {
      if (k == 0)
        EXPECT_TRUE(std::isnan(read.log[k].off_silhouette[p]));
      else
        EXPECT_EQ(read.log[k].off_silhouette[p], written.log[k].off_silhouette[p]);
    }
    EXPECT_EQ(read.log[k].suspect, written.log[k].suspect);
    EXPECT_EQ(read.log[k].recovered, written.log[k].recovered);
    EXPECT_EQ(read.log[k].recovery_evaluations, written.log[k].recovery_evaluations);
    EXPECT_EQ(read.log[k].lambda, written.log[k].lambda);
  }
}

// Version 2 adds world_up and the exports; a version 1 result.json (without them) still reads.
TEST(TrackingResultTest, WorldUpAndExportsAndVersion1Files) {
  const fs::path dir = testing::MakeTempDir();
  TrackingResult written = MakeResult(0, 3);
  EXPECT_FALSE(written.info.world_up.has_value());
  WriteTrackingResult(dir, written);
  EXPECT_FALSE(fs::exists(dir / "motion.glb"));  // no up direction: no exports
  EXPECT_EQ(ReadTrackingResultInfo(dir).joints_trc, "");

  written.info.world_up = Eigen::Vector3d(0, 0, 1);
  WriteTrackingResult(dir, written);
  for (const char* name : {"motion.glb", "joints.trc", "joints.c3d"})
    EXPECT_TRUE(fs::exists(dir / name)) << name;
  const TrackingResultInfo info = ReadTrackingResultInfo(dir);
  ASSERT_TRUE(info.world_up.has_value());
  EXPECT_EQ(*info.world_up, Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(info.motion_gltf, "motion.glb");
  EXPECT_EQ(info.joints_c3d, "joints.c3d");

  const std::string version2 = ReadFileToString(dir / "result.json");
  std::string version1 = ReplaceFirst(version2, "\"format_version\": 2", "\"format_version\": 1");
  for (const char* key : {"world_up", "motion_gltf", "joints_trc", "joints_c3d"}) {
    const std::size_t at = version1.find(fmt::format("  \"{}\":", key));
    ASSERT_NE(at, std::string::npos) << key;
    const std::size_t end = version1.find('\n', version1.find(key == std::string("world_up") ? "]" : "\n", at) - 1);
    version1.erase(at, end + 1 - at);
  }
  WriteText(dir / "result.json", version1);
  const TrackingResult read = ReadTrackingResult(dir);
  EXPECT_FALSE(read.info.world_up.has_value()) << version1;
  EXPECT_EQ(read.info.motion_gltf, "");
  EXPECT_EQ(read.info.frame_count, 3);
}

// A log.csv written before the diagnosis columns existed still reads, undiagnosed.
TEST(TrackingResultTest, ReadsLogsWithoutDiagnosisColumns) {
  const fs::path dir = testing::MakeTempDir();
  WriteText(dir / "log.csv",
            "frame,energy,best_energy,silhouette,contour,views,evaluations,seconds,lost,"
            "ess_layer1,lambda_layer1\n"
            "3,0.1,0.09,0.07,0.06,4,90,0.5,1,15,2.5\n");
  const std::vector<TrackingLogRow> log = ReadTrackingLog(dir / "log.csv");
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log[0].frame, 3);
  EXPECT_TRUE(log[0].lost);
  EXPECT_TRUE(std::isnan(log[0].unexplained));
  EXPECT_TRUE(std::isnan(log[0].off_silhouette[1]));
  EXPECT_EQ(log[0].recovered, "");
  EXPECT_EQ(log[0].ess, std::vector<double>{15.0});
  EXPECT_EQ(log[0].lambda, std::vector<double>{2.5});
}

TEST(TrackingResultTest, MotionFilesReproduceTheTrackedJoints) {
  const fs::path dir = testing::MakeTempDir();
  const TrackingResult written = MakeResult(0, 3);
  WriteTrackingResult(dir, written);
  const BodyModel& body = written.body;
  Motion motion;
  motion.frames.resize(3, body.skeleton.NumChannels());
  for (int k = 0; k < 3; ++k) motion.frames.row(k) = body.layout.FrameFromState(written.states[k]).transpose();

  const BvhData bvh = ReadBvh(dir / "motion.bvh");
  ASSERT_EQ(bvh.motion.NumFrames(), 3);
  EXPECT_NEAR(bvh.motion.frame_time, 1.0 / 60, 1e-9);
  EXPECT_LT(MaxJointPositionDifference(body.skeleton, motion, bvh.skeleton, bvh.motion), 1e-5);

  const AsfData asf = ReadAsf(dir / "motion.asf");
  const Motion amc = ReadAmc(dir / "motion.amc", asf);
  ASSERT_EQ(amc.NumFrames(), 3);
  EXPECT_LT(MaxJointPositionDifference(body.skeleton, motion, asf.skeleton, amc), 1e-5);
}

TEST(TrackingResultTest, IncompleteAndEmptyResults) {
  const fs::path dir = testing::MakeTempDir();
  TrackingResult empty = MakeResult(10, 0);
  empty.info.complete = false;
  WriteTrackingResult(dir, empty);
  const TrackingResult read = ReadTrackingResult(dir);
  EXPECT_FALSE(read.info.complete);
  EXPECT_EQ(read.info.frame_count, 0);
  EXPECT_TRUE(read.states.empty());
  EXPECT_TRUE(read.info.motion_bvh.empty());  // no frames: no motion files
  EXPECT_FALSE(fs::exists(dir / "motion.bvh"));
}

TEST(TrackingResultTest, WriteRejectsInconsistentInput) {
  const fs::path dir = testing::MakeTempDir();
  TrackingResult gap = MakeResult(0, 3);
  gap.frames[2] = 5;
  EXPECT_THROW(WriteTrackingResult(dir, gap), InvalidInputError);
  TrackingResult nan = MakeResult(0, 3);
  nan.states[1][3] = std::nan("");
  EXPECT_THROW(WriteTrackingResult(dir, nan), InvalidInputError);
  TrackingResult wrong_size = MakeResult(0, 3);
  wrong_size.states[0].resize(2);
  EXPECT_THROW(WriteTrackingResult(dir, wrong_size), InvalidInputError);
  EXPECT_THROW(WriteTrackingResult(dir / "missing", MakeResult(0, 1)), InvalidInputError);
  EXPECT_FALSE(fs::exists(dir / "result.json"));
}

// Each corruption of a good folder gives a ParseError that names the file, a line where it has
// one, and the offending value.
TEST(TrackingResultTest, MalformedFilesNameFileLineAndValue) {
  const fs::path root = testing::MakeTempDir();
  const fs::path good = root / "good";
  fs::create_directories(good);
  WriteTrackingResult(good, MakeResult(2, 3));
  const std::string json = ReadFileToString(good / "result.json");
  const std::string state = ReadFileToString(good / "state.csv");
  const std::string log = ReadFileToString(good / "log.csv");

  struct Case {
    std::string file, text, expected;
  };
  const std::string first_dof = SampleBody().layout.dofs[0].name;
  const std::vector<Case> cases = {
      {"result.json", json.substr(0, json.size() / 2), "malformed JSON"},
      {"result.json", ReplaceFirst(json, "\"markerless-tracking-result\"", "\"other\""), "'other'"},
      {"result.json", ReplaceFirst(json, "\"format_version\": 2", "\"format_version\": 9"),
       "unsupported version 9"},
      {"result.json", ReplaceFirst(json, "\"first_frame\": 2", "\"first_frame\": -2"),
       "key 'first_frame': -2 is negative"},
      {"result.json", ReplaceFirst(json, "\"frame_rate_hz\": 60.0", "\"frame_rate_hz\": \"fast\""),
       "key 'frame_rate_hz': expected a number"},
      {"result.json", ReplaceFirst(json, "\"state\": \"state.csv\",", ""), "key 'state': is missing"},
      {"result.json", ReplaceFirst(json, "\"state\": \"state.csv\"", "\"state\": \"../state.csv\""),
       "must not leave"},
      {"result.json", ReplaceFirst(json, "\"frame_count\": 3", "\"frame_count\": 4"),
       "3 state rows, but result.json has frame_count 4"},
      {"result.json", ReplaceFirst(json, "\"complete\": true", "\"complete\": 1"),
       "key 'complete': expected true or false"},
      {"result.json", ReplaceFirst(json, "\"complete\": true", "\"colour\": true"),
       "key 'colour': unknown key"},
      {"state.csv", ReplaceFirst(state, "frame," + first_dof, "frame,bogus"),
       "state.csv:1: column 2: expected DOF '" + first_dof + "'"},
      {"state.csv", ReplaceFirst(state, "\n3,", "\n3,nan"), "state.csv:3:"},
      {"state.csv", ReplaceFirst(state, "\n3,", "\n2.5,"), "state.csv:3: column 'frame': '2.5'"},
      {"state.csv", ReplaceFirst(state, "\n3,", "\n7,"), "state.csv:3: frame 7 where 3 was expected"},
      {"state.csv", ReplaceFirst(state, "\n3,", "\n3,1,"), "state.csv:3: expected"},
      {"log.csv", ReplaceFirst(log, "frame,energy", "frame,energie"), "log.csv:1: column 2"},
      {"log.csv", ReplaceFirst(log, ",0,,", ",2,,"), "'lost': 2 is not 0 or 1"},
      {"log.csv", ReplaceFirst(log, ",40,15,", ",91,15,"),
       "'recovery_evaluations': 91 outside [0, evaluations 90]"},
      {"log.csv", ReplaceFirst(log, ",0.05,", ",x5,"), "x5"},
  };
  int case_index = 0;
  for (const Case& c : cases) {
    const fs::path dir = root / fmt::format("case{}", case_index++);
    fs::copy(good, dir, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    WriteText(dir / c.file, c.text);
    try {
      ReadTrackingResult(dir);
      ADD_FAILURE() << "no error for " << c.expected;
    } catch (const ParseError& error) {
      EXPECT_NE(std::string(error.what()).find(c.expected), std::string::npos)
          << error.what() << "\n  expected: " << c.expected;
      EXPECT_NE(std::string(error.what()).find(c.file), std::string::npos) << error.what();
    }
  }
  // result.json errors with a key name the line of that key.
  {
    const fs::path dir = root / "line";
    fs::copy(good, dir, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    WriteText(dir / "result.json", ReplaceFirst(json, "\"first_frame\": 2", "\"first_frame\": -2"));
    try {
      ReadTrackingResultInfo(dir);
      ADD_FAILURE();
    } catch (const ParseError& error) {
      const std::string before = json.substr(0, json.find("\"first_frame\""));
      EXPECT_EQ(error.line(), 1 + std::count(before.begin(), before.end(), '\n')) << error.what();
    }
  }
  EXPECT_THROW(ReadTrackingResultInfo(good / "nothing"), IoError);
}

// Truncations and random bytes never crash the readers: they throw markerless::Error.
TEST(TrackingResultTest, GarbageNeverCrashes) {
  const fs::path root = testing::MakeTempDir();
  const fs::path good = root / "good";
  fs::create_directories(good);
  WriteTrackingResult(good, MakeResult(0, 2));
  RandomStream random(3, 0);
  for (const char* name : {"result.json", "state.csv", "log.csv"}) {
    const std::string text = ReadFileToString(good / name);
    const fs::path dir = root / name;
    fs::copy(good, dir, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    for (std::size_t length = 0; length < text.size(); length += 7) {
      WriteText(dir / name, text.substr(0, length));
      try {
        ReadTrackingResult(dir);
      } catch (const Error&) {
      }
    }
    for (int trial = 0; trial < 50; ++trial) {
      std::string noisy = text;
      for (int flip = 0; flip < 5; ++flip)
        noisy[random.Index(noisy.size())] =
            static_cast<char>(random.Index(256));
      WriteText(dir / name, noisy);
      try {
        ReadTrackingResult(dir);
      } catch (const Error&) {
      }
    }
  }
}

}  // namespace
}  // namespace markerless
