// Writing an output folder atomically.
//
// Everything is written into "<final>.partial" (created fresh: a stale one left by an earlier
// crash is removed), and Commit() renames it to <final>. When <final> already exists the
// constructor throws InvalidInputError unless `overwrite`, in which case Commit() replaces it
// (the old folder is moved aside first and removed only once the new one is in place). Destroyed
// without Commit() (an exception, an early return), the staging folder is removed, so a failure
// leaves neither a half-written <final> nor a .partial folder.
//
//   StagedDirectory out(options.out, options.overwrite);
//   WritePng(out.staging() / "a.png", image);   // ... write everything under staging()
//   out.Commit();                               // <final> appears complete, or not at all
#pragma once

#include <filesystem>

namespace markerless {

class StagedDirectory {
 public:
  // InvalidInputError: empty path, <final> exists and !overwrite, or <final> exists and is not a
  // folder (never replaced). IoError when the staging folder cannot be created.
  StagedDirectory(std::filesystem::path final_path, bool overwrite);
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;
  ~StagedDirectory();  // removes the staging folder unless committed; never throws

  const std::filesystem::path& staging() const { return staging_; }
  const std::filesystem::path& final_path() const { return final_path_; }
  bool committed() const { return committed_; }

  // Renames staging() to final_path(), replacing an existing folder when overwrite was given.
  // InvalidInputError when a folder appeared at final_path() meanwhile and !overwrite, or on a
  // second Commit(); IoError when a rename fails (the previous <final> is then restored).
  void Commit();

 private:
  std::filesystem::path final_path_;
  std::filesystem::path staging_;
  bool overwrite_ = false;
  bool committed_ = false;
};

}  // namespace markerless
