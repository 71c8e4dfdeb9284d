#include "markerless/util/staged_directory.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <stdexcept>
#include <string>

#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

void WriteText(const fs::path& path, const std::string& text) {
  WriteFileAtomically(path, [&](std::ostream& out) { out << text; });
}

fs::path Partial(const fs::path& final_path) {
  fs::path staging = final_path;
  staging += ".partial";
  return staging;
}

TEST(StagedDirectory, CommitMovesEverythingIntoPlace) {
  const fs::path out = testing::MakeTempDir() / "capture";
  {
    StagedDirectory staged(out, /*overwrite=*/false);
    EXPECT_EQ(staged.final_path(), out);
    EXPECT_EQ(staged.staging(), Partial(out));
    EXPECT_TRUE(fs::is_directory(staged.staging()));
    EXPECT_FALSE(fs::exists(out));
    fs::create_directories(staged.staging() / "frames" / "cam1");
    WriteText(staged.staging() / "frames" / "cam1" / "a.txt", "hello");
    WriteText(staged.staging() / "capture.json", "{}");
    EXPECT_FALSE(fs::exists(out));  // nothing visible before Commit
    staged.Commit();
    EXPECT_TRUE(staged.committed());
    EXPECT_THROW(staged.Commit(), InvalidInputError);
  }
  EXPECT_EQ(ReadFileToString(out / "frames" / "cam1" / "a.txt"), "hello");
  EXPECT_EQ(ReadFileToString(out / "capture.json"), "{}");
  EXPECT_FALSE(fs::exists(Partial(out)));
}

TEST(StagedDirectory, RefusesAnExistingFolderWithoutOverwrite) {
  const fs::path out = testing::MakeTempDir() / "capture";
  fs::create_directories(out);
  WriteText(out / "old.txt", "old");
  try {
    StagedDirectory staged(out, /*overwrite=*/false);
    ADD_FAILURE() << "accepted an existing folder";
  } catch (const InvalidInputError& error) {
    EXPECT_THAT(error.what(), HasSubstr(out.string()));
    EXPECT_THAT(error.what(), HasSubstr("--overwrite"));
  }
  EXPECT_EQ(ReadFileToString(out / "old.txt"), "old");  // untouched
  EXPECT_FALSE(fs::exists(Partial(out)));
}

TEST(StagedDirectory, OverwriteReplacesTheOldFolderOnlyAtCommit) {
  const fs::path out = testing::MakeTempDir() / "capture";
  fs::create_directories(out / "sub");
  WriteText(out / "old.txt", "old");
  WriteText(out / "sub" / "x.txt", "x");
  {
    StagedDirectory staged(out, /*overwrite=*/true);
    WriteText(staged.staging() / "new.txt", "new");
    EXPECT_EQ(ReadFileToString(out / "old.txt"), "old");  // still there while writing
    staged.Commit();
  }
  EXPECT_EQ(ReadFileToString(out / "new.txt"), "new");
  EXPECT_FALSE(fs::exists(out / "old.txt"));  // replaced, not merged
  EXPECT_FALSE(fs::exists(out / "sub"));
  EXPECT_FALSE(fs::exists(Partial(out)));
  fs::path replaced = out;
  replaced += ".replaced";
  EXPECT_FALSE(fs::exists(replaced));
}

TEST(StagedDirectory, OverwriteWithoutCommitKeepsTheOldFolder) {
  const fs::path out = testing::MakeTempDir() / "capture";
  fs::create_directories(out);
  WriteText(out / "old.txt", "old");
  try {
    StagedDirectory staged(out, /*overwrite=*/true);
    WriteText(staged.staging() / "new.txt", "new");
    throw std::runtime_error("failure while writing");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(ReadFileToString(out / "old.txt"), "old");
  EXPECT_FALSE(fs::exists(out / "new.txt"));
  EXPECT_FALSE(fs::exists(Partial(out)));
}

TEST(StagedDirectory, ExceptionBeforeCommitLeavesNothing) {
  const fs::path out = testing::MakeTempDir() / "capture";
  try {
    StagedDirectory staged(out, /*overwrite=*/false);
    fs::create_directories(staged.staging() / "frames" / "cam2");
    WriteText(staged.staging() / "frames" / "cam2" / "000000.png", "not really");
    throw InvalidInputError("motion longer than asked");
  } catch (const InvalidInputError& error) {
    EXPECT_THAT(error.what(), HasSubstr("motion longer"));
  }
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(Partial(out)));
}

TEST(StagedDirectory, StalePartialFromACrashIsReplaced) {
  const fs::path out = testing::MakeTempDir() / "capture";
  fs::create_directories(Partial(out) / "frames");
  WriteText(Partial(out) / "frames" / "stale.txt", "stale");
  {
    StagedDirectory staged(out, /*overwrite=*/false);
    EXPECT_FALSE(fs::exists(staged.staging() / "frames" / "stale.txt"));
    EXPECT_TRUE(fs::is_empty(staged.staging()));
    WriteText(staged.staging() / "fresh.txt", "fresh");
    staged.Commit();
  }
  EXPECT_FALSE(fs::exists(out / "frames"));
  EXPECT_EQ(ReadFileToString(out / "fresh.txt"), "fresh");
}

TEST(StagedDirectory, FolderAppearingMeanwhileIsNotClobbered) {
  const fs::path out = testing::MakeTempDir() / "capture";
  StagedDirectory staged(out, /*overwrite=*/false);
  fs::create_directories(out);
  WriteText(out / "other.txt", "someone else's");
  EXPECT_THROW(staged.Commit(), InvalidInputError);
  EXPECT_EQ(ReadFileToString(out / "other.txt"), "someone else's");
}

TEST(StagedDirectory, TrailingSeparatorAndParentsAndFiles) {
  const fs::path dir = testing::MakeTempDir();
  {
    // "a/b/out/" stages into "a/b/out.partial" (a sibling), creating the parents.
    StagedDirectory staged(dir / "a" / "b" / "out" / "", /*overwrite=*/false);
    EXPECT_EQ(staged.staging(), Partial(dir / "a" / "b" / "out"));
    staged.Commit();
  }
  EXPECT_TRUE(fs::is_directory(dir / "a" / "b" / "out"));
  // An existing regular file is never replaced, even with overwrite.
  WriteText(dir / "file", "data");
  EXPECT_THROW(StagedDirectory(dir / "file", true), InvalidInputError);
  EXPECT_EQ(ReadFileToString(dir / "file"), "data");
  EXPECT_THROW(StagedDirectory("", false), InvalidInputError);
  EXPECT_THROW(StagedDirectory("/", true), InvalidInputError);
}

}  // namespace
}  // namespace markerless
