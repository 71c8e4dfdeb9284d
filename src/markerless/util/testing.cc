#include "markerless/util/testing.h"

#include <unistd.h>

#include <cstdlib>
#include <mutex>
#include <system_error>
#include <vector>

namespace markerless::testing {
namespace {

// The folders MakeTempDir made in this process. They are removed when the process ends if every
// test passed (a failing test's files are kept for a look, and the path is in its output).
class TempDirRegistry {
 public:
  void Add(const std::filesystem::path& dir) {
    std::lock_guard<std::mutex> lock(mutex_);
    dirs_.push_back(dir);
  }
  ~TempDirRegistry() {
    const ::testing::UnitTest* unit = ::testing::UnitTest::GetInstance();
    if (unit && unit->Failed()) return;
    for (const std::filesystem::path& dir : dirs_) {
      std::error_code ignored;
      std::filesystem::remove_all(dir, ignored);
    }
  }

 private:
  std::mutex mutex_;
  std::vector<std::filesystem::path> dirs_;
};

TempDirRegistry& Registry() {
  static TempDirRegistry registry;
  return registry;
}

}  // namespace

std::filesystem::path MakeTempDir() {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  // The process id keeps two runs of the same test (e.g. a release and a sanitizer build side by
  // side) out of each other's folders.
  std::string name = "markerless_test_" + std::to_string(::getpid());
  if (info) name += std::string("_") + info->test_suite_name() + "_" + info->name();
  for (char& c : name)
    if (c == '/') c = '_';
  std::filesystem::path dir = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  Registry().Add(dir);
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
