// `markerless overlay CAPTURE --joints FILE`: the points of any joints file — another tool's
// output such as Pose2Sim's triangulated keypoints (.trc), a C3D, or ground-truth joints — drawn
// over the capture's frames, to see whether they land on the person.
//
// The file is read into the capture's world axes (io/result_exports.h ReadJointsFileInWorld);
// its row k is capture frame first_frame + k. Output folder (default CAPTURE/points_overlay; an
// existing one is replaced only with overwrite), staged and renamed at the end:
//   <camera>/NNNNNN.png   capture frame NNNNNN with the points as dots
//   contact_sheet.png     cameras (columns) x drawn frames (rows), downscaled by sheet_scale
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace markerless {

struct PointsOverlayOptions {
  std::filesystem::path capture;
  std::filesystem::path joints;   // .trc, .c3d, .json or .csv
  std::filesystem::path out;      // "" = CAPTURE/points_overlay
  bool overwrite = false;
  int first_frame = 0;            // capture frame of the file's first row
  std::string frames;             // capture frames to draw ("" = every frame the file covers;
                                  // the frame-range rule of option_values.h, or a list a,b,c)
  double sheet_scale = 0.25;      // contact-sheet tile scale, (0, 1]
};

struct PointsOverlaySummary {
  std::filesystem::path out;
  std::vector<int> frames;        // capture frames drawn
  std::vector<std::string> cameras;
  std::int64_t points_drawn = 0;  // over frames and cameras, inside the images
  std::int64_t points_valid = 0;  // the file's non-missing points, times the cameras
  std::string ToString() const;
};

PointsOverlaySummary RunPointsOverlayPipeline(const PointsOverlayOptions& options);

}  // namespace markerless
