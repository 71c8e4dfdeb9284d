// The command line only: the shared grammar (exe/cli_options.h), help texts, bad flags, flags
// mapped onto the pipeline options, and the overwrite rule of every command that writes. The
// pipelines themselves are tested in pipeline/.
#include "markerless/exe/cli_options.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/eval/overlay.h"
#include "markerless/exe/commands.h"
#include "markerless/image/image_io.h"
#include "markerless/io/capture.h"
#include "markerless/io/motion_io.h"
#include "markerless/io/tracking_result.h"
#include "markerless/synth/synth_testing.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const fs::path& Capture2() { return testing::SharedTestCapture(); }  // 2 cameras, 8 frames

// Runs `markerless ARGS...` ({"track", ...} or {"markerless track", ...}) through the table.
int RunMarkerless(std::vector<std::string> args) {
  std::string name = args.at(0);
  if (name.rfind("markerless ", 0) == 0) name = name.substr(11);
  args[0] = "markerless " + name;
  std::vector<char*> argv;
  for (std::string& arg : args) argv.push_back(arg.data());
  for (const Command& command : Commands())
    if (name == command.name) return command.run(static_cast<int>(argv.size()), argv.data());
  ADD_FAILURE() << "no command " << name;
  return -1;
}

void ExpectContains(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "'" << text << "' lacks '" << part << "'";
}

std::vector<std::string> FileNames(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// A result of `markerless track` on the shared capture (frames 0..3), made once per process.
const fs::path& TrackedResult() {
  static const fs::path dir = [] {
    // Its own folder: MakeTempDir() belongs to the test that first asks for the result.
    const fs::path out =
        fs::temp_directory_path() / ("markerless_commands_test_" + std::to_string(::getpid())) /
        "tracked";
    fs::remove_all(out.parent_path());
    ::testing::internal::CaptureStdout();
    const int status = RunMarkerless({"track", Capture2().string(), "--out", out.string(), "--masks",
                            "truth", "--particles", "20", "--layers", "2", "--frames", "4",
                            "--threads", "1", "--quiet"});
    ::testing::internal::GetCapturedStdout();
    if (status != 0) throw Error("markerless track failed in the test fixture");
    return out;
  }();
  return dir;
}

std::string Help(const std::string& command) {
  ::testing::internal::CaptureStdout();
  EXPECT_EQ(RunMarkerless({command, "--help"}), 0) << command;
  return ::testing::internal::GetCapturedStdout();
}

// Every command's --help is complete and uses the shared flags with one meaning.
TEST(Grammar, HelpShowsTheSharedFlags) {
  for (const Command& command : Commands()) {
    if (std::string(command.name) == "version") continue;
    const std::string help = Help(command.name);
    EXPECT_THAT(help, HasSubstr("markerless " + std::string(command.name))) << command.name;
  }
  // Every command that writes has --out and --overwrite.
  for (const char* command : {"demo", "convert", "body", "pose", "synth", "segment", "track",
                              "eval", "overlay", "experiment"}) {
    const std::string help = Help(command);
    EXPECT_THAT(help, HasSubstr("--out")) << command;
    EXPECT_THAT(help, HasSubstr("--overwrite")) << command;
  }
  // Every long command has --quiet and --verbose.
  for (const char* command : {"demo", "synth", "segment", "track", "eval", "overlay",
                              "experiment"}) {
    const std::string help = Help(command);
    EXPECT_THAT(help, HasSubstr("--quiet")) << command;
    EXPECT_THAT(help, HasSubstr("--verbose")) << command;
  }
  // One frame-range rule.
  for (const char* command : {"convert", "synth", "track", "overlay", "experiment"})
    EXPECT_THAT(Help(command), HasSubstr("both ends included")) << command;
  // One motion-input syntax, one body flag, one size flag.
  for (const char* command : {"convert", "pose", "synth", "experiment"}) {
    const std::string help = Help(command);
    EXPECT_THAT(help, HasSubstr("--motion")) << command;
    EXPECT_THAT(help, HasSubstr("--skeleton")) << command;
  }
  for (const char* command : {"body", "pose", "synth", "track", "experiment"})
    EXPECT_THAT(Help(command), HasSubstr("--body")) << command;
  for (const char* command : {"demo", "pose", "synth", "experiment"})
    EXPECT_THAT(Help(command), HasSubstr("--size")) << command;
  // The renamed flags are gone.
  EXPECT_THAT(Help("body"), ::testing::Not(HasSubstr("--skin")));
  EXPECT_THAT(Help("experiment"), ::testing::Not(HasSubstr("--bodies")));
  EXPECT_THAT(Help("demo"), ::testing::Not(HasSubstr("--capture-size")));
  EXPECT_THAT(Help("pose"), ::testing::Not(HasSubstr("--width")));
  EXPECT_THAT(Help("segment"), HasSubstr("--no-shadow-suppression"));
  EXPECT_THAT(Help("segment"), ::testing::Not(HasSubstr("--no-shadows ")));
}

TEST(Grammar, QuietAndVerboseExcludeEachOther) {
  ::testing::internal::CaptureStderr();
  EXPECT_NE(RunMarkerless({"track", Capture2().string(), "--out", "never", "--quiet", "--verbose"}), 0);
  ::testing::internal::GetCapturedStderr();
  EXPECT_FALSE(fs::exists("never"));
}

// Every command that writes refuses to replace an existing output without --overwrite, before
// doing any work, and leaves the output as it was.
TEST(Grammar, EveryCommandRefusesToReplaceWithoutOverwrite) {
  const fs::path dir = testing::MakeTempDir();
  const Skeleton humanoid = MakeSampleHumanoid();
  WriteMotionFiles({dir / "walk.bvh"}, humanoid, MakeWalkMotion(humanoid));
  struct Case {
    std::vector<std::string> args;  // "OUT" is replaced by the output path
    std::string out;                // the output (a file, or a folder) made to exist first
    bool folder;
  };
  const std::string capture = Capture2().string();
  const std::string result = TrackedResult().string();
  const std::vector<Case> cases = {
      {{"body", "--body", "cylinders", "--out", "OUT"}, "body.glb", false},
      {{"pose", "--body", "cylinders", "--out", "OUT"}, "pose", false},  // pose.obj exists
      {{"convert", "--motion", (dir / "walk.bvh").string(), "--out", "OUT"}, "walk2.bvh", false},
      {{"synth", "--walk-seconds", "0.1", "--out", "OUT"}, "capture", true},
      {{"segment", capture, "--out", "OUT"}, "masks", true},
      {{"track", capture, "--masks", "truth", "--out", "OUT"}, "result", true},
      {{"eval", capture, result, "--out", "OUT"}, "eval", true},
      {{"overlay", capture, result, "--out", "OUT"}, "overlay", true},
      {{"demo", "--out", "OUT"}, "demo", true},
  };
  for (const Case& c : cases) {
    const fs::path out = dir / c.out;
    const fs::path marker = c.folder ? out / "marker.txt" : c.out == "pose" ? fs::path(out.string() + ".obj") : out;
    if (c.folder) fs::create_directories(out);
    WriteFileAtomically(marker, [](std::ostream& o) { o << "old"; });
    std::vector<std::string> args = c.args;
    for (std::string& arg : args)
      if (arg == "OUT") arg = out.string();
    try {
      RunMarkerless(args);
      ADD_FAILURE() << c.args[0] << ": no error for an existing output";
    } catch (const InvalidInputError& error) {
      EXPECT_THAT(error.what(), HasSubstr("--overwrite")) << c.args[0];
    }
    EXPECT_EQ(ReadFileToString(marker), "old") << c.args[0];
    EXPECT_FALSE(fs::exists(out.string() + ".partial")) << c.args[0];
  }
  // Segment into the capture: the capture's masks are replaced only with --overwrite.
  const fs::path copy = testing::CopyTestCapture(Capture2(), dir, "with_masks");
  fs::create_directories(copy / "masks");
  EXPECT_THROW(RunMarkerless({"segment", copy.string()}), InvalidInputError);
  // The experiment resumes finished steps made with the same settings; one made with other
  // settings is refused without --overwrite.
  const fs::path experiment = dir / "experiment";
  fs::create_directories(experiment / "captures" / "walk");
  WriteFileAtomically(experiment / "captures" / "walk" / "capture.json",
                      [](std::ostream& o) { o << "{}"; });
  WriteFileAtomically(experiment / "captures" / "walk.settings",
                      [](std::ostream& o) { o << "other settings"; });
  try {
    RunMarkerless({"experiment", "--out", experiment.string(), "--motion", (dir / "walk.bvh").string(),
         "--actor", "cylinders", "--body", "cylinders", "--seeds", "1", "--quiet"});
    ADD_FAILURE() << "experiment: no error for a step made with other settings";
  } catch (const InvalidInputError& error) {
    EXPECT_THAT(error.what(), HasSubstr("--overwrite"));
  }
  EXPECT_EQ(ReadFileToString(experiment / "captures" / "walk.settings"), "other settings");
}

TEST(Grammar, BadFlagValuesAreCliErrors) {
  ::testing::internal::CaptureStderr();
  const fs::path never = testing::MakeTempDir() / "never";
  EXPECT_NE(RunMarkerless({"synth", "--rig-up", "x", "--out", never.string()}), 0);
  EXPECT_NE(RunMarkerless({"synth", "--no-such-flag", "--out", never.string()}), 0);
  EXPECT_NE(RunMarkerless({"synth", "--threads", "-1", "--out", never.string()}), 0);
  EXPECT_NE(RunMarkerless({"segment", Capture2().string(), "--threshold", "-20", "--fpr", "0.01"}), 0);
  EXPECT_NE(RunMarkerless({"segment", Capture2().string(), "--colour", "sepia"}), 0);
  EXPECT_NE(RunMarkerless({"segment"}), 0);  // no capture
  EXPECT_NE(RunMarkerless({"eval", Capture2().string(), "r", "--threshold", "-1"}), 0);
  EXPECT_NE(RunMarkerless({"eval", Capture2().string()}), 0);
  EXPECT_NE(RunMarkerless({"overlay", Capture2().string(), "r", "--scale", "2"}), 0);
  EXPECT_NE(RunMarkerless({"convert", "--motion", "a.bvh", "--out", "b.bvh", "--out-unit", "furlong"}), 0);
  EXPECT_NE(RunMarkerless({"convert", "--motion", "a.bvh"}), 0);  // no --out
  ::testing::internal::GetCapturedStderr();
  EXPECT_FALSE(fs::exists(never));
}

TEST(Grammar, ConvertFramesIncludeBothEnds) {
  const fs::path dir = testing::MakeTempDir();
  const Skeleton humanoid = MakeSampleHumanoid();
  WriteMotionFiles({dir / "walk.bvh"}, humanoid, MakeWalkMotion(humanoid));
  ::testing::internal::CaptureStdout();
  EXPECT_EQ(RunMarkerless({"convert", "--motion", (dir / "walk.bvh").string(), "--out",
                 (dir / "cut.asf").string() + "," + (dir / "cut.amc").string(), "--frames",
                 "2:5"}),
            0);
  EXPECT_EQ(RunMarkerless({"convert", "--motion", (dir / "walk.bvh").string(), "--out",
                 (dir / "first.bvh").string(), "--frames", "3"}),
            0);
  ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(ReadMotionFiles({dir / "cut.asf", dir / "cut.amc"}).motion.NumFrames(), 4);
  EXPECT_EQ(ReadMotionFiles({dir / "first.bvh"}).motion.NumFrames(), 3);
}

TEST(EvalCommand, QuietPrintsOnlyTheSummaryLine) {
  const fs::path out = testing::MakeTempDir() / "eval";
  ::testing::internal::CaptureStdout();
  EXPECT_EQ(RunMarkerless({"eval", Capture2().string(), TrackedResult().string(), "--out", out.string(),
                 "--no-plots", "--threshold", "40", "--quiet"}),
            0);
  const std::string printed = ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(std::count(printed.begin(), printed.end(), '\n'), 1) << printed;
  ExpectContains(printed, "eval ");
  EXPECT_TRUE(fs::exists(out / "summary.json"));
  EXPECT_FALSE(fs::exists(out / "error_position.png"));
}

TEST(TrackCommand, FlagsMapOntoTheTrackingOptions) {
  const fs::path dir = testing::MakeTempDir();
  std::vector<std::string> args = {"markerless track", Capture2().string(), "--out",
                                   (dir / "result").string(), "--masks", "truth", "--particles",
                                   "20", "--layers", "2", "--frames", "0:1", "--threads", "1",
                                   "--temporal", "constant", "--schedule", "flat", "--quiet",
                                   "--resolution", "80", "--contour-weight", "0.25", "--sigma-translation", "0.015"};
  ::testing::internal::CaptureStdout();
  EXPECT_EQ(RunMarkerless(args), 0);
  const std::string printed = ::testing::internal::GetCapturedStdout();
  ExpectContains(printed, "tracked 2 frames");
  const TrackingResultInfo info = ReadTrackingResultInfo(dir / "result");
  ExpectContains(info.options_json, "\"temporal\":\"constant\"");
  ExpectContains(info.options_json, "\"hierarchical\":false");
  ExpectContains(info.options_json, "\"tracking_size\":80");
  ExpectContains(info.options_json, "\"contour_weight\":0.25");
  ExpectContains(info.options_json, "\"initial_stddev\":[0.015,0.015,0.015,0.02,");
  ExpectContains(info.provenance.at("command_line"), "--schedule flat");
}

// The schedule and refinement flags (track/tracker.h) reach the tracker: the result records them.
TEST(TrackCommand, ScheduleAndRefinementFlagsReachTheTracker) {
  const fs::path dir = testing::MakeTempDir();
  ::testing::internal::CaptureStdout();
  EXPECT_EQ(RunMarkerless({"track",
                           Capture2().string(),
                           "--out",
                           (dir / "result").string(),
                           "--masks",
                           "truth",
                           "--particles",
                           "20",
                           "--layers",
                           "3",
                           "--frames",
                           "0:1",
                           "--threads",
                           "1",
                           "--quiet",
                           "--temporal",
                           "root_pose",
                           "--refine",
                           "2",
                           "--refine-step",
                           "0.05",
                           "--no-limb-layers",
                           "--torso-layers",
                           "1",
                           "--root-turns",
                           "--recovery-attempts",
                           "1",
                           "--leg-searches",
                           "never",
                           "--joint-limits",
                           "widest"}),
            0);
  ::testing::internal::GetCapturedStdout();
  const TrackingResultInfo info = ReadTrackingResultInfo(dir / "result");
  ExpectContains(info.options_json, "\"temporal\":\"root_pose\"");
  ExpectContains(info.options_json, "root_turns; refine=2x0.05; torso_layers=1; limb_layers=off");
  ExpectContains(info.options_json, "arms_only");
  ExpectContains(info.options_json, "\"layout_limits\":\"widest\"");
}

// Input errors found after parsing reach main (which prints them) as InvalidInputError with a
// message for a person: what was wrong, no check text or source location.
TEST(Grammar, InputErrorsCarryNoCheckText) {
  const fs::path never = testing::MakeTempDir() / "never";
  const auto error_of = [](std::vector<std::string> args) -> std::string {
    ::testing::internal::CaptureStderr();
    try {
      RunMarkerless(std::move(args));
    } catch (const InvalidInputError& error) {
      ::testing::internal::GetCapturedStderr();
      return error.what();
    }
    ::testing::internal::GetCapturedStderr();
    return "no InvalidInputError";
  };
  for (const auto& [args, expected] : std::vector<std::pair<std::vector<std::string>, std::string>>{
           {{"experiment", "--skeleton", "a.asf", "--out", never.string()},
            "--skeleton needs --motion M.amc"},
           {{"track", Capture2().string(), "--out", never.string(), "--init", "pose.txt"},
            "a pose file is .csv"},
           {{"track", Capture2().string(), "--out", never.string(), "--torso-layers", "10"},
            "torso layers 10"}}) {
    const std::string message = error_of(args);
    EXPECT_THAT(message, HasSubstr(expected));
    EXPECT_THAT(message, ::testing::Not(HasSubstr("check '")));
    EXPECT_THAT(message, ::testing::Not(HasSubstr("failed at")));
  }
  EXPECT_FALSE(fs::exists(never));
}

TEST(SynthCommand, FlagsMapOntoTheSynthesisOptions) {
  const fs::path out = testing::MakeTempDir() / "cli";
  EXPECT_EQ(RunMarkerless({"synth", "--walk-seconds", "0.1", "--rig", "ring:2", "--size", "96x72",
                        "--background-frames", "1", "--threads", "2", "--seed", "3", "--noise",
                        "1", "--flicker", "0", "--blur", "0", "--no-shadows", "--out",
                        out.string()}),
            0);
  const Capture capture = Capture::Open(out);
  EXPECT_EQ(capture.NumFrames(), 6);
  EXPECT_EQ(capture.ReadFrame(0, 0).width, 96);
  const std::string command_line = capture.manifest().provenance.at("command_line");
  EXPECT_NE(command_line.find("--no-shadows"), std::string::npos) << command_line;
  EXPECT_NE(command_line.find("--seed 3"), std::string::npos) << command_line;
  const std::string options = capture.manifest().provenance.at("options");
  EXPECT_NE(options.find("\"shadows\":false"), std::string::npos) << options;
  // Again without --overwrite: an error (Error thrown to main), the capture untouched.
  const std::string manifest = ReadFileToString(out / "capture.json");
  EXPECT_THROW(RunMarkerless({"synth", "--walk-seconds", "0.1", "--out", out.string()}), InvalidInputError);
  EXPECT_EQ(ReadFileToString(out / "capture.json"), manifest);
  // --help exits 0; bad flags exit non-zero without writing.
  EXPECT_EQ(RunMarkerless({"synth", "--help"}), 0);
  const fs::path never = testing::MakeTempDir() / "never";
  EXPECT_NE(RunMarkerless({"synth", "--rig-up", "x", "--out", never.string()}), 0);
  EXPECT_NE(RunMarkerless({"synth", "--no-such-flag", "--out", never.string()}), 0);
  EXPECT_NE(RunMarkerless({"synth", "--threads", "-1", "--out", never.string()}), 0);
  EXPECT_FALSE(fs::exists(never));
}


TEST(OverlayCommand, FlagsSelectFramesCamerasAndSheet) {
  const fs::path temp = testing::MakeTempDir();
  const Capture capture = Capture::Open(Capture2());
  const fs::path result_dir = TrackedResult();
  const std::string camera = capture.rig().cameras[1].name;
  const fs::path out = temp / "figures";
  EXPECT_EQ(RunMarkerless({"overlay", Capture2().string(), result_dir.string(), "--out", out.string(),
                        "--frames", "3,1", "--cameras", camera, "--no-video", "--sheet-frames",
                        "0:2", "--scale", "0.25", "--threads", "1"}),
            0);
  EXPECT_EQ(FileNames(out), (std::vector<std::string>{camera, "contact_sheet.png"}));
  EXPECT_EQ(FileNames(out / camera), (std::vector<std::string>{"000001.png", "000003.png"}));
  const RgbImage sheet = ReadImageRgb(out / "contact_sheet.png");
  EXPECT_EQ(sheet.width, kContactSheetGapPx + (40 + kContactSheetGapPx));
  EXPECT_EQ(sheet.height, kContactSheetHeaderPx + 3 * (30 + kContactSheetGapPx));
  // An explicit --out that exists needs --overwrite.
  EXPECT_THROW(RunMarkerless({"overlay", Capture2().string(), result_dir.string(), "--out", out.string()}),
               InvalidInputError);
  EXPECT_EQ(RunMarkerless({"overlay", Capture2().string(), result_dir.string(), "--out", out.string(),
                        "--overwrite", "--no-video", "--frames", "2"}),
            0);  // N: the first N tracked frames
  EXPECT_EQ(FileNames(out / camera), (std::vector<std::string>{"000000.png", "000001.png"}));
  // --help works; a bad flag value is a CLI error, not an exception.
  EXPECT_EQ(RunMarkerless({"overlay", "--help"}), 0);
  EXPECT_NE(RunMarkerless({"overlay", Capture2().string(), result_dir.string(), "--scale", "2"}), 0);
}


}  // namespace
}  // namespace markerless
