// The `markerless <command>` table. Each command is a thin RunX(argc, argv) that parses flags into
// an options struct (the only place argv is parsed) and calls library code.
#pragma once

#include <string>
#include <vector>

namespace markerless {

// Exit codes of `markerless` and of every command (README "Exit codes"):
//   0  success (also --help, --version);
//   1  usage: the command line does not parse — an unknown command or flag, a missing argument
//      or required flag, a value of the wrong type or not among the flag's choices (the message
//      names the flag; `markerless <command> --help` lists them);
//   2  the input or the system refused: a value that parses but is not valid (NaN, a size of 0,
//      an empty frame range), values that contradict each other, a file missing, unreadable or
//      malformed, an output that exists without --overwrite, a disk error (the message names
//      the file, line, key or value);
//   3  an internal error: a bug in Markerless, whatever the input (please report it).
inline constexpr int kExitSuccess = 0;
inline constexpr int kExitUsage = 1;
inline constexpr int kExitInputError = 2;
inline constexpr int kExitInternalError = 3;

// Parses a command's flags; on an error (or --help) prints CLI11's message and returns from the
// calling RunX with kExitUsage (kExitSuccess for --help). Needs <CLI/CLI.hpp>.
#define MARKERLESS_PARSE_FLAGS(app, argc, argv)                                     \
  do {                                                                              \
    try {                                                                           \
      (app).parse((argc), (argv));                                                  \
    } catch (const CLI::ParseError& parse_error) {                                  \
      return (app).exit(parse_error) == 0 ? ::markerless::kExitSuccess               \
                                          : ::markerless::kExitUsage;                \
    }                                                                               \
  } while (false)

struct Command {
  const char* name;
  const char* summary;  // one line for `markerless --help`
  int (*run)(int argc, char** argv);  // argv[0] is "markerless <name>"
};

// Every command, in the order `markerless --help` lists them.
const std::vector<Command>& Commands();

// Each command's entry point (defined in <name>_command.cc).
int RunVersion(int argc, char** argv);
int RunDemo(int argc, char** argv);
int RunInfo(int argc, char** argv);
int RunBody(int argc, char** argv);
int RunPose(int argc, char** argv);
int RunConvert(int argc, char** argv);
int RunSynth(int argc, char** argv);
int RunSegment(int argc, char** argv);
int RunTrack(int argc, char** argv);
int RunFitBody(int argc, char** argv);
int RunEval(int argc, char** argv);
int RunExport(int argc, char** argv);
int RunImport(int argc, char** argv);
int RunView(int argc, char** argv);
int RunOverlay(int argc, char** argv);
int RunExperiment(int argc, char** argv);

}  // namespace markerless
