#include "markerless/pipeline/points_overlay_pipeline.h"

#include <fmt/format.h>

#include "markerless/eval/overlay.h"
#include "markerless/image/image_io.h"
#include "markerless/io/capture.h"
#include "markerless/io/result_exports.h"
#include "markerless/pipeline/overlay_pipeline.h"
#include "markerless/util/require.h"
#include "markerless/util/staged_directory.h"

namespace markerless {

namespace fs = std::filesystem;

std::string PointsOverlaySummary::ToString() const {
  return fmt::format("drew {} frames x {} cameras; {} of {} points inside the images ({:.1f}%); "
                     "overlays in {}",
                     frames.size(), cameras.size(), points_drawn, points_valid,
                     points_valid > 0 ? 100.0 * points_drawn / points_valid : 0.0, out.string());
}

PointsOverlaySummary RunPointsOverlayPipeline(const PointsOverlayOptions& options) {
  MARKERLESS_REQUIRE(options.first_frame >= 0, "--first-frame {} is negative", options.first_frame);
  MARKERLESS_REQUIRE(options.sheet_scale > 0 && options.sheet_scale <= 1,
                     "--sheet-scale {} is not in (0, 1]", options.sheet_scale);
  const Capture capture = Capture::Open(options.capture, {.ground_truth = false});
  const MarkerTrajectories points =
      ReadJointsFileInWorld(options.joints, capture.manifest().world_up);
  MARKERLESS_REQUIRE(points.NumFrames() > 0, "{} has no frames", options.joints.string());
  const int last = options.first_frame + points.NumFrames() - 1;
  MARKERLESS_REQUIRE(last < capture.NumFrames(),
                     "{} has {} frames from capture frame {} (to {}), but capture {} has {} (0..{}); "
                     "give --first-frame",
                     options.joints.string(), points.NumFrames(), options.first_frame, last,
                     options.capture.string(), capture.NumFrames(), capture.NumFrames() - 1);
  std::vector<int> covered;
  for (int f = options.first_frame; f <= last; ++f) covered.push_back(f);
  PointsOverlaySummary summary;
  summary.frames = options.frames.empty()
                       ? covered
                       : ParseOverlayFrames(options.frames, covered, "--frames");
  for (const Camera& camera : capture.rig().cameras) summary.cameras.push_back(camera.name);
  summary.out = options.out.empty() ? options.capture / "points_overlay" : options.out;

  StagedDirectory staged(summary.out, options.overwrite);
  const OverlayColour colour{255, 64, 200};
  std::vector<std::vector<RgbImage>> tiles;
  std::vector<std::string> row_labels;
  for (int c = 0; c < capture.NumCameras(); ++c)
    fs::create_directories(staged.staging() / summary.cameras[c]);
  for (int frame : summary.frames) {
    const std::vector<Eigen::Vector3d>& frame_points = points.positions[frame - options.first_frame];
    std::vector<RgbImage>& row = tiles.emplace_back();
    row_labels.push_back(fmt::format("frame {}", frame));
    for (int c = 0; c < capture.NumCameras(); ++c) {
      const Camera& camera = capture.rig().cameras[c];
      RgbImage image = capture.ReadFrame(c, frame);
      const int radius = std::max(2, std::max(camera.width, camera.height) / 240);
      summary.points_drawn += DrawPoints(camera, frame_points, colour, radius, &image);
      for (const Eigen::Vector3d& p : frame_points) summary.points_valid += p.allFinite() ? 1 : 0;
      WritePng(staged.staging() / summary.cameras[c] / fmt::format("{:06d}.png", frame), image);
      row.push_back(DownscaleImage(image, options.sheet_scale));
    }
  }
  WritePng(staged.staging() / "contact_sheet.png",
           MakeContactSheet(tiles, summary.cameras, row_labels,
                            {{options.joints.filename().string(), colour}}));
  staged.Commit();
  return summary;
}

}  // namespace markerless
