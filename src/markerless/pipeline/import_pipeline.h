// `markerless import`: a capture (io/capture.h, docs/CAPTURE_FORMAT.md) made from a person's own
// recordings — a video or an image folder per camera and a calibration file — without copying
// them: capture.json refers to the recordings by paths relative to the capture folder.
//
//   recordings  --videos PATTERN with {camera}: "videos/{camera}.mp4" (one video per camera) or
//               "frames/{camera}/{frame}.png" (images; {frame} = 6-digit zero-padded index, the
//               first one 000000 or 000001). Cameras are the calibration's, or --cameras.
//   background  optional: --background PATTERN (clean-plate recordings, same kinds), or
//               --background-frames A:B (frames A..B of the recordings themselves, when the
//               person walks in later). Trimmed to a multiple of the 3 periods. Without either the
//               capture imports all the same, and `segment` / `track` say that it has none.
//   sync        --offset CAM=N,...: camera CAM's frame k is its recording's frame k + N (before
//               --frames), for cameras that started recording at different moments. With a
//               negative N the common timeline starts -N frames into the other recordings, so
//               that every camera has its frame 0.
//   range       --frames A:B over the frames every camera has (after the offsets).
//   rate        the videos' rate, which must agree between cameras (0.1 %); --rate R overrides
//               it (a warning when the videos say otherwise) and is required for images.
// Checks, each failure an InvalidInputError (IoError for missing files) naming the camera, file
// and frame: every camera of the calibration has a recording; a recording whose {camera} is not a
// calibration camera; unknown --offset / --cameras names; recordings shorter than the range;
// rates that disagree; image sizes that differ from the calibrated sizes.
//
// Image sizes. A recording whose frames are not the calibrated size is refused, unless
// --accept-size-mismatch: then the capture gets its own calibration.yml in which that camera's
// image size is the recording's and its intrinsics are unchanged (pixel coordinates keep their
// meaning: right for frames cropped or padded at the right/bottom edge, as the Pose2Sim demo's
// 1080-px cam01/cam02 videos against their 1088-px calibration), with a warning per camera.
// Nothing is ever rescaled silently.
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "markerless/io/capture.h"

namespace markerless {

struct ImportPipelineOptions {
  std::string recordings;                  // --videos pattern (absolute, or relative to the cwd)
  std::filesystem::path calibration;       // any format ReadCalibration reads
  std::vector<std::string> cameras;        // subset / order; empty: the calibration's
  std::string background;                  // clean-plate pattern ("" = none)
  std::string background_frames;           // "A:B" of the recordings ("" = none)
  int background_periods = 3;
  std::string frames;                      // "A:B" ("" = every common frame)
  std::map<std::string, int> offsets;      // camera -> sync offset [frames]
  double frame_rate_hz = 0;                // 0: the videos' rate
  Eigen::Vector3d world_up = Eigen::Vector3d::UnitY();
  bool accept_size_mismatch = false;
  std::filesystem::path out;               // the capture folder
  bool overwrite = false;
};

// What import found, per camera.
struct ImportedCamera {
  std::string name;
  std::filesystem::path recording;  // the video, or the first image
  int frames = 0;                   // frames in the recording (counted by decoding)
  double frame_rate_hz = 0;         // the container's rate (0: images or unknown)
  int width = 0, height = 0;        // the recording's frame size
  int calibrated_width = 0, calibrated_height = 0;
  int offset = 0;
};

struct ImportPipelineSummary {
  CaptureManifest manifest;
  std::vector<ImportedCamera> cameras;
  std::vector<std::string> warnings;  // also logged
  std::filesystem::path capture;      // the capture folder written
  std::string ToString() const;       // one line
};

ImportPipelineSummary RunImportPipeline(const ImportPipelineOptions& options);

}  // namespace markerless
