#include "markerless/util/file_util.h"

#include <fstream>

#include <gtest/gtest.h>

#include "markerless/util/error.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

TEST(WriteFileAtomically, WritesAndReadsBack) {
  const auto dir = testing::MakeTempDir();
  WriteFileAtomically(dir / "a.txt", [](std::ostream& out) { out << "hello\n"; });
  EXPECT_EQ(ReadFileToString(dir / "a.txt"), "hello\n");
}

TEST(WriteFileAtomically, FailureLeavesExistingFileAndNoTemporary) {
  const auto dir = testing::MakeTempDir();
  WriteFileAtomically(dir / "a.txt", [](std::ostream& out) { out << "old"; });
  EXPECT_THROW(WriteFileAtomically(dir / "a.txt",
                                   [](std::ostream& out) {
                                     out << "partial";
                                     throw InvalidInputError("bad value");
                                   }),
               InvalidInputError);
  EXPECT_EQ(ReadFileToString(dir / "a.txt"), "old");
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

TEST(WriteFileAtomically, TargetThatIsAFolderIsAnIoErrorAndLeavesNoTemporary) {
  const auto dir = testing::MakeTempDir();
  std::filesystem::create_directories(dir / "taken" / "inside");
  EXPECT_THROW(WriteFileAtomically(dir / "taken", [](std::ostream& out) { out << "x"; }), IoError);
  int entries = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    (void)entry;
    ++entries;
  }
  EXPECT_EQ(entries, 1);
}

TEST(ReadFileToString, MissingFileNamesPath) {
  try {
    ReadFileToString("/nonexistent/dir/file.bvh");
    FAIL();
  } catch (const IoError& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/dir/file.bvh"), std::string::npos);
  }
}

TEST(ParseError, MessageHasPathAndLine) {
  ParseError error("walk.amc", 12, "expected 3 values");
  EXPECT_STREQ(error.what(), "walk.amc:12: expected 3 values");
  EXPECT_EQ(error.line(), 12u);
}

TEST(Check, MessageNamesValue) {
  try {
    const double value = -1;
    MARKERLESS_CHECK(value >= 0, "value must be >= 0, got {}", value);
    FAIL();
  } catch (const InvalidInputError& error) {
    EXPECT_NE(std::string(error.what()).find("got -1"), std::string::npos);
  }
}

}  // namespace
}  // namespace markerless
