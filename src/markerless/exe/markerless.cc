// markerless: the command-line tool. `markerless --help` lists the commands; each has --help.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstring>
#include <exception>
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
}

}  // namespace
}  // namespace markerless

int main(int argc, char** argv) {
  using markerless::Commands;
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0 ||
      std::strcmp(argv[1], "help") == 0) {
    markerless::PrintUsage(stdout);
    return argc < 2 ? 1 : 0;
  }
  if (std::strcmp(argv[1], "--version") == 0) {
    std::printf("markerless 0.1.0\n");
    return 0;
  }
  for (const markerless::Command& command : Commands()) {
    if (std::strcmp(argv[1], command.name) != 0) continue;
    std::string program = std::string("markerless ") + command.name;
    argv[1] = program.data();
    try {
      return command.run(argc - 1, argv + 1);
    } catch (const markerless::Error& error) {
      std::fprintf(stderr, "markerless %s: error: %s\n", command.name, error.what());
      return 2;
    } catch (const std::exception& error) {
      std::fprintf(stderr, "markerless %s: unexpected error: %s\n", command.name, error.what());
      return 3;
    }
  }
  std::fprintf(stderr, "markerless: unknown command '%s'\n\n", argv[1]);
  markerless::PrintUsage(stderr);
  return 1;
}
