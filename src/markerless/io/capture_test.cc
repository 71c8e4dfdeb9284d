#include "markerless/io/capture.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "markerless/body/joint_map.h"
#include "markerless/camera/rig.h"
#include "markerless/image/image_io.h"
#include "markerless/image/video_io.h"
#include "markerless/io/calibration_io.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/random.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using ::testing::AllOf;
using ::testing::HasSubstr;

void WriteText(const fs::path& path, const std::string& text) {
  WriteFileAtomically(path, [&](std::ostream& out) { out << text; });
}

// Runs `body`, expecting ErrorT whose message contains every one of `parts`.
template <typename ErrorT, typename Body>
void ExpectError(Body&& body, const std::vector<std::string>& parts) {
  try {
    body();
    ADD_FAILURE() << "no exception; expected one mentioning " << ::testing::PrintToString(parts);
  } catch (const ErrorT& error) {
    for (const std::string& part : parts) EXPECT_THAT(error.what(), HasSubstr(part));
  } catch (const std::exception& error) {
    ADD_FAILURE() << "wrong exception type: " << error.what();
  }
}

// --- manifest ------------------------------------------------------------------------------------

CaptureManifest SampleManifest() {
  CaptureManifest m;
  m.frame_rate_hz = 59.94;
  m.frame_count = 4;
  m.world_up = Eigen::Vector3d(0, 0, 1);
  m.calibration = "calibration.yml";
  m.cameras = {"cam1", "cam2"};
  m.frames = ImageSequence("frames", 4);
  m.background = ImageSequence("background", 6);
  m.background_periods = 3;
  m.ground_truth_masks = ImageSequence("ground_truth/masks", 4);
  m.ground_truth_motion = "ground_truth/motion.bvh";
  m.ground_truth_joints = "ground_truth/joints.json";
  m.provenance = {{"tool", "markerless synth"}, {"seed", "7"}, {"command", "synth --rig ring:2"}};
  return m;
}

void ExpectSameManifest(const CaptureManifest& a, const CaptureManifest& b) {
  EXPECT_EQ(a.format_version, b.format_version);
  EXPECT_EQ(a.frame_rate_hz, b.frame_rate_hz);
  EXPECT_EQ(a.frame_count, b.frame_count);
  EXPECT_EQ(a.length_unit, b.length_unit);
  EXPECT_EQ(a.world_up, b.world_up);
  EXPECT_EQ(a.calibration, b.calibration);
  EXPECT_EQ(a.cameras, b.cameras);
  for (const auto& [x, y] : {std::pair{&a.frames, &b.frames},
                             {&a.background, &b.background},
                             {&a.ground_truth_masks, &b.ground_truth_masks},
                             {&a.masks, &b.masks}}) {
    EXPECT_EQ(x->kind, y->kind);
    EXPECT_EQ(x->pattern, y->pattern);
    EXPECT_EQ(x->frame_count, y->frame_count);
  }
  EXPECT_EQ(a.background_periods, b.background_periods);
  EXPECT_EQ(a.ground_truth_motion, b.ground_truth_motion);
  EXPECT_EQ(a.ground_truth_joints, b.ground_truth_joints);
  EXPECT_EQ(a.provenance, b.provenance);
}

TEST(CaptureManifest, PatternsExpand) {
  EXPECT_EQ(ExpandFramePattern("frames/{camera}/{frame}.png", "cam2", 42),
            "frames/cam2/000042.png");
  EXPECT_EQ(ExpandFramePattern("v/{camera}.mp4", "left", 3), "v/left.mp4");
  EXPECT_EQ(ImageSequence("background", 9).pattern, "background/{camera}/{frame}.png");
  EXPECT_EQ(VideoSequence("frames", 9).pattern, "frames/{camera}.mp4");
  EXPECT_EQ(VideoSequence("frames", 9).kind, "video");
}

TEST(CaptureManifest, FileRoundTrip) {
  const fs::path path = testing::MakeTempDir() / "capture.json";
  const CaptureManifest written = SampleManifest();
  WriteCaptureManifest(path, written);
  ExpectSameManifest(ReadCaptureManifest(path), written);
  // Minimal manifest: optional parts absent stay absent.
  CaptureManifest minimal;
  minimal.frame_count = 1;
  minimal.cameras = {"a"};
  minimal.frames = VideoSequence("frames", 1, "avi");
  WriteCaptureManifest(path, minimal);
  const CaptureManifest read = ReadCaptureManifest(path);
  ExpectSameManifest(read, minimal);
  EXPECT_FALSE(read.background.present());
  EXPECT_FALSE(read.masks.present());
  const Json json = Json::parse(ReadFileToString(path));
  EXPECT_EQ(json["format"], "markerless-capture");
  EXPECT_EQ(json["format_version"], 2);
  EXPECT_FALSE(json.contains("background"));
  EXPECT_FALSE(json["frames"].contains("start_frame"));  // written only when used
}

TEST(CaptureManifest, WriterRejectsInvalidManifests) {
  const fs::path path = testing::MakeTempDir() / "capture.json";
  const auto expect_key = [&](CaptureManifest m, const std::string& key) {
    ExpectError<InvalidInputError>([&] { WriteCaptureManifest(path, m); }, {key});
    EXPECT_FALSE(fs::exists(path)) << key;
  };
  CaptureManifest m = SampleManifest();
  m.frame_rate_hz = 0;
  expect_key(m, "frame_rate_hz");
  m = SampleManifest();
  m.frames.frame_count = 5;
  expect_key(m, "frames.frame_count");
  m = SampleManifest();
  m.cameras = {"cam1", "cam1"};
  expect_key(m, "cameras[1]");
  m = SampleManifest();
  m.cameras = {"a/b"};
  expect_key(m, "cameras[0]");
  m = SampleManifest();
  m.frames.pattern = "frames/{camera}.png";
  expect_key(m, "frames.pattern");
  m = SampleManifest();
  m.frames.pattern = "frames/{cam}/{frame}.png";
  expect_key(m, "frames.pattern");
  m = SampleManifest();
  m.background.frame_count = 2;
  expect_key(m, "background.frame_count");
  m = SampleManifest();
  m.background.frame_count = 7;  // not 3 equal periods
  expect_key(m, "background.frame_count");
  m = SampleManifest();
  m.ground_truth_masks.kind = "video";
  m.ground_truth_masks.pattern = "masks/{camera}.mp4";
  expect_key(m, "ground_truth_masks.kind");
  m = SampleManifest();
  m.world_up = Eigen::Vector3d(0, 2, 0);
  expect_key(m, "world_up");
  m = SampleManifest();
  m.length_unit = "mm";
  expect_key(m, "length_unit");
}

// Writes the sample manifest as JSON, lets `edit` change it, and expects ReadCaptureManifest to
// throw a ParseError naming the file, `key` and (when given) the line.
void ExpectManifestError(const std::function<void(Json&)>& edit, const std::string& key,
                         const std::string& detail = "") {
  const fs::path path = testing::MakeTempDir() / "capture.json";
  WriteCaptureManifest(path, SampleManifest());
  Json json = Json::parse(ReadFileToString(path));
  edit(json);
  WriteText(path, json.dump(2));
  try {
    ReadCaptureManifest(path);
    ADD_FAILURE() << "accepted a manifest with a bad " << key;
  } catch (const ParseError& error) {
    EXPECT_THAT(error.what(), HasSubstr(path.string())) << key;
    EXPECT_THAT(error.what(), HasSubstr("'" + key + "'"));
    if (!detail.empty()) {
      EXPECT_THAT(error.what(), HasSubstr(detail));
    }
    EXPECT_EQ(error.path(), path.string());
  }
}

TEST(CaptureManifest, ReaderNamesTheBadKey) {
  for (const char* key : {"format", "format_version", "frame_rate_hz", "frame_count", "length_unit",
                          "world_up", "calibration", "cameras", "frames"}) {
    ExpectManifestError([&](Json& j) { j.erase(key); }, key, "missing");
  }
  ExpectManifestError([](Json& j) { j["frames"].erase("kind"); }, "frames.kind", "missing");
  ExpectManifestError([](Json& j) { j["format"] = "other-capture"; }, "format", "other-capture");
  ExpectManifestError([](Json& j) { j["format_version"] = 3; }, "format_version", "unsupported");
  ExpectManifestError([](Json& j) { j["format_version"] = 0; }, "format_version", "unsupported");
  // Version 2's sequence keys.
  ExpectManifestError([](Json& j) { j["frames"]["start_frame"] = -1; }, "frames.start_frame",
                      "negative");
  ExpectManifestError([](Json& j) { j["frames"]["camera_offsets"] = {{"nobody", 2}}; },
                      "frames.camera_offsets", "not one of the capture's cameras");
  ExpectManifestError(
      [](Json& j) {
        j["frames"]["start_frame"] = 1;
        j["frames"]["camera_offsets"] = {{j["cameras"][0].get<std::string>(), -2}};
      },
      "frames.camera_offsets", "before the first frame");
  ExpectManifestError(
      [](Json& j) {
        j["format_version"] = 1;
        j["frames"]["start_frame"] = 4;
      },
      "frames.start_frame", "need format_version 2");
  ExpectManifestError([](Json& j) { j["format_version"] = "1"; }, "format_version", "integer");
  ExpectManifestError([](Json& j) { j["frame_count"] = 4.5; }, "frame_count", "integer");
  ExpectManifestError([](Json& j) { j["frame_count"] = -4; }, "frame_count");
  ExpectManifestError([](Json& j) { j["frame_count"] = 1e12; }, "frame_count");
  ExpectManifestError([](Json& j) { j["frame_count"] = 10000000000LL; }, "frame_count", "range");
  ExpectManifestError([](Json& j) { j["frame_rate_hz"] = "fast"; }, "frame_rate_hz", "number");
  ExpectManifestError([](Json& j) { j["frame_rate_hz"] = -60; }, "frame_rate_hz");
  ExpectManifestError([](Json& j) { j["world_up"] = {0, 1}; }, "world_up");
  ExpectManifestError([](Json& j) { j["world_up"] = {0, "1", 0}; }, "world_up[1]");
  ExpectManifestError([](Json& j) { j["world_up"] = {0, 0.5, 0}; }, "world_up", "unit");
  ExpectManifestError([](Json& j) { j["cameras"] = "cam1"; }, "cameras", "array");
  ExpectManifestError([](Json& j) { j["cameras"] = {"cam1", 2}; }, "cameras[1]", "string");
  ExpectManifestError([](Json& j) { j["cameras"] = Json::array(); }, "cameras");
  ExpectManifestError([](Json& j) { j["frames"]["kind"] = "film"; }, "frames.kind", "film");
  ExpectManifestError([](Json& j) { j["frames"]["frame_count"] = 3; }, "frames.frame_count");
  ExpectManifestError([](Json& j) { j["frames"]["pattern"] = ""; }, "frames.pattern");
  ExpectManifestError([](Json& j) { j["frames"] = 3; }, "frames", "object");
  ExpectManifestError([](Json& j) { j["background"]["frame_count"] = 2; }, "background.frame_count",
                      "fewer than background_periods");
  ExpectManifestError([](Json& j) { j["background_periods"] = 0; }, "background_periods");
  ExpectManifestError([](Json& j) { j["ground_truth"]["joints"] = 3; }, "ground_truth.joints");
  ExpectManifestError([](Json& j) { j["ground_truth"]["skeleton"] = "x"; }, "ground_truth.skeleton",
                      "unknown");
  ExpectManifestError([](Json& j) { j["frame_rate"] = 60; }, "frame_rate", "unknown");
  ExpectManifestError([](Json& j) { j["provenance"]["seed"] = 7; }, "provenance.seed", "string");
  ExpectManifestError(
      [](Json& j) {
        j["masks"] = {
            {"kind", "images"}, {"pattern", "m/{camera}/{frame}.png"}, {"frame_count", 2}};
      },
      "masks.frame_count");
}

TEST(CaptureManifest, ErrorLineIsTheKeysLine) {
  const fs::path path = testing::MakeTempDir() / "capture.json";
  WriteCaptureManifest(path, SampleManifest());
  std::string text = ReadFileToString(path);
  const std::size_t at = text.find("\"frame_count\": 4");
  ASSERT_NE(at, std::string::npos);
  const std::size_t line = 1 + std::count(text.begin(), text.begin() + at, '\n');
  text.replace(at, 16, "\"frame_count\": \"4\"");
  WriteText(path, text);
  try {
    ReadCaptureManifest(path);
    ADD_FAILURE();
  } catch (const ParseError& error) {
    EXPECT_EQ(error.line(), line);
    EXPECT_THAT(error.what(), HasSubstr(fmt::format("{}:{}:", path.string(), line)));
  }
}

TEST(CaptureManifest, TruncatedAndGarbageFilesAreParseErrors) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path good = dir / "good.json";
  WriteCaptureManifest(good, SampleManifest());
  const std::string text = ReadFileToString(good);
  const fs::path path = dir / "capture.json";
  int count = 0;
  for (std::size_t size = 0; size + 1 < text.size(); size += 7, ++count) {
    WriteText(path, text.substr(0, size));
    EXPECT_THROW(ReadCaptureManifest(path), ParseError) << "truncated to " << size;
  }
  EXPECT_GT(count, 50);
  RandomStream random(3, 0);
  for (int trial = 0; trial < 50; ++trial) {
    std::string bytes = text;
    // Flip a few random bytes to random values: either still valid JSON with valid values, or a
    // ParseError; never a crash or another exception type.
    for (int k = 0; k < 3; ++k)
      bytes[random.Bits() % bytes.size()] = static_cast<char>(random.Bits() & 0xff);
    WriteText(path, bytes);
    try {
      ReadCaptureManifest(path);
    } catch (const ParseError&) {
    }
  }
  for (int trial = 0; trial < 20; ++trial) {
    std::string bytes(200, '\0');
    for (char& c : bytes) c = static_cast<char>(random.Bits() & 0xff);
    WriteText(path, bytes);
    EXPECT_THROW(ReadCaptureManifest(path), ParseError);
  }
  ExpectError<IoError>([&] { ReadCaptureManifest(dir / "missing.json"); }, {"missing.json"});
}

// --- ground-truth joints
// ---------------------------------------------------------------------------

GroundTruthJoints SampleJoints(int num_frames, std::uint64_t seed) {
  GroundTruthJoints joints;
  for (int j = 0; j < kNumEvalJoints; ++j)
    joints.joint_names.push_back(EvalJointName(static_cast<EvalJoint>(j)));
  joints.frame_rate_hz = 120.0 / 1.001;
  RandomStream random(seed, 0);
  joints.positions.resize(num_frames);
  for (auto& frame : joints.positions) {
    frame.resize(kNumEvalJoints);
    for (Eigen::Vector3d& p : frame)
      for (int a = 0; a < 3; ++a) p[a] = random.Uniform(-3.0, 3.0);
  }
  // Awkward values: tiny, huge, negative zero, 1/3, integers.
  joints.positions[0][0] = Eigen::Vector3d(1e-300, -1.0 / 3.0, 12345678.901234567);
  joints.positions[0][1] = Eigen::Vector3d(-0.0, 2.0, 0.1);
  return joints;
}

class JointsRoundTrip : public ::testing::TestWithParam<std::string> {};

TEST_P(JointsRoundTrip, ExactThroughFiles) {
  const fs::path path = testing::MakeTempDir() / ("joints" + GetParam());
  const GroundTruthJoints written = SampleJoints(25, 11);
  WriteGroundTruthJoints(path, written);
  const GroundTruthJoints read = ReadGroundTruthJoints(path);
  EXPECT_EQ(read.joint_names, written.joint_names);
  EXPECT_EQ(read.frame_rate_hz, written.frame_rate_hz);
  ASSERT_EQ(read.NumFrames(), written.NumFrames());
  double max_error = 0;
  for (int f = 0; f < read.NumFrames(); ++f) {
    ASSERT_EQ(read.positions[f].size(), written.positions[f].size());
    for (std::size_t j = 0; j < read.positions[f].size(); ++j) {
      max_error = std::max(max_error, (read.positions[f][j] - written.positions[f][j]).norm());
      EXPECT_EQ(read.positions[f][j], written.positions[f][j]) << "frame " << f << " joint " << j;
    }
  }
  EXPECT_LE(max_error, 1e-12);
  // Writing what was read gives the same bytes.
  const fs::path again = path.parent_path() / ("again" + GetParam());
  WriteGroundTruthJoints(again, read);
  EXPECT_EQ(ReadFileToString(again), ReadFileToString(path));
}

TEST_P(JointsRoundTrip, MissingJointsReadBackAsNaN) {
  const fs::path path = testing::MakeTempDir() / ("joints" + GetParam());
  GroundTruthJoints written = SampleJoints(4, 3);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  written.positions[1][2] = Eigen::Vector3d::Constant(nan);  // joint 2 missing in frame 1
  WriteGroundTruthJoints(path, written);
  const std::string text = ReadFileToString(path);
  EXPECT_NE(text.find(GetParam() == ".json" ? "null" : ",,,"), std::string::npos) << text;
  const GroundTruthJoints read = ReadGroundTruthJoints(path);
  ASSERT_EQ(read.NumFrames(), 4);
  EXPECT_TRUE(read.positions[1][2].array().isNaN().all());
  EXPECT_EQ(read.positions[1][1], written.positions[1][1]);
  EXPECT_EQ(read.positions[2][2], written.positions[2][2]);
  // One NaN coordinate alone is not "missing": rejected.
  written.positions[1][2] = {0.5, nan, 1.0};
  EXPECT_THROW(WriteGroundTruthJoints(path, written), InvalidInputError);
}

INSTANTIATE_TEST_SUITE_P(Formats, JointsRoundTrip, ::testing::Values(".json", ".csv"),
                         [](const auto& info) { return info.param.substr(1); });

TEST(GroundTruthJoints, CsvLayout) {
  const fs::path path = testing::MakeTempDir() / "joints.csv";
  GroundTruthJoints joints;
  joints.joint_names = {"pelvis", "head"};
  joints.frame_rate_hz = 60;
  joints.positions = {{{0.5, 1, -2}, {0.25, 1.75, 0}}, {{0.5, 1.125, -2}, {0.25, 1.5, 0.001}}};
  WriteGroundTruthJoints(path, joints);
  const std::string text = ReadFileToString(path);
  EXPECT_THAT(text, HasSubstr("# frame_rate_hz=60\n"
                              "frame,pelvis_x,pelvis_y,pelvis_z,head_x,head_y,head_z\n"
                              "0,0.5,1,-2,0.25,1.75,0\n"
                              "1,0.5,1.125,-2,0.25,1.5,0.001\n"));
  // Spaces after commas, CRLF line ends and no rate comment are read too (rate then 0).
  WriteText(path, "frame, pelvis_x, pelvis_y, pelvis_z\r\n0, 1, 2, 3\r\n1, 4, 5, 6\r\n");
  const GroundTruthJoints read = ReadGroundTruthJoints(path);
  EXPECT_EQ(read.frame_rate_hz, 0);
  ASSERT_EQ(read.NumFrames(), 2);
  EXPECT_EQ(read.positions[1][0], Eigen::Vector3d(4, 5, 6));
}

// Writes `text` to a .csv file and expects a ParseError at `line` mentioning `detail`.
void ExpectCsvError(const std::string& text, std::size_t line, const std::string& detail) {
  const fs::path path = testing::MakeTempDir() / "joints.csv";
  WriteText(path, text);
  try {
    ReadGroundTruthJoints(path);
    ADD_FAILURE() << "accepted:\n" << text;
  } catch (const ParseError& error) {
    EXPECT_EQ(error.line(), line) << error.what();
    EXPECT_THAT(error.what(), HasSubstr(line > 0 ? fmt::format("{}:{}: ", path.string(), line)
                                                 : path.string() + ": "));
    EXPECT_THAT(error.what(), HasSubstr(detail));
  }
}

TEST(GroundTruthJoints, CsvErrorsNameFileLineAndValue) {
  const std::string header = "# frame_rate_hz=60\nframe,pelvis_x,pelvis_y,pelvis_z\n";
  ExpectCsvError(header + "0,1,2,3\n1,4,abc,6\n", 4, "'abc'");
  ExpectCsvError(header + "0,1,2,3\n1,4,nan,6\n", 4, "pelvis_y");
  ExpectCsvError(header + "0,1,2,3\n1,4,5\n", 4, "expected 4 values");
  ExpectCsvError(header + "0,1,2,3\n2,4,5,6\n", 4, "expected 1, found '2'");
  ExpectCsvError(header + "0,1,2,3,\n", 3, "expected 4 values");
  ExpectCsvError(header + "0,1,,3\n", 3, "pelvis_y");
  ExpectCsvError("time,pelvis_x,pelvis_y,pelvis_z\n0,1,2,3\n", 1, "'frame'");
  ExpectCsvError("frame,pelvis_x,pelvis_z,pelvis_y\n0,1,2,3\n", 1, "expected 'pelvis_y'");
  ExpectCsvError("frame,pelvis_x,pelvis_y\n0,1,2\n", 1, "3 per joint");
  ExpectCsvError("frame,a_x,a_y,a_z,a_x,a_y,a_z\n0,1,2,3,4,5,6\n", 1, "twice");
  ExpectCsvError("# frame_rate_hz=fast\nframe,a_x,a_y,a_z\n0,1,2,3\n", 1, "'fast'");
  ExpectCsvError("# frame_rate_hz=-5\nframe,a_x,a_y,a_z\n0,1,2,3\n", 1, "not positive");
  ExpectCsvError("# only a comment\n", 0, "no header");
  ExpectCsvError("frame,a_x,a_y,a_z\n", 1, "no frame rows");
}

TEST(GroundTruthJoints, JsonErrorsNameTheKey) {
  const fs::path path = testing::MakeTempDir() / "joints.json";
  const auto expect = [&](const std::string& text, const std::string& detail) {
    WriteText(path, text);
    ExpectError<ParseError>([&] { ReadGroundTruthJoints(path); }, {path.string(), detail});
  };
  expect(R"({"joint_names": ["a"], "frame_rate_hz": 60, "frames": [[[1, 2, null]]]})",
         "frames[0][0] (a)[2]");
  expect(R"({"joint_names": ["a"], "frame_rate_hz": 60, "frames": [[[1, 2]]]})", "frames[0][0]");
  expect(R"({"joint_names": ["a", "b"], "frame_rate_hz": 60, "frames": [[[1, 2, 3]]]})",
         "has 1 joints, joint_names has 2");
  expect(R"({"joint_names": ["a", "a"], "frame_rate_hz": 60, "frames": []})", "listed twice");
  expect(R"({"joint_names": ["a"], "frame_rate_hz": 0, "frames": [[[1, 2, 3]]]})", "frame_rate_hz");
  expect(R"({"joint_names": ["a"], "frames": [[[1, 2, 3]]]})", "'frame_rate_hz': is missing");
  expect(R"({"joint_names": ["a"], "frame_rate_hz": 60, "frames": []})", "no frame");
  expect(R"({"joint_names": ["a"], "frame_rate_hz": 60, "frames": [[[1, 2, 3]]], "x": 1})",
         "unknown key");
  expect(R"({"joint_names": ["a"], "frame_rate_hz": 60, "frames": [[[1, 2, 3]])", "malformed");
  expect("[1, 2, 3]", "object");
}

TEST(GroundTruthJoints, TruncationsNeverCrash) {
  const fs::path dir = testing::MakeTempDir();
  const GroundTruthJoints joints = SampleJoints(6, 5);
  for (const std::string extension : {".json", ".csv"}) {
    const fs::path good = dir / ("good" + extension);
    WriteGroundTruthJoints(good, joints);
    const std::string text = ReadFileToString(good);
    const fs::path path = dir / ("cut" + extension);
    for (std::size_t size = 0; size + 1 < text.size(); size += 13) {
      WriteText(path, text.substr(0, size));
      try {
        // A CSV cut after a complete row (or inside the last number) can still be valid.
        const GroundTruthJoints read = ReadGroundTruthJoints(path);
        EXPECT_EQ(extension, ".csv") << "truncated JSON accepted at " << size;
        EXPECT_LE(read.NumFrames(), joints.NumFrames());
      } catch (const ParseError& error) {
        EXPECT_THAT(error.what(), HasSubstr(path.string()));
      }
    }
  }
}

TEST(GroundTruthJoints, WriterRejectsBadInput) {
  const fs::path dir = testing::MakeTempDir();
  GroundTruthJoints joints = SampleJoints(3, 1);
  EXPECT_THROW(WriteGroundTruthJoints(dir / "j.txt", joints), InvalidInputError);
  GroundTruthJoints bad = joints;
  bad.positions[1][2].y() = std::nan("");
  ExpectError<InvalidInputError>([&] { WriteGroundTruthJoints(dir / "j.csv", bad); },
                                 {"frame 1", "joint head"});
  bad = joints;
  bad.positions[2].pop_back();
  EXPECT_THROW(WriteGroundTruthJoints(dir / "j.json", bad), InvalidInputError);
  bad = joints;
  bad.joint_names[3] = "a,b";
  EXPECT_THROW(WriteGroundTruthJoints(dir / "j.csv", bad), InvalidInputError);
  bad = joints;
  bad.frame_rate_hz = 0;
  EXPECT_THROW(WriteGroundTruthJoints(dir / "j.csv", bad), InvalidInputError);
  EXPECT_FALSE(fs::exists(dir / "j.csv"));
  EXPECT_FALSE(fs::exists(dir / "j.json"));
}

// --- Capture -------------------------------------------------------------------------------------

constexpr int kWidth = 32, kHeight = 24, kFrames = 4, kBackground = 6;

RgbImage Pattern(int camera, int frame, int salt = 0) {
  RgbImage image(kWidth, kHeight);
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      image.at(x, y, 0) = static_cast<std::uint8_t>(8 * x + 30 * camera);
      image.at(x, y, 1) = static_cast<std::uint8_t>(10 * y + 40 * frame);
      image.at(x, y, 2) = static_cast<std::uint8_t>(100 + salt);
    }
  return image;
}

GrayImage MaskPattern(int camera, int frame) {
  GrayImage mask(kWidth, kHeight);
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) mask.at(x, y) = (x + y + camera + frame) % 3 == 0 ? 255 : 0;
  return mask;
}

Rig SampleRig() {
  RingRigOptions options;
  options.num_cameras = 2;
  options.width = kWidth;
  options.height = kHeight;
  return MakeRingRig(options);  // cam1, cam2
}

// A complete small capture in `dir`: frames (images or videos), background, masks, joints.
CaptureManifest BuildCapture(const fs::path& dir, bool video = false,
                             std::string video_extension = "avi") {
  const Rig rig = SampleRig();
  WriteCalibration(dir / "calibration.yml", rig);
  CaptureManifest m;
  m.frame_rate_hz = 30;
  m.frame_count = kFrames;
  m.cameras = {"cam2", "cam1"};  // a different order than the calibration's
  m.frames =
      video ? VideoSequence("frames", kFrames, video_extension) : ImageSequence("frames", kFrames);
  m.background = ImageSequence("background", kBackground);
  m.background_periods = 3;
  m.ground_truth_masks = ImageSequence("ground_truth/masks", kFrames);
  m.ground_truth_joints = "ground_truth/joints.csv";
  m.ground_truth_motion = "ground_truth/motion.bvh";
  m.provenance["tool"] = "capture_test";
  for (const Camera& camera : rig.cameras) {
    const int k = rig.IndexOf(camera.name);
    fs::create_directories(dir / "frames" / camera.name);
    fs::create_directories(dir / "background" / camera.name);
    fs::create_directories(dir / "ground_truth" / "masks" / camera.name);
    if (video) {
      VideoWriter writer(dir / ExpandFramePattern(m.frames.pattern, camera.name, 0), 30, kWidth,
                         kHeight);
      for (int f = 0; f < kFrames; ++f) writer.Write(Pattern(k, f));
      writer.Close();
    } else {
      for (int f = 0; f < kFrames; ++f)
        WritePng(dir / ExpandFramePattern(m.frames.pattern, camera.name, f), Pattern(k, f));
    }
    for (int f = 0; f < kBackground; ++f)
      WritePng(dir / ExpandFramePattern(m.background.pattern, camera.name, f), Pattern(k, f, 50));
    for (int f = 0; f < kFrames; ++f)
      WritePng(dir / ExpandFramePattern(m.ground_truth_masks.pattern, camera.name, f),
               MaskPattern(k, f));
  }
  GroundTruthJoints joints = SampleJoints(kFrames, 2);
  joints.frame_rate_hz = 30;
  WriteGroundTruthJoints(dir / m.ground_truth_joints, joints);
  WriteText(dir / m.ground_truth_motion, "HIERARCHY\n");  // only its presence is checked
  WriteCaptureManifest(dir / "capture.json", m);
  return m;
}

TEST(Capture, OpensAndReadsAnImageCapture) {
  const fs::path dir = testing::MakeTempDir();
  BuildCapture(dir);
  const Capture capture = Capture::Open(dir);
  EXPECT_EQ(capture.dir(), dir);
  EXPECT_EQ(capture.NumCameras(), 2);
  EXPECT_EQ(capture.NumFrames(), kFrames);
  EXPECT_EQ(capture.NumBackgroundFrames(), kBackground);
  EXPECT_TRUE(capture.HasGroundTruthMasks());
  // Camera index follows the manifest: 0 = cam2, 1 = cam1.
  ASSERT_EQ(capture.rig().Names(), (std::vector<std::string>{"cam2", "cam1"}));
  const Rig rig = SampleRig();
  EXPECT_EQ(capture.rig().cameras[0].width, kWidth);
  EXPECT_TRUE(
      capture.rig().cameras[0].cam_from_world.isApprox(rig.Get("cam2").cam_from_world, 1e-9));
  EXPECT_EQ(capture.FramePath(capture.manifest().frames, 0, 3), dir / "frames/cam2/000003.png");
  for (int k = 0; k < 2; ++k) {
    const int source = rig.IndexOf(capture.rig().cameras[k].name);
    for (int f = 0; f < kFrames; ++f) {
      EXPECT_EQ(capture.ReadFrame(k, f), Pattern(source, f)) << k << " " << f;
      EXPECT_EQ(capture.ReadGroundTruthMask(k, f), MaskPattern(source, f));
    }
    for (int f = 0; f < kBackground; ++f)
      EXPECT_EQ(capture.ReadBackgroundFrame(k, f), Pattern(source, f, 50));
  }
  const std::optional<GroundTruthJoints> joints = capture.ReadGroundTruthJoints();
  ASSERT_TRUE(joints.has_value());
  EXPECT_EQ(joints->NumFrames(), kFrames);
  EXPECT_EQ(joints->positions[2], SampleJoints(kFrames, 2).positions[2]);
  EXPECT_THROW(capture.ReadFrame(2, 0), InvalidInputError);
  EXPECT_THROW(capture.ReadFrame(0, kFrames), InvalidInputError);
  EXPECT_THROW(capture.ReadFrame(0, -1), InvalidInputError);
  EXPECT_THROW(capture.ReadBackgroundFrame(0, kBackground), InvalidInputError);
}

class VideoCapture : public ::testing::TestWithParam<std::string> {};

TEST_P(VideoCapture, ReadsFramesFromPerCameraVideos) {
  const fs::path dir = testing::MakeTempDir();
  BuildCapture(dir, /*video=*/true, GetParam());
  const Capture capture = Capture::Open(dir);
  EXPECT_EQ(capture.manifest().frames.kind, "video");
  const Rig rig = SampleRig();
  std::vector<std::vector<RgbImage>> sequential(2);
  for (int k = 0; k < 2; ++k) {
    const int source = rig.IndexOf(capture.rig().cameras[k].name);
    for (int f = 0; f < kFrames; ++f) {
      sequential[k].push_back(capture.ReadFrame(k, f));
      const RgbImage expected = Pattern(source, f);
      double error = 0;
      for (std::size_t i = 0; i < expected.data.size(); ++i)
        error += std::abs(int(expected.data[i]) - int(sequential[k].back().data[i]));
      EXPECT_LT(error / expected.data.size(), 8.0) << "camera " << k << " frame " << f;
    }
  }
  // Random access equals sequential decoding, interleaving cameras.
  for (const auto& [k, f] : {std::pair{1, 3}, {0, 0}, {1, 1}, {0, 2}, {0, 1}, {1, 0}})
    EXPECT_EQ(capture.ReadFrame(k, f), sequential[k][f]) << k << " " << f;
}

INSTANTIATE_TEST_SUITE_P(Containers, VideoCapture, ::testing::Values("avi", "mp4"));

TEST(Capture, VideoWithTheWrongFrameCount) {
  const fs::path dir = testing::MakeTempDir();
  BuildCapture(dir, /*video=*/true);
  {
    VideoWriter writer(dir / "frames" / "cam1.avi", 30, kWidth, kHeight);
    for (int f = 0; f < kFrames - 1; ++f) writer.Write(Pattern(0, f));
  }
  ExpectError<InvalidInputError>([&] { Capture::Open(dir); },
                                 {"cam1", "cam1.avi", "has 3 frames", "frame_count is 4"});
  {
    VideoWriter writer(dir / "frames" / "cam1.avi", 30, kWidth + 2, kHeight);
    for (int f = 0; f < kFrames; ++f) writer.Write(RgbImage(kWidth + 2, kHeight));
  }
  ExpectError<InvalidInputError>([&] { Capture::Open(dir); }, {"cam1", "34x24", "32x24"});
  fs::remove(dir / "frames" / "cam1.avi");
  ExpectError<IoError>([&] { Capture::Open(dir); }, {"cam1", "cam1.avi", "missing"});
}

TEST(Capture, MissingManifestOrFolder) {
  const fs::path dir = testing::MakeTempDir();
  BuildCapture(dir);
  ExpectError<IoError>([&] { Capture::Open(dir / "nope"); }, {"nope"});
  fs::remove(dir / "capture.json");
  ExpectError<IoError>([&] { Capture::Open(dir); }, {"capture.json", "missing"});
}

TEST(Capture, MissingCalibration) {
  const fs::path dir = testing::MakeTempDir();
  BuildCapture(dir);
  fs::remove(dir / "calibration.yml");
  ExpectError<IoError>([&] { Capture::Open(dir); }, {"calibration.yml", "missing"});
}

TEST(Capture, CamerasDifferFromTheCalibration) {
  const fs::path dir = testing::MakeTempDir();
  CaptureManifest m = BuildCapture(dir);
  m.cameras = {"cam1", "cam3"};
  WriteCaptureManifest(dir / "capture.json", m);
  ExpectError<InvalidInputError>([&] { Capture::Open(dir); },
                                 {"not in the calibration: [cam3]", "not in capture.json: [cam2]"});
  m.cameras = {"cam1"};
  WriteCaptureManifest(dir / "capture.json", m);
  ExpectError<InvalidInputError>([&] { Capture::Open(dir); }, {"not in capture.json: [cam2]"});
}

TEST(Capture, MissingFrameFileIsNamed) {
  const fs::path dir = testing::MakeTempDir();
  BuildCapture(dir);
  fs::remove(dir / "frames/cam1/000002.png");
  fs::remove(dir / "frames/cam1/000003.png");
  ExpectError<IoError>([&] { Capture::Open(dir); },
                       {"camera cam1", "frame 2 is missing",
                        (dir / "frames/cam1/000002.png").string(), "first missing"});
}

TEST(Capture, MoreFramesThanTheManifestSays) {
  const fs::path dir = testing::MakeTempDir();
  BuildCapture(dir);
  WritePng(dir / "frames/cam2/000004.png", Pattern(1, 4));
  ExpectError<InvalidInputError>(
      [&] { Capture::Open(dir); },
      {"cam2", "more frame files", "frame_count = 4", (dir / "frames/cam2/000004.png").string()});
}

TEST(Capture, FewerFramesThanTheManifestSays) {
  const fs::path dir = testing::MakeTempDir();
  CaptureManifest m = BuildCapture(dir);
  m.frame_count = m.frames.frame_count = m.ground_truth_masks.frame_count = kFrames + 1;
  WriteCaptureManifest(dir / "capture.json", m);
  ExpectError<IoError>(
      [&] { Capture::Open(dir); },
      {"frame 4 is missing", (dir / "frames/cam2/000004.png").string(), "frame_count is 5"});
}

TEST(Capture, FirstFrameSizeDiffersFromTheCalibration) {
  const fs::path dir = testing::MakeTempDir();
  BuildCapture(dir);
  WritePng(dir / "frames/cam1/000000.png", RgbImage(kWidth - 2, kHeight));
  ExpectError<InvalidInputError>([&] { Capture::Open(dir); },
                                 {"camera cam1", "000000.png", "30x24", "32x24"});
  // A later frame of the wrong size is caught when it is read.
  BuildCapture(dir);
  WritePng(dir / "frames/cam1/000003.png", RgbImage(kWidth, kHeight + 1));
  const Capture capture = Capture::Open(dir);
  ExpectError<InvalidInputError>([&] { capture.ReadFrame(1, 3); }, {"cam1", "32x25", "32x24"});
  // Masks and background are checked too.
  WritePng(dir / "frames/cam1/000003.png", Pattern(0, 3));
  WritePng(dir / "ground_truth/masks/cam2/000000.png", GrayImage(8, 8));
  ExpectError<InvalidInputError>([&] { Capture::Open(dir); },
                                 {"cam2", "ground-truth mask 0", "8x8", "32x24"});
}

TEST(Capture, BackgroundProblems) {
  const fs::path dir = testing::MakeTempDir();
  CaptureManifest m = BuildCapture(dir);
  m.background.frame_count = 2;  // fewer than 3 periods
  WriteText(dir / "capture.json", [&] {
    Json j = Json::parse(ReadFileToString(dir / "capture.json"));
    j["background"]["frame_count"] = 2;
    return j.dump(2);
  }());
  ExpectError<ParseError>([&] { Capture::Open(dir); },
                          {"capture.json", "background.frame_count", "fewer than"});
  BuildCapture(dir);
  fs::remove(dir / "background/cam2/000005.png");
  ExpectError<IoError>([&] { Capture::Open(dir); }, {"cam2", "background frame 5 is missing"});
}

TEST(Capture, GroundTruthProblems) {
  const fs::path dir = testing::MakeTempDir();
  BuildCapture(dir);
  GroundTruthJoints joints = SampleJoints(kFrames - 1, 2);
  joints.frame_rate_hz = 30;
  WriteGroundTruthJoints(dir / "ground_truth/joints.csv", joints);
  ExpectError<InvalidInputError>([&] { Capture::Open(dir); }, {"joints.csv", "3 frames"});
  joints = SampleJoints(kFrames, 2);
  joints.frame_rate_hz = 60;
  WriteGroundTruthJoints(dir / "ground_truth/joints.csv", joints);
  ExpectError<InvalidInputError>([&] { Capture::Open(dir); }, {"60 Hz", "30 Hz"});
  WriteText(dir / "ground_truth/joints.csv", "frame,a_x,a_y,a_z\n0,1,2\n");
  ExpectError<ParseError>([&] { Capture::Open(dir); }, {"joints.csv:2:"});
  fs::remove(dir / "ground_truth/joints.csv");
  ExpectError<IoError>([&] { Capture::Open(dir); }, {"joints.csv", "missing"});
  BuildCapture(dir);
  fs::remove(dir / "ground_truth/masks/cam1/000001.png");
  ExpectError<IoError>([&] { Capture::Open(dir); }, {"cam1", "ground-truth mask 1 is missing"});
  BuildCapture(dir);
  fs::remove(dir / "ground_truth/motion.bvh");
  ExpectError<IoError>([&] { Capture::Open(dir); }, {"motion.bvh", "missing"});
}

TEST(Capture, AbsentOptionalParts) {
  const fs::path dir = testing::MakeTempDir();
  CaptureManifest m = BuildCapture(dir);
  m.background = {};
  m.ground_truth_masks = {};
  m.ground_truth_joints.clear();
  m.ground_truth_motion.clear();
  WriteCaptureManifest(dir / "capture.json", m);
  const Capture capture = Capture::Open(dir);
  EXPECT_EQ(capture.NumBackgroundFrames(), 0);
  EXPECT_FALSE(capture.HasGroundTruthMasks());
  EXPECT_FALSE(capture.ReadGroundTruthJoints().has_value());
  EXPECT_THROW(capture.ReadBackgroundFrame(0, 0), InvalidInputError);
  EXPECT_THROW(capture.ReadGroundTruthMask(0, 0), InvalidInputError);
}

}  // namespace
}  // namespace markerless
