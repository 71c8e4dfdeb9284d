// The real `markerless` binary on a table of bad inputs: each case runs the program (path from
// CMake) in a shell, then checks the documented exit code (commands.h kExit*), that stderr names
// what was wrong, that no internal text reaches the person (check messages, "internal error",
// std::terminate), and that nothing already on disk was lost.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "markerless/exe/commands.h"
#include "markerless/synth/synth_testing.h"
#include "markerless/util/file_util.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

std::string ShellQuoted(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

struct BinaryRun {
  int exit_code = -1;
  std::string out, err;
};

// Runs the binary with `args`; stdout and stderr go to files in `dir`.
BinaryRun RunBinary(const std::vector<std::string>& args, const fs::path& dir) {
  std::string command = ShellQuoted(MARKERLESS_BINARY);
  for (const std::string& arg : args) command += " " + ShellQuoted(arg);
  const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  command += " > " + ShellQuoted(out.string()) + " 2> " + ShellQuoted(err.string()) + " < /dev/null";
  const int status = std::system(command.c_str());
  BinaryRun run;
  if (status != -1 && WIFEXITED(status)) run.exit_code = WEXITSTATUS(status);
  run.out = ReadFileToString(out);
  run.err = ReadFileToString(err);
  return run;
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

struct BadInput {
  std::vector<std::string> args;
  int exit_code;
  std::vector<std::string> says;  // substrings stderr must hold
};

TEST(MarkerlessBinary, BadInputsGetDocumentedExitCodesAndMessagesForPeople) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path capture = testing::CopyTestCapture(testing::SharedTestCapture(), dir, "capture");
  // A capture whose manifest names a camera the calibration lacks.
  const fs::path missing_camera = testing::CopyTestCapture(capture, dir, "missing_camera");
  {
    std::string manifest = ReadFileToString(capture / "capture.json");
    const std::size_t list = manifest.find("\"cameras\": [");
    ASSERT_NE(list, std::string::npos) << manifest;
    manifest.insert(list + std::string("\"cameras\": [").size(), "\"ghost\", ");
    WriteText(missing_camera / "capture.json", manifest);
  }
  const fs::path corrupt_manifest = testing::CopyTestCapture(capture, dir, "corrupt");
  WriteText(corrupt_manifest / "capture.json", "{\"format\": \"markerless-capture\", \n  \"x\": [1,\n");
  WriteText(dir / "noise.bvh", std::string("\x01\x02HIERARCHY\nROOT\n\xff\xfe", 19));
  WriteText(dir / "truncated.bvh", "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n");
  WriteText(dir / "not_a_folder", "a file\n");
  WriteText(dir / "stick.bvh",
            "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Xposition Yposition Zposition\n"
            "  End Site\n  {\n    OFFSET 0 170 0\n  }\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n0 0 0\n");
  fs::create_directories(dir / "empty_result");
  // An output that exists: without --overwrite it must survive untouched.
  fs::create_directories(dir / "existing");
  WriteText(dir / "existing" / "keep.txt", "keep me\n");
  WriteText(dir / "existing.glb", "keep me\n");
  const std::string never = (dir / "never").string();

  const std::vector<BadInput> cases = {
      {{"frobnicate"}, kExitUsage, {"unknown command 'frobnicate'"}},
      {{}, kExitUsage, {}},
      {{"track", capture.string(), "--no-such-flag", "--out", never}, kExitUsage, {"--no-such-flag"}},
      {{"track", capture.string(), "--threads", "-1", "--out", never}, kExitUsage, {"--threads"}},
      {{"synth", "--walk-seconds", "nan", "--out", never}, kExitInputError, {"--walk-seconds nan"}},
      {{"track", capture.string(), "--frames", "5:2", "--out", never}, kExitInputError, {"5:2"}},
      {{"track", capture.string(), "--no-ground-truth", "--init", "truth", "--skeleton",
        "humanoid", "--out", never},
       kExitInputError, {"--init truth", "--no-ground-truth"}},
      {{"track", capture.string(), "--no-ground-truth", "--body", "procedural", "--out", never},
       kExitInputError, {"--skeleton", "--body auto"}},
      {{"fit-body", capture.string(), "--out", (dir / "x.obj").string()}, kExitInputError,
       {"x.obj", ".glb or .gltf"}},
      {{"fit-body", capture.string(), "--masks", "truth", "--out", never + ".glb"}, kExitUsage,
       {"--masks"}},
      {{"fit-body", capture.string(), "--fit-frames", "0", "--out", never + ".glb"}, kExitUsage,
       {"--fit-frames"}},
      {{"fit-body", capture.string(), "--out", (dir / "existing.glb").string()}, kExitInputError,
       {"--overwrite"}},
      {{"body", "--body", "procedural", "--joint-map", (dir / "map.json").string(), "--out",
        never + ".glb"},
       kExitInputError, {"--joint-map", "built in"}},
      {{"fit-body", capture.string(), "--skeleton", (dir / "stick.bvh").string(), "--out",
        never + ".glb"},
       kExitInputError, {"stick.bvh", "not a humanoid"}},
      {{"track", capture.string(), "--start-headings", "0", "--out", never}, kExitUsage,
       {"--start-headings"}},
      {{"synth", "--size", "0x10", "--out", never}, kExitInputError, {"0x10"}},
      {{"body", "--out", (dir / "x.obj").string()}, kExitInputError, {"x.obj", ".glb"}},
      {{"track", (dir / "missing").string(), "--out", never}, kExitInputError, {"missing"}},
      {{"track", corrupt_manifest.string(), "--out", never}, kExitInputError, {"capture.json"}},
      {{"track", missing_camera.string(), "--out", never}, kExitInputError, {"ghost"}},
      {{"info", (dir / "noise.bvh").string()}, kExitInputError, {"noise.bvh"}},
      {{"convert", "--motion", (dir / "truncated.bvh").string(), "--out", (dir / "o.bvh").string()},
       kExitInputError, {"truncated.bvh:4"}},
      {{"eval", capture.string(), (dir / "empty_result").string()}, kExitInputError,
       {"result.json"}},
      {{"import", "--videos", (dir / "v" / "{camera}.mp4").string(), "--calibration",
        (dir / "none.toml").string(), "--out", never},
       kExitInputError, {"none.toml"}},
      {{"import", "--videos", (dir / "v.mp4").string(), "--calibration",
        (dir / "none.toml").string(), "--out", never},
       kExitInputError, {"{camera}"}},
      {{"import", "--videos", "v/{camera}.mp4", "--calibration", "c.toml", "--offset", "cam1",
        "--out", never},
       kExitInputError, {"--offset 'cam1'", "CAMERA=FRAMES"}},
      {{"import", "--videos", "v/{camera}.mp4", "--calibration", "c.toml", "--rate", "0", "--out",
        never},
       kExitUsage, {"--rate"}},
      {{"export", (dir / "empty_result").string()}, kExitInputError, {"result.json"}},
      {{"view", (dir / "empty_result").string()}, kExitInputError, {"result.json"}},
      {{"view", (dir / "empty_result").string(), "--out", (dir / "v.htm").string()},
       kExitInputError, {".html"}},
      {{"export", (dir / "empty_result").string(), "--format", "fbx"}, kExitUsage, {"--format"}},
      {{"export", (dir / "empty_result").string(), "--world-up", "w"}, kExitInputError, {"w"}},
      {{"export", (dir / "empty_result").string(), "--out", (dir / "x.fbx").string()},
       kExitInputError, {"x.fbx", ".c3d"}},
      {{"body", "--out", (dir / "not_a_folder" / "body.glb").string()}, kExitInputError,
       {"not_a_folder"}},
      {{"track", capture.string(), "--frames", "0:1", "--out", (dir / "existing").string()},
       kExitInputError, {"--overwrite"}},
  };
  for (const BadInput& bad : cases) {
    std::string shown = "markerless";
    for (const std::string& arg : bad.args) shown += " " + arg;
    SCOPED_TRACE(shown);
    const BinaryRun run = RunBinary(bad.args, dir);
    EXPECT_EQ(run.exit_code, bad.exit_code) << run.err;
    for (const std::string& text : bad.says) EXPECT_THAT(run.err, HasSubstr(text));
    for (const char* internal : {"check '", "failed at", "internal error (a bug", "unexpected error",
                                 "terminate called", "what():", "Assertion"})
      EXPECT_THAT(run.err, Not(HasSubstr(internal)));
  }
  EXPECT_FALSE(fs::exists(never));
  EXPECT_EQ(ReadFileToString(dir / "existing" / "keep.txt"), "keep me\n");
  EXPECT_EQ(ReadFileToString(dir / "existing.glb"), "keep me\n");
  EXPECT_FALSE(fs::exists(never + ".glb"));
  EXPECT_FALSE(fs::exists(dir / "o.bvh"));
}

TEST(MarkerlessBinary, HelpAndVersionExitZero) {
  const fs::path dir = testing::MakeTempDir();
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"--help"}, {"--version"}, {"track", "--help"}, {"version"}}) {
    const BinaryRun run = RunBinary(args, dir);
    EXPECT_EQ(run.exit_code, kExitSuccess) << args[0] << ": " << run.err;
    EXPECT_FALSE(run.out.empty()) << args[0];
    if (args[0] == "--help") {
      EXPECT_THAT(run.out, HasSubstr("Exit codes"));
    }
  }
}

}  // namespace
}  // namespace markerless
