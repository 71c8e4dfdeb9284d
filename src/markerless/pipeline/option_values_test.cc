#include "markerless/pipeline/option_values.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "markerless/pipeline/motion_input.h"
#include "markerless/util/error.h"

namespace markerless {
namespace {

using ::testing::HasSubstr;

std::string ErrorOf(const std::string& spec, int frames) {
  try {
    ParseFrameRange(spec, frames);
  } catch (const InvalidInputError& error) {
    return error.what();
  }
  return "NO ERROR";
}

// The one frame-range rule of every command: N = the first N, A:B with both ends included,
// A: = from A to the last, :B = from the first to B.
TEST(FrameRange, OneRuleForEveryCommand) {
  EXPECT_EQ(ParseFrameRange("", 10), (FrameRange{0, 9}));
  EXPECT_EQ(ParseFrameRange("3", 10), (FrameRange{0, 2}));
  EXPECT_EQ(ParseFrameRange("10", 10), (FrameRange{0, 9}));
  EXPECT_EQ(ParseFrameRange("2:5", 10), (FrameRange{2, 5}));
  EXPECT_EQ(ParseFrameRange("2:5", 10).Count(), 4);
  EXPECT_EQ(ParseFrameRange("7:7", 10), (FrameRange{7, 7}));
  EXPECT_EQ(ParseFrameRange("3:", 10), (FrameRange{3, 9}));
  EXPECT_EQ(ParseFrameRange(":4", 10), (FrameRange{0, 4}));
  EXPECT_EQ(ParseFrameRange(" 0:9 ", 10), (FrameRange{0, 9}));
  for (const char* bad : {"0", "11", "5:10", "6:2", "-1:3", "a:b", "1:2:3", "1.5:3", ":", "x",
                          "3-5", "1e1"})
    EXPECT_THROW(ParseFrameRange(bad, 10), InvalidInputError) << bad;
  EXPECT_THROW(ParseFrameRange("", 0), InvalidInputError);
  // Messages for a person: no internal check text or source location.
  for (const char* bad : {"0", "5:10", "a:b", "x"}) {
    EXPECT_THAT(ErrorOf(bad, 10), ::testing::Not(HasSubstr("check '"))) << bad;
    EXPECT_THAT(ErrorOf(bad, 10), ::testing::Not(HasSubstr(".cc:"))) << bad;
  }
}

TEST(FrameRange, OverTheFramesAvailable) {
  // E.g. the frames a result tracked: indices stay absolute, N counts from the first available.
  const FrameRange tracked{4, 9};
  EXPECT_EQ(ParseFrameRange("", tracked), tracked);
  EXPECT_EQ(ParseFrameRange("2", tracked), (FrameRange{4, 5}));
  EXPECT_EQ(ParseFrameRange(":6", tracked), (FrameRange{4, 6}));
  EXPECT_EQ(ParseFrameRange("8:", tracked), (FrameRange{8, 9}));
  EXPECT_THROW(ParseFrameRange("3:5", tracked), InvalidInputError);
  EXPECT_THROW(ParseFrameRange("7", tracked), InvalidInputError);
}

TEST(FrameRange, ErrorsNameTheFlagTheValueAndTheFrames) {
  const std::string range = ErrorOf("5:99", 8);
  EXPECT_THAT(range, HasSubstr("--frames 5:99"));
  EXPECT_THAT(range, HasSubstr("0..7"));
  EXPECT_THAT(range, HasSubstr("both ends"));
  const std::string count = ErrorOf("9", 8);
  EXPECT_THAT(count, HasSubstr("--frames 9"));
  EXPECT_THAT(count, HasSubstr("1..8"));
  EXPECT_THAT(ErrorOf("abc", 8), HasSubstr("'abc'"));
  try {
    ParseFrameRange("1:0", 8, "--sheet-frames");
    ADD_FAILURE() << "no error";
  } catch (const InvalidInputError& error) {
    EXPECT_THAT(error.what(), HasSubstr("--sheet-frames 1:0"));
  }
}

TEST(OptionValues, SizesTriplesAndUp) {
  EXPECT_EQ(ParseImageSize("640x480"), std::make_pair(640, 480));
  EXPECT_EQ(ParseImageSize("1x1"), std::make_pair(1, 1));
  for (const char* bad : {"640", "640x", "x480", "0x480", "640x-1", "64.5x48", "640x480x3",
                          "abcxdef", "99999x10"})
    EXPECT_THROW(ParseImageSize(bad), InvalidInputError) << bad;
  EXPECT_EQ(ParseTriple("0.5,10,0.01", "--calib-error"), (std::array<double, 3>{0.5, 10, 0.01}));
  EXPECT_EQ(ParseTriple("-1,2e-3,0", "--offset"), (std::array<double, 3>{-1, 0.002, 0}));
  for (const char* bad : {"", "1,2", "1,2,3,4", "1,,3", "a,b,c", "1,2,nan", "1;2;3"})
    EXPECT_THROW(ParseTriple(bad, "--offset"), InvalidInputError) << bad;
  EXPECT_EQ(ParseWorldUp("y"), Eigen::Vector3d::UnitY());
  EXPECT_EQ(ParseWorldUp("z"), Eigen::Vector3d::UnitZ());
  EXPECT_THROW(ParseWorldUp("x"), InvalidInputError);
}
TEST(MotionInput, OneSyntaxForBvhAndAmc) {
  EXPECT_EQ(MotionInput{.motion = "walk.bvh"}.Files(),
            (std::vector<std::filesystem::path>{"walk.bvh"}));
  EXPECT_EQ((MotionInput{.motion = "07_05.AMC", .skeleton = "07.asf"}.Files()),
            (std::vector<std::filesystem::path>{"07.asf", "07_05.AMC"}));
  EXPECT_EQ((MotionInput{.motion = "07_05.amc", .skeleton = "07.asf"}.Description()),
            "07.asf + 07_05.amc");
  EXPECT_THROW(MotionInput{}.Files(), InvalidInputError);                         // no motion
  EXPECT_THROW((MotionInput{.motion = "a.bvh", .skeleton = "s.asf"}.Files()), InvalidInputError);
  EXPECT_THROW(MotionInput{.motion = "a.amc"}.Files(), InvalidInputError);        // no ASF
  EXPECT_THROW((MotionInput{.motion = "a.amc", .skeleton = "s.bvh"}.Files()), InvalidInputError);
  EXPECT_THROW(MotionInput{.motion = "a.trc"}.Files(), InvalidInputError);
}

}  // namespace
}  // namespace markerless
