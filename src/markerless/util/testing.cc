#include "markerless/util/testing.h"

#include <cstdlib>

namespace markerless::testing {

std::filesystem::path MakeTempDir() {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = "markerless_test";
  if (info) name += std::string("_") + info->test_suite_name() + "_" + info->name();
  for (char& c : name)
    if (c == '/') c = '_';
  std::filesystem::path dir = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::filesystem::path SharedDataFile(const std::string& relative) {
  return SharedDataDirSetting() / relative;
}

bool SharedDataRequired() {
  const char* value = std::getenv("MARKERLESS_REQUIRE_DATA");
  return value && *value && std::string(value) != "0";
}

}  // namespace markerless::testing
