#include "markerless/util/staged_directory.h"

#include <system_error>

#include "markerless/util/error.h"

namespace markerless {

namespace fs = std::filesystem;

namespace {

// "out/" and "out/." name the folder "out": strip trailing separators and dots so that the
// staging folder is a sibling ("out.partial"), not a child.
fs::path NormalizeFolderPath(fs::path path) {
  path = path.lexically_normal();
  while (!path.empty() && !path.has_filename() && path.has_parent_path() &&
         path.parent_path() != path) {
    path = path.parent_path();
  }
  return path;
}

}  // namespace

StagedDirectory::StagedDirectory(fs::path final_path, bool overwrite)
    : final_path_(NormalizeFolderPath(std::move(final_path))), overwrite_(overwrite) {
  if (final_path_.empty() || !final_path_.has_filename() || final_path_.filename() == "." ||
      final_path_.filename() == "..") {
    MARKERLESS_THROW(InvalidInputError, "'{}' is not a usable output folder name",
                     final_path_.string());
  }
  std::error_code error;
  const fs::file_status status = fs::symlink_status(final_path_, error);
  if (fs::exists(status)) {
    if (!fs::is_directory(status)) {
      MARKERLESS_THROW(InvalidInputError, "{} exists and is not a folder; not replacing it",
                       final_path_.string());
    }
    if (!overwrite_) {
      MARKERLESS_THROW(InvalidInputError, "{} exists; pass --overwrite to replace it",
                       final_path_.string());
    }
  }
  staging_ = final_path_;
  staging_ += ".partial";
  fs::remove_all(staging_, error);  // a stale staging folder from an earlier crash
  if (error) {
    MARKERLESS_THROW(IoError, "{}: cannot remove the stale staging folder: {}", staging_.string(),
                     error.message());
  }
  fs::create_directories(staging_, error);
  if (error) {
    MARKERLESS_THROW(IoError, "{}: cannot create the staging folder: {}", staging_.string(),
                     error.message());
  }
}

StagedDirectory::~StagedDirectory() {
  if (committed_) return;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);
}

void StagedDirectory::Commit() {
  if (committed_) MARKERLESS_THROW(InvalidInputError, "{}: committed twice", final_path_.string());
  std::error_code error;
  fs::path previous;  // the replaced folder, moved aside until the new one is in place
  if (fs::exists(fs::symlink_status(final_path_, error))) {
    if (!overwrite_) {
      MARKERLESS_THROW(InvalidInputError,
                       "{} appeared while it was being written; not replacing it",
                       final_path_.string());
    }
    previous = final_path_;
    previous += ".replaced";
    fs::remove_all(previous, error);
    fs::rename(final_path_, previous, error);
    if (error) {
      MARKERLESS_THROW(IoError, "{}: cannot move the existing folder aside: {}",
                       final_path_.string(), error.message());
    }
  }
  fs::rename(staging_, final_path_, error);
  if (error) {
    const std::string message = error.message();
    if (!previous.empty()) fs::rename(previous, final_path_, error);  // restore
    MARKERLESS_THROW(IoError, "{}: cannot rename {} into place: {}", final_path_.string(),
                     staging_.string(), message);
  }
  committed_ = true;
  if (!previous.empty()) fs::remove_all(previous, error);
}

}  // namespace markerless
