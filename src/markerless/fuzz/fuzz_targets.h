// Fuzz targets: one entry per parser of a user file. Each takes the bytes of one file, feeds them
// to the parser the way the tool does (in memory where the parser takes text, else through a
// temporary file with the extension the tool expects) and returns normally when the parser
// accepts the input or rejects it with a markerless::Error (ParseError, InvalidInputError,
// IoError): the messages a person sees. Anything else — another exception type, which the CLI
// would print as an internal error, a markerless::Error carrying a MARKERLESS_CHECK's internal
// text, a crash, a sanitizer report, a hang, an allocation the input's size does not justify —
// is a bug the fuzzer reports.
//
// Built two ways (CMakeLists.txt here): as libFuzzer programs fuzz_<name> (clang, scripts/fuzz.sh),
// and as fuzz_replay, which CTest runs on the seed corpora corpus/<name>/ of this folder.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace markerless::fuzz {

struct FuzzTarget {
  std::string_view name;         // fuzz_<name>, seed folder corpus/<name>/
  std::string_view description;  // the file it parses, for the README's table
  void (*run)(std::span<const std::uint8_t> data);
};

const std::vector<FuzzTarget>& FuzzTargets();
const FuzzTarget* FindFuzzTarget(std::string_view name);  // nullptr when unknown

}  // namespace markerless::fuzz
