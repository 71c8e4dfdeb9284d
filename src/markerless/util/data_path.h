// The one setting through which tests, benchmarks and tools find the real data:
// $MARKERLESS_DATA if set, else $MARKERLESS_DEFAULT_DATA_DIR (set by CTest), else ../shared/data.
#pragma once

#include <filesystem>
#include <optional>

namespace markerless {

// The shared data folder if it exists, std::nullopt otherwise.
std::optional<std::filesystem::path> SharedDataDir();

// The folder that would be used (whether or not it exists), for messages.
std::filesystem::path SharedDataDirSetting();

}  // namespace markerless
