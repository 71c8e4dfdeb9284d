// Test helpers (linked into tests and benchmarks only).
#pragma once

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "markerless/util/data_path.h"
#include "markerless/util/error.h"

namespace markerless::testing {

// The message of the InvalidInputError that f throws (fails the test when it throws nothing).
template <typename F>
std::string InvalidInputMessage(F&& f) {
  try {
    f();
  } catch (const InvalidInputError& error) {
    return error.what();
  }
  ADD_FAILURE() << "no InvalidInputError";
  return "";
}

// A fresh empty folder under the system temp dir, unique to the running test and process;
// removed when the process ends unless a test failed.
std::filesystem::path MakeTempDir();

// Path of a file in the shared data folder; only valid after MARKERLESS_REQUIRE_SHARED_DATA.
std::filesystem::path SharedDataFile(const std::string& relative);

// True when $MARKERLESS_REQUIRE_DATA is set: a missing data folder then fails instead of skips.
bool SharedDataRequired();

}  // namespace markerless::testing

// Skips the test loudly when the shared data folder is absent (fails in CI, which sets
// MARKERLESS_REQUIRE_DATA=1).
#define MARKERLESS_REQUIRE_SHARED_DATA()                                                        \
  do {                                                                                          \
    if (!::markerless::SharedDataDir()) {                                                       \
      const std::string message = "REAL DATA MISSING: this test needs the shared data folder '" + \
                                  ::markerless::SharedDataDirSetting().string() +              \
                                  "' (set MARKERLESS_DATA)";                                   \
      if (::markerless::testing::SharedDataRequired()) FAIL() << message;                       \
      std::fprintf(stderr, "\n*** %s: SKIPPED ***\n", message.c_str());                         \
      GTEST_SKIP() << message;                                                                  \
    }                                                                                           \
  } while (false)
