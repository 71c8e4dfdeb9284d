#include "markerless/io/trc.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/random.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

using ::testing::HasSubstr;

constexpr const char* kPose2SimTrc =
    "pose2sim_demo/single/reference_pose3d_pose2sim_output/BalancingTrial_0-100.trc";

// A small valid file: 2 markers, 3 frames, millimetres, one missing marker in frame 2.
const std::string kGood =
    "PathFileType\t4\t(X/Y/Z)\tsmall.trc\n"
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\t"
    "OrigNumFrames\n"
    "100\t100\t3\t2\tmm\t100\t1\t3\n"
    "Frame#\tTime\tHead\t\t\tToe\t\t\n"
    "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
    "\n"
    "1\t0.00\t1000\t2000\t3000\t-5\t0.5\t1e2\n"
    "2\t0.01\t1001\t2001\t3001\t\t\t\n"
    "3\t0.02\t1002\t2002\t3002\tNaN\tnan\tNaN\t\n";

std::string ParseErrorMessage(const std::string& text) {
  try {
    ParseTrc(text, "bad.trc");
  } catch (const ParseError& error) {
    EXPECT_EQ(error.path(), "bad.trc");
    return error.what();
  }
  ADD_FAILURE() << "no ParseError for:\n" << text;
  return "";
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(ReadTrc, ReadsThePose2SimKeypoints) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const MarkerTrajectories trc = ReadTrc(testing::SharedDataFile(kPose2SimTrc));
  EXPECT_EQ(trc.frame_rate_hz, 60.0);
  EXPECT_EQ(trc.units, "m");
  ASSERT_EQ(trc.NumFrames(), 100);
  ASSERT_EQ(trc.NumMarkers(), 21);
  const std::vector<std::string> expected_names = {
      "RHip",  "RKnee",     "RAnkle",  "RBigToe",   "RSmallToe", "RHeel",  "LHip",
      "LKnee", "LAnkle",    "LBigToe", "LSmallToe", "LHeel",     "Neck",   "Head",
      "Nose",  "RShoulder", "RElbow",  "RWrist",    "LShoulder", "LElbow", "LWrist"};
  EXPECT_EQ(trc.marker_names, expected_names);
  ASSERT_EQ(trc.times_s.size(), 100u);
  EXPECT_DOUBLE_EQ(trc.times_s[0], 1.0 / 60.0);
  EXPECT_DOUBLE_EQ(trc.times_s[99], 100.0 / 60.0);
  // First value of the file (RHip, frame 1), exactly as written.
  EXPECT_EQ(trc.positions[0][0],
            Eigen::Vector3d(-0.06497214796810755, 0.9015045550714222, -1.4005886926185436));
  // Plausible human: all finite, Y-up, head above the lower ankle by 1.2 .. 2 m.
  for (const auto& frame : trc.positions) {
    for (const Eigen::Vector3d& p : frame) EXPECT_TRUE(p.allFinite());
    const double head_above_ankle = frame[13].y() - std::min(frame[2].y(), frame[8].y());
    EXPECT_GT(head_above_ankle, 1.2);
    EXPECT_LT(head_above_ankle, 2.0);
  }
}

TEST(ReadTrc, ConvertsUnitsAndReadsMissingValuesAsNan) {
  const std::filesystem::path path = testing::MakeTempDir() / "small.trc";
  WriteFileAtomically(path, [](std::ostream& out) { out << kGood; });
  const MarkerTrajectories trc = ReadTrc(path);
  EXPECT_EQ(trc.units, "mm");
  EXPECT_EQ(trc.frame_rate_hz, 100.0);
  EXPECT_EQ(trc.marker_names, (std::vector<std::string>{"Head", "Toe"}));
  ASSERT_EQ(trc.NumFrames(), 3);
  EXPECT_EQ(trc.positions[0][0], Eigen::Vector3d(1.0, 2.0, 3.0));
  EXPECT_NEAR((trc.positions[0][1] - Eigen::Vector3d(-0.005, 0.0005, 0.1)).norm(), 0.0, 1e-15);
  EXPECT_TRUE(trc.positions[1][1].array().isNaN().all());
  EXPECT_TRUE(trc.positions[2][1].array().isNaN().all());
  EXPECT_EQ(trc.positions[2][0], Eigen::Vector3d(1002 * 0.001, 2002 * 0.001, 3002 * 0.001));
  EXPECT_EQ(trc.times_s, (std::vector<double>{0.0, 0.01, 0.02}));

  // Whitespace-separated files (no tabs) and CRLF line ends read the same.
  std::string spaces;
  for (char c : std::string(kGood)) spaces += c == '\t' ? ' ' : c;
  spaces = Replace(spaces, "2 0.01 1001 2001 3001   ", "2 0.01 1001 2001 3001 nan nan nan");
  std::string crlf;
  for (char c : std::string(kGood)) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  for (const std::string& text : {spaces, crlf}) {
    const MarkerTrajectories other = ParseTrc(text, "other.trc");
    ASSERT_EQ(other.NumFrames(), 3);
    EXPECT_EQ(other.positions[0][0], trc.positions[0][0]);
    EXPECT_TRUE(other.positions[1][1].array().isNaN().all());
    EXPECT_EQ(other.marker_names, trc.marker_names);
  }
}

TEST(ReadTrc, MalformedFilesNameFileLineAndValue) {
  EXPECT_THAT(ParseErrorMessage(""), HasSubstr("bad.trc: file ends before the PathFileType"));
  EXPECT_THAT(ParseErrorMessage("hello\n"), HasSubstr("bad.trc:1: not a .trc file"));
  EXPECT_THAT(ParseErrorMessage(Replace(kGood, "100\t100\t3", "abc\t100\t3")),
              HasSubstr("bad.trc:3: DataRate: 'abc' is not a number"));
  EXPECT_THAT(ParseErrorMessage(Replace(kGood, "\t2\tmm", "\t2.5\tmm")),
              HasSubstr("bad.trc:3: NumMarkers: '2.5' is not a non-negative integer"));
  EXPECT_THAT(ParseErrorMessage(Replace(kGood, "\tmm\t", "\tinch\t")),
              HasSubstr("bad.trc:3: Units 'inch'"));
  EXPECT_THAT(ParseErrorMessage(Replace(kGood, "\tUnits", "\tUnitz")), HasSubstr("no 'Units' key"));
  EXPECT_THAT(ParseErrorMessage(Replace(kGood, "\t1\t3\n", "\t1\n")),
              HasSubstr("bad.trc:3: the header has 8 keys"));
  EXPECT_THAT(ParseErrorMessage(Replace(kGood, "Toe\t", "")),
              HasSubstr("bad.trc:4: 1 marker names but NumMarkers = 2"));
  EXPECT_THAT(ParseErrorMessage(Replace(kGood, "Frame#\t", "Frame\t")),
              HasSubstr("bad.trc:4: expected the marker names line"));
  EXPECT_THAT(ParseErrorMessage(Replace(kGood, "\tZ2", "")),
              HasSubstr("bad.trc:5: expected 6 coordinate labels"));
  EXPECT_THAT(ParseErrorMessage(Replace(kGood, "Y2", "Q2")),
              HasSubstr("bad.trc:5: coordinate label 5 is 'Q2'"));
  EXPECT_THAT(ParseErrorMessage(Replace(kGood, "2001", "2x01")),
              HasSubstr("bad.trc:8: Head Y: '2x01' is not a number"));
  EXPECT_THAT(ParseErrorMessage(Replace(kGood, "3001", "inf")),
              HasSubstr("bad.trc:8: Head Z: 'inf' is not a finite number"));
  EXPECT_THAT(ParseErrorMessage(Replace(kGood, "\t1e2\n", "\n")),
              HasSubstr("bad.trc:7: data row has 7 values, expected 8"));
  EXPECT_THAT(ParseErrorMessage(Replace(kGood, "\t-5\t", "\t\t")),
              HasSubstr("bad.trc:7: marker Toe has only 1 of its X Y Z values missing"));
  EXPECT_THAT(ParseErrorMessage(Replace(kGood, "0.02", "t")),
              HasSubstr("bad.trc:9: Time: 't' is not a number"));
  // Row count disagrees with NumFrames: truncated and overlong files.
  EXPECT_THAT(ParseErrorMessage(kGood.substr(0, kGood.find("3\t0.02"))),
              HasSubstr("2 data rows but NumFrames = 3 (truncated file?)"));
  EXPECT_THAT(ParseErrorMessage(kGood + "4\t0.03\t1\t2\t3\t4\t5\t6\n"),
              HasSubstr("bad.trc:10: more data rows than NumFrames = 3"));
}

TEST(ReadTrc, MissingFileIsAnIoError) {
  EXPECT_THROW(ReadTrc(testing::MakeTempDir() / "absent.trc"), IoError);
}

// Parses or throws a markerless::Error; anything else (a crash, another exception) fails.
void ExpectParsesOrThrowsError(const std::string& text, const char* what) {
  try {
    ParseTrc(text, "fuzz.trc");
  } catch (const Error&) {
  } catch (const std::exception& error) {
    ADD_FAILURE() << what << ": unexpected exception " << error.what();
  }
}

TEST(ReadTrc, GarbageAndTruncationsNeverCrash) {
  RandomStream random(5);
  for (int trial = 0; trial < 300; ++trial) {
    std::string bytes(random.Index(1500), '\0');
    for (char& c : bytes) c = static_cast<char>(random.Index(256));
    ExpectParsesOrThrowsError(bytes, "random bytes");
    std::string mutated = kGood;
    for (int k = 0; k < 3; ++k)
      mutated[random.Index(mutated.size())] = static_cast<char>(random.Index(256));
    ExpectParsesOrThrowsError(mutated, "mutated");
  }
  for (std::size_t n = 0; n < kGood.size(); ++n)
    ExpectParsesOrThrowsError(kGood.substr(0, n), "truncated");
}

TEST(ReadTrc, TruncatedRealFileFailsCleanly) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::string text = ReadFileToString(testing::SharedDataFile(kPose2SimTrc));
  int failures = 0;
  for (std::size_t n = 0; n < text.size(); n += 997) {
    try {
      ParseTrc(text.substr(0, n), "cut.trc");
    } catch (const ParseError&) {
      ++failures;
    }
  }
  // Every cut before the end loses rows (or values): all must fail.
  EXPECT_EQ(failures, static_cast<int>((text.size() + 996) / 997));
}

// WriteTrc writes OpenSim's layout (the lines OpenSim's own files have) and reads back exactly.
TEST(WriteTrc, OpenSimLayoutAndExactRoundTrip) {
  const MarkerTrajectories good = ParseTrc(kGood, "small.trc");
  const std::filesystem::path path = testing::MakeTempDir() / "out.trc";
  TrcWriteOptions options;
  options.first_frame_number = 5;
  WriteTrc(path, good, options);
  const std::string text = ReadFileToString(path);
  const std::vector<std::string> expected_lines = {
      "PathFileType\t4\t(X/Y/Z)\tout.trc",
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\t"
      "OrigNumFrames",
      "100\t100\t3\t2\tmm\t100\t5\t3",
      "Frame#\tTime\tHead\t\t\tToe\t\t",
      "\t\tX1\tY1\tZ1\tX2\tY2\tZ2",
      ""};
  std::size_t at = 0;
  for (const std::string& line : expected_lines) {
    const std::size_t end = text.find('\n', at);
    ASSERT_NE(end, std::string::npos);
    EXPECT_EQ(text.substr(at, end - at), line);
    at = end + 1;
  }
  EXPECT_EQ(text.substr(at, 7), "5\t0\t100");  // Frame# from first_frame_number, Time, X1 [mm]
  EXPECT_NE(text.find("\n6\t0.01\t"), std::string::npos);
  EXPECT_NE(text.find("\t\t\t\n"), std::string::npos);  // the missing marker: empty fields
  const MarkerTrajectories read = ReadTrc(path);
  EXPECT_EQ(read.marker_names, good.marker_names);
  EXPECT_EQ(read.times_s, good.times_s);
  ASSERT_EQ(read.NumFrames(), good.NumFrames());
  for (int k = 0; k < read.NumFrames(); ++k)
    for (int m = 0; m < read.NumMarkers(); ++m) {
      for (int axis = 0; axis < 3; ++axis) {
        const double a = read.positions[k][m][axis], b = good.positions[k][m][axis];
        if (std::isnan(b)) {
          EXPECT_TRUE(std::isnan(a));
        } else {
          EXPECT_NEAR(a, b, 1e-15);
        }
      }
    }
  // Metres too, with times from the rate when none are given.
  MarkerTrajectories untimed = good;
  untimed.times_s.clear();
  options.units = "m";
  WriteTrc(path, untimed, options);
  const MarkerTrajectories metres = ReadTrc(path);
  EXPECT_EQ(metres.units, "m");
  EXPECT_DOUBLE_EQ(metres.times_s[2], 0.02);
  EXPECT_EQ(metres.positions[0][1], good.positions[0][1]);
}

TEST(WriteTrc, RefusesBadInputBeforeWriting) {
  const MarkerTrajectories good = ParseTrc(kGood, "small.trc");
  const std::filesystem::path path = testing::MakeTempDir() / "bad.trc";
  auto refuses = [&](MarkerTrajectories t, const std::string& units, const std::string& message) {
    TrcWriteOptions options;
    options.units = units;
    try {
      WriteTrc(path, t, options);
      ADD_FAILURE() << "accepted: " << message;
    } catch (const InvalidInputError& error) {
      EXPECT_THAT(error.what(), HasSubstr(message));
    }
    EXPECT_FALSE(std::filesystem::exists(path));
  };
  refuses(good, "inch", "not one of m, cm, mm");
  MarkerTrajectories t = good;
  t.marker_names[0] = "left hand";
  refuses(t, "mm", "holds a tab, space, newline");
  t = good;
  t.positions[0][0].y() = std::nan("");
  refuses(t, "mm", "all three NaN");
  t = good;
  t.positions[1].pop_back();
  refuses(t, "mm", "has 1 markers, expected 2");
  t = good;
  t.frame_rate_hz = -1;
  refuses(t, "mm", "frame rate -1");
}

}  // namespace
}  // namespace markerless
