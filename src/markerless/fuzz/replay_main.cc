// fuzz_replay TARGET PATH...: runs fuzz target TARGET on every file under the PATHs (folders are
// walked recursively, in sorted order), as CTest does with the seed corpora corpus/TARGET/ of
// this folder and any crash reproducers kept there. Exit 0 when every input returned; an input that makes the
// parser throw anything but a markerless::Error ends the program (std::terminate, non-zero exit)
// after its name is printed. `fuzz_replay --list` prints the targets and what they parse;
// `fuzz_replay --check-corpora FOLDER NAME...` fails unless every target has a seed folder there
// and the NAMEs are exactly the targets.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "markerless/fuzz/fuzz_targets.h"

namespace {

std::vector<std::filesystem::path> InputFiles(const std::filesystem::path& path) {
  std::vector<std::filesystem::path> files;
  if (std::filesystem::is_directory(path)) {
    for (const auto& entry : std::filesystem::recursive_directory_iterator(path))
      if (entry.is_regular_file()) files.push_back(entry.path());
  } else {
    files.push_back(path);
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

int main(int argc, char** argv) {
  using markerless::fuzz::FuzzTarget;
  if (argc == 2 && std::string(argv[1]) == "--list") {
    for (const FuzzTarget& target : markerless::fuzz::FuzzTargets())
      std::printf("%-22.*s %.*s\n", static_cast<int>(target.name.size()), target.name.data(),
                  static_cast<int>(target.description.size()), target.description.data());
    return 0;
  }
  if (argc >= 3 && std::string(argv[1]) == "--check-corpora") {
    // Every target has a non-empty seed folder under argv[2], and the names after it (the build's
    // list, which names the CTest replays) are exactly the targets.
    int problems = 0;
    std::vector<std::string> listed(argv + 3, argv + argc);
    for (const FuzzTarget& target : markerless::fuzz::FuzzTargets()) {
      const std::string name(target.name);
      const std::filesystem::path folder = std::filesystem::path(argv[2]) / name;
      if (!std::filesystem::is_directory(folder) || std::filesystem::is_empty(folder)) {
        std::fprintf(stderr, "fuzz_replay: target '%s' has no seed corpus in %s\n", name.c_str(),
                     folder.c_str());
        ++problems;
      }
      const auto it = std::find(listed.begin(), listed.end(), name);
      if (it == listed.end()) {
        std::fprintf(stderr, "fuzz_replay: target '%s' is missing from MARKERLESS_FUZZ_TARGETS\n",
                     name.c_str());
        ++problems;
      } else {
        listed.erase(it);
      }
    }
    for (const std::string& name : listed) {
      std::fprintf(stderr, "fuzz_replay: MARKERLESS_FUZZ_TARGETS names '%s', not a target\n",
                   name.c_str());
      ++problems;
    }
    return problems == 0 ? 0 : 1;
  }
  if (argc < 3) {
    std::fprintf(stderr,
                 "usage: fuzz_replay TARGET PATH... | fuzz_replay --list | "
                 "fuzz_replay --check-corpora FOLDER NAME...\n");
    return 1;
  }
  const FuzzTarget* target = markerless::fuzz::FindFuzzTarget(argv[1]);
  if (target == nullptr) {
    std::fprintf(stderr, "fuzz_replay: unknown target '%s' (fuzz_replay --list)\n", argv[1]);
    return 1;
  }
  std::size_t count = 0;
  for (int a = 2; a < argc; ++a) {
    if (!std::filesystem::exists(argv[a])) {
      std::fprintf(stderr, "fuzz_replay: '%s' does not exist\n", argv[a]);
      return 1;
    }
    for (const std::filesystem::path& file : InputFiles(argv[a])) {
      std::ifstream in(file, std::ios::binary);
      const std::vector<std::uint8_t> data((std::istreambuf_iterator<char>(in)),
                                           std::istreambuf_iterator<char>());
      std::fprintf(stderr, "fuzz_replay %s: %s (%zu bytes)\n", argv[1], file.c_str(), data.size());
      target->run(data);
      ++count;
    }
  }
  if (count == 0) {
    std::fprintf(stderr, "fuzz_replay %s: no input files (an empty corpus tests nothing)\n",
                 argv[1]);
    return 1;
  }
  std::printf("fuzz_replay %s: %zu inputs, all accepted or rejected with a markerless::Error\n",
              argv[1], count);
  return 0;
}
