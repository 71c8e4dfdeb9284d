// The libFuzzer entry point of fuzz_<name>: MARKERLESS_FUZZ_TARGET names the target
// (src/markerless/fuzz/CMakeLists.txt compiles this file once per target).
#include <cstdio>
#include <cstdlib>

#include "markerless/fuzz/fuzz_targets.h"

namespace {

const markerless::fuzz::FuzzTarget& Target() {
  static const markerless::fuzz::FuzzTarget* target =
      markerless::fuzz::FindFuzzTarget(MARKERLESS_FUZZ_TARGET);
  if (target == nullptr) {
    std::fprintf(stderr, "fuzz: unknown target '%s'\n", MARKERLESS_FUZZ_TARGET);
    std::abort();
  }
  return *target;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Target().run({data, size});
  return 0;
}
