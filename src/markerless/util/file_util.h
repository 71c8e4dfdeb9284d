// File helpers: reading whole files, and writing outputs atomically (a temporary file renamed
// into place), so that a failure never leaves a partial output file behind.
#pragma once

#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string>

namespace markerless {

// The whole file as a string; IoError naming the path when it cannot be read.
std::string ReadFileToString(const std::filesystem::path& path);

// Writes `path` by calling write(stream) on a temporary file beside it, then renames it into
// place. If write throws or the stream fails, the temporary is removed, `path` is untouched and
// the exception propagates (IoError for stream failures).
void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(std::ostream&)>& write, bool binary = false);

// Lower-case extension with the dot, e.g. ".bvh".
std::string LowerExtension(const std::filesystem::path& path);

}  // namespace markerless
