#include "markerless/util/file_util.h"

#include <algorithm>
#include <fstream>
#include <random>
#include <sstream>

#include "markerless/util/error.h"
#include "markerless/util/random.h"

namespace markerless {

std::string ReadFileToString(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) MARKERLESS_THROW(IoError, "{}: cannot open file for reading", path.string());
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) MARKERLESS_THROW(IoError, "{}: read error", path.string());
  return buffer.str();
}

void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(std::ostream&)>& write, bool binary) {
  // A name unique to this call, in the same folder so that rename() is atomic.
  static thread_local RandomStream names(std::random_device{}());
  std::filesystem::path temporary = path;
  temporary += fmt::format(".tmp{:08x}", names.Bits() & 0xffffffffu);
  try {
    {
      std::ofstream out(temporary, binary ? std::ios::binary | std::ios::trunc : std::ios::trunc);
      if (!out) MARKERLESS_THROW(IoError, "{}: cannot open file for writing", path.string());
      write(out);
      out.flush();
      if (!out) MARKERLESS_THROW(IoError, "{}: write error", path.string());
    }
    std::error_code rename_error;
    std::filesystem::rename(temporary, path, rename_error);
    if (rename_error)
      MARKERLESS_THROW(IoError, "{}: cannot replace the file: {}", path.string(),
                       rename_error.message());
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw;
  }
}

std::string LowerExtension(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

}  // namespace markerless
