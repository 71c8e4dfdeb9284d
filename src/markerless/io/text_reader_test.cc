#include "markerless/io/text_reader.h"

#include <gtest/gtest.h>

#include "markerless/util/error.h"

namespace markerless {
namespace {

TEST(TextReader, SkipsBlankAndCommentLinesAndCountsLines) {
  TextReader reader("# comment\n\n  a 1.5 -2\r\n\tb\n", "x.txt");
  ASSERT_TRUE(reader.NextLine());
  EXPECT_EQ(reader.line_number(), 3u);
  ASSERT_EQ(reader.NumTokens(), 3u);
  EXPECT_EQ(reader.token(0), "a");
  EXPECT_DOUBLE_EQ(reader.Number(1), 1.5);
  EXPECT_DOUBLE_EQ(reader.Number(2), -2.0);
  ASSERT_TRUE(reader.NextLine());
  EXPECT_EQ(reader.token(0), "b");
  reader.UnreadLine();
  ASSERT_TRUE(reader.NextLine());
  EXPECT_EQ(reader.line_number(), 4u);
  EXPECT_FALSE(reader.NextLine());
}

TEST(TextReader, BadNumbersNameFileLineAndToken) {
  TextReader reader("v 1.0 nan 3x\n", "motion.amc");
  ASSERT_TRUE(reader.NextLine());
  try {
    reader.Number(2);
    FAIL();
  } catch (const ParseError& error) {
    EXPECT_EQ(error.line(), 1u);
    EXPECT_NE(std::string(error.what()).find("motion.amc:1"), std::string::npos);
    EXPECT_NE(std::string(error.what()).find("nan"), std::string::npos);
  }
  EXPECT_THROW(reader.Number(3), ParseError);
  EXPECT_THROW(reader.Number(9), ParseError);
  EXPECT_THROW(reader.Integer(1), ParseError);
}

}  // namespace
}  // namespace markerless

namespace markerless {
namespace {

TEST(CsvLine, SplitsAtCommasAndTrimsBlanks) {
  EXPECT_EQ(SplitCsvLine(" a , b,,c\r"), (std::vector<std::string_view>{"a", "b", "", "c"}));
  EXPECT_EQ(SplitCsvLine(""), (std::vector<std::string_view>{""}));
  EXPECT_EQ(SplitCsvLine("x,"), (std::vector<std::string_view>{"x", ""}));
  EXPECT_EQ(TrimBlanks(" \t z \r"), "z");
  EXPECT_EQ(TrimBlanks("  "), "");
}

}  // namespace
}  // namespace markerless
