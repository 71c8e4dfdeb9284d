#include "markerless/util/data_path.h"

#include <cstdlib>

namespace markerless {

std::filesystem::path SharedDataDirSetting() {
  if (const char* value = std::getenv("MARKERLESS_DATA"); value && *value) return value;
  if (const char* value = std::getenv("MARKERLESS_DEFAULT_DATA_DIR"); value && *value) return value;
  return "../shared/data";
}

std::optional<std::filesystem::path> SharedDataDir() {
  std::filesystem::path dir = SharedDataDirSetting();
  std::error_code error;
  if (!std::filesystem::is_directory(dir, error)) return std::nullopt;
  return dir;
}

}  // namespace markerless
