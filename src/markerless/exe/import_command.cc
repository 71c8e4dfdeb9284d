// `markerless import`: flags onto ImportPipelineOptions (pipeline/import_pipeline.h).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>
#include <vector>

#include "markerless/exe/cli_options.h"
#include "markerless/exe/commands.h"
#include "markerless/pipeline/import_pipeline.h"
#include "markerless/pipeline/option_values.h"
#include "markerless/util/require.h"

namespace markerless {

namespace {

// "cam01=2,cam03=-1" (CLI11 splits at the commas) -> {cam01: 2, cam03: -1}.
std::map<std::string, int> ParseOffsets(const std::vector<std::string>& items) {
  std::map<std::string, int> offsets;
  for (const std::string& item : items) {
    const std::size_t equals = item.find('=');
    MARKERLESS_REQUIRE(equals != std::string::npos && equals > 0,
                       "--offset '{}' is not CAMERA=FRAMES (e.g. cam02=3)", item);
    const std::string camera = item.substr(0, equals), value = item.substr(equals + 1);
    int frames = 0;
    std::size_t used = 0;
    try {
      frames = std::stoi(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    MARKERLESS_REQUIRE(used == value.size() && !value.empty(),
                       "--offset {}: '{}' is not a whole number of frames", camera, value);
    MARKERLESS_REQUIRE(offsets.emplace(camera, frames).second, "--offset names camera {} twice",
                       camera);
  }
  return offsets;
}

}  // namespace

int RunImport(int argc, char** argv) {
  CLI::App app(
      "Make a capture from your own recordings: a video or an image folder per camera, a\n"
      "calibration file (OpenCV YAML/JSON, Pose2Sim TOML, Qualisys .qca.txt, EasyMocap), and\n"
      "background frames when there are some. The recordings are not copied: capture.json\n"
      "refers to them. Camera names, frame counts (decoded), frame rates and image sizes are\n"
      "checked against the calibration; then `markerless segment` and `track` run on it.",
      "markerless import");
  ImportPipelineOptions options;
  app.add_option("--videos", options.recordings,
                 "Recordings with {camera}: videos/{camera}.mp4, or frames/{camera}/{frame}.png")
      ->required();
  app.add_option("--calibration", options.calibration, "The cameras' calibration file (or folder)")
      ->required();
  app.add_option("--cameras", options.cameras,
                 "Cameras to import, in this order (default: the calibration's)")
      ->delimiter(',');
  app.add_option("--background", options.background,
                 "Clean-plate recordings (the empty scene), a pattern like --videos");
  app.add_option("--background-frames", options.background_frames,
                 "Or: these frames A:B of the recordings show the empty scene");
  app.add_option("--background-periods", options.background_periods,
                 "Background frames split into this many periods")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  AddFramesFlag(&app, &options.frames, "the frames of the recordings to import (after --offset)");
  std::vector<std::string> offsets;
  app.add_option("--offset", offsets,
                 "CAMERA=N,...: camera CAMERA's frame k is its recording's frame k + N (sync)")
      ->delimiter(',');
  app.add_option("--rate", options.frame_rate_hz,
                 "Frame rate [Hz] (default: the videos'; required for image folders)")
      ->check(Positive());
  std::string world_up = "y";
  app.add_option("--world-up", world_up, "The calibration world's up axis: y or z")
      ->capture_default_str();
  app.add_flag("--accept-size-mismatch", options.accept_size_mismatch,
               "Recordings whose size differs from the calibrated size keep the intrinsics (the\n"
               "capture gets a calibration.yml with the recorded sizes; a warning per camera)");
  AddOutFlag(&app, &options.out, "The capture folder to write", /*required=*/true);
  AddOverwriteFlag(&app, &options.overwrite, "the capture folder");
  Verbosity verbosity;
  AddVerbosityFlags(&app, &verbosity);
  app.footer(
      "Examples:\n"
      "  markerless import --videos session/videos/{camera}.mp4 --calibration Calib.qca.txt \\\n"
      "      --world-up z --accept-size-mismatch --out session_capture\n"
      "  markerless import --videos take2/{camera}.mp4 --calibration calib.toml \\\n"
      "      --background empty/{camera}.mp4 --offset cam2=3 --frames 30:629 --out take2_capture");
  MARKERLESS_PARSE_FLAGS(app, argc, argv);
  ApplyVerbosity(verbosity);
  options.offsets = ParseOffsets(offsets);
  options.world_up = ParseWorldUp(world_up, "--world-up");

  const ImportPipelineSummary summary = RunImportPipeline(options);
  if (!verbosity.quiet) {
    for (const ImportedCamera& camera : summary.cameras)
      std::printf("  %-10s %s: %d frames, %.6g Hz, %dx%d (calibrated %dx%d), offset %d\n",
                  camera.name.c_str(), camera.recording.string().c_str(), camera.frames,
                  camera.frame_rate_hz, camera.width, camera.height, camera.calibrated_width,
                  camera.calibrated_height, camera.offset);
  }
  std::printf("%s\n", summary.ToString().c_str());
  return 0;
}

}  // namespace markerless
