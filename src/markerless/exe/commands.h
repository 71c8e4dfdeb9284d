// The `markerless <command>` table. Each command is a thin RunX(argc, argv) that parses flags into
// an options struct (the only place argv is parsed) and calls library code.
#pragma once

#include <string>
#include <vector>

namespace markerless {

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
int RunEval(int argc, char** argv);
int RunOverlay(int argc, char** argv);
int RunExperiment(int argc, char** argv);

}  // namespace markerless
