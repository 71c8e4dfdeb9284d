// markerless: the command-line tool. `markerless --help` lists the commands; each has --help.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <new>
#include <string>

#include "markerless/exe/commands.h"
#include "markerless/util/error.h"

namespace markerless {

namespace {

void PrintUsage(std::FILE* out) {
  std::fprintf(out,
               "Markerless: markerless multi-view human motion capture.\n\n"
               "Usage: markerless <command> [options]   (markerless <command> --help for details)\n\n"
               "Commands:\n");
  for (const Command& command : Commands())
    std::fprintf(out, "  %-10s %s\n", command.name, command.summary);
  std::fprintf(out,
               "\nExit codes (every command): 0 success; 1 the command line does not parse; "
               "2 the input or\nthe system refused (the message says what and where); "
               "3 a bug in Markerless (please report it).\n");
}

}  // namespace
}  // namespace markerless

// Exit codes: commands.h (kExit*), documented in the README.
int main(int argc, char** argv) {
  using markerless::Commands;
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0 ||
      std::strcmp(argv[1], "help") == 0) {
    markerless::PrintUsage(stdout);
    return argc < 2 ? markerless::kExitUsage : markerless::kExitSuccess;
  }
  if (std::strcmp(argv[1], "--version") == 0) {
    std::printf("markerless 0.1.0\n");
    return markerless::kExitSuccess;
  }
  for (const markerless::Command& command : Commands()) {
    if (std::strcmp(argv[1], command.name) != 0) continue;
    std::string program = std::string("markerless ") + command.name;
    argv[1] = program.data();
    try {
      return command.run(argc - 1, argv + 1);
    } catch (const markerless::Error& error) {
      std::fprintf(stderr, "markerless %s: error: %s\n", command.name, error.what());
      return markerless::kExitInputError;
    } catch (const std::filesystem::filesystem_error& error) {
      // The system refused a file operation (permissions, a file where a folder is needed, a
      // full disk): what, on which paths, and the system's reason.
      std::string paths;
      if (!error.path1().empty()) paths += " '" + error.path1().string() + "'";
      if (!error.path2().empty()) paths += " and '" + error.path2().string() + "'";
      std::fprintf(stderr, "markerless %s: error: cannot complete a file operation on%s: %s\n",
                   command.name, paths.empty() ? " a file" : paths.c_str(),
                   error.code().message().c_str());
      return markerless::kExitInputError;
    } catch (const std::bad_alloc&) {
      std::fprintf(stderr,
                   "markerless %s: error: not enough memory (try fewer frames, a lower "
                   "resolution or fewer particles)\n",
                   command.name);
      return markerless::kExitInputError;
    } catch (const std::exception& error) {
      std::fprintf(stderr,
                   "markerless %s: internal error (a bug in Markerless; please report it with "
                   "the command line): %s\n",
                   command.name, error.what());
      return markerless::kExitInternalError;
    }
  }
  std::fprintf(stderr, "markerless: unknown command '%s'\n\n", argv[1]);
  markerless::PrintUsage(stderr);
  return markerless::kExitUsage;
}
