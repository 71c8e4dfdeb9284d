// The main() body shared by the Google Benchmark programs (header-only: it reads the
// MARKERLESS_DEFAULT_DATA_DIR compile definition that markerless_add_benchmark gives each
// benchmark target). Include it from the benchmark's .cc only:
//   int main(int argc, char** argv) {
//     return markerless::testing::RunBenchmarks(argc, argv, markerless::RegisterAll);
//   }
#pragma once

#include <benchmark/benchmark.h>

#include <cstdlib>

namespace markerless::testing {

// Sets $MARKERLESS_DEFAULT_DATA_DIR (unless already set) so that SharedDataDir() finds the data
// folder, parses the --benchmark_* flags, calls `register_all` to register the benchmarks, runs
// the selected ones and returns the exit status (1 for an unrecognised argument).
inline int RunBenchmarks(int argc, char** argv, void (*register_all)()) {
#ifdef MARKERLESS_DEFAULT_DATA_DIR
  setenv("MARKERLESS_DEFAULT_DATA_DIR", MARKERLESS_DEFAULT_DATA_DIR, /*overwrite=*/0);
#endif
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  register_all();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

}  // namespace markerless::testing
