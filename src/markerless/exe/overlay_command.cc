// `markerless overlay CAPTURE RESULT`: flags onto OverlayPipelineOptions
// (pipeline/overlay_pipeline.h), a progress bar, the summary; `markerless overlay CAPTURE
// --joints FILE`: onto PointsOverlayOptions (pipeline/points_overlay_pipeline.h).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>

#include "markerless/exe/cli_options.h"
#include "markerless/exe/commands.h"
#include "markerless/pipeline/overlay_pipeline.h"
#include "markerless/pipeline/points_overlay_pipeline.h"
#include "markerless/util/require.h"

namespace markerless {

int RunOverlay(int argc, char** argv) {
  CLI::App app(
      "Draw a tracking result on the capture's camera images: the tracked body's silhouette\n"
      "outline and 15-joint stick figure in orange, the ground truth (joints and mask outline,\n"
      "when the capture has them) in blue; right-side joints are rings, left-side joints filled\n"
      "dots. Writes DIR/<camera>/NNNNNN.png per camera and frame, DIR/<camera>.mp4 and\n"
      "DIR/contact_sheet.png (all cameras x a few frames). DIR defaults to RESULT/overlay; an\n"
      "existing DIR is replaced only with --overwrite. Output is identical for any --threads.\n"
      "With --joints FILE instead of RESULT: the points of any joints file (Pose2Sim's .trc, a\n"
      "C3D, ground-truth .json/.csv) as dots on every frame the file covers, into\n"
      "CAPTURE/points_overlay (TRC and C3D read in the axes `markerless export` writes, which for\n"
      "a Z-up capture are Pose2Sim's).",
      "markerless overlay");
  OverlayPipelineOptions options;
  OverlayOptions& overlay = options.overlay;
  app.add_option("capture", options.capture, "Capture folder (docs/CAPTURE_FORMAT.md)")
      ->required();
  app.add_option("result", options.result, "Tracking-result folder (markerless track --out)");
  std::filesystem::path joints;
  int first_frame = 0;
  app.add_option("--joints", joints,
                 "Draw this joints file (.trc, .c3d, .json, .csv) instead of a RESULT");
  app.add_option("--first-frame", first_frame,
                 "With --joints: the capture frame of the file's first row")
      ->check(NonNegative())
      ->capture_default_str();
  AddOutFlag(&app, &options.out, "Output folder (default RESULT/overlay)", /*required=*/false);
  AddOverwriteFlag(&app, &options.overwrite, "the output folder");
  app.add_option("--frames", options.frames,
                 std::string("Tracked capture frames to draw: ") + kFrameRangeHelp +
                     " (over the tracked frames), or a list a,b,c (default: every tracked frame)");
  app.add_option("--cameras", options.cameras, "Comma-separated camera names (default: all)");
  bool no_video = false;
  app.add_flag("--no-video", no_video, "Do not write the per-camera videos");
  app.add_option("--sheet-frames", options.sheet_frames,
                 "Contact-sheet rows: tracked frames as a range (as --frames) or a list a,b,c "
                 "(default: --sheet-rows evenly spaced drawn frames)");
  app.add_option("--sheet-rows", overlay.sheet_rows, "Default number of contact-sheet rows")
      ->check(Positive())
      ->capture_default_str();
  app.add_option("--scale", overlay.sheet_scale,
                 "Contact-sheet tile size relative to the camera image, in (0, 1]")
      ->check(CLI::Range(1e-3, 1.0))
      ->capture_default_str();
  app.add_option("--line-width", overlay.style.line_width_px,
                 "Outline and bone width [px at 640x480; scaled with the image]")
      ->check(Positive())
      ->capture_default_str();
  AddThreadsFlag(&app, &overlay.threads);
  Verbosity verbosity;
  AddVerbosityFlags(&app, &verbosity);
  app.footer(
      "Examples:\n"
      "  markerless overlay walk_capture walk_result\n"
      "  markerless overlay walk_capture walk_result --frames 60 --cameras cam1,cam3 "
      "--no-video\n"
      "  markerless overlay walk_capture walk_result --sheet-frames 10,40,70 --scale 0.33 "
      "--out figures --overwrite");
  MARKERLESS_PARSE_FLAGS(app, argc, argv);
  ApplyVerbosity(verbosity);
  overlay.video = !no_video;
  MARKERLESS_REQUIRE(options.result.empty() != joints.empty(),
                     "give a RESULT folder or --joints FILE (one of them)");
  if (!joints.empty()) {
    MARKERLESS_REQUIRE(options.cameras.empty() && options.sheet_frames.empty(),
                       "--cameras and --sheet-frames go with a RESULT, not --joints");
    PointsOverlayOptions points;
    points.capture = options.capture;
    points.joints = joints;
    points.out = options.out;
    points.overwrite = options.overwrite;
    points.first_frame = first_frame;
    points.frames = options.frames;
    points.sheet_scale = overlay.sheet_scale;
    std::printf("%s\n", RunPointsOverlayPipeline(points).ToString().c_str());
    return 0;
  }

  CommandProgress bar("overlay", verbosity);
  const OverlayPipelineSummary result =
      RunOverlayPipeline(options, [&bar](int done, int total) { bar.Update(done, total); });
  bar.Finish();
  std::printf("%s\n", result.ToString().c_str());
  return 0;
}

}  // namespace markerless
