#include "markerless/pipeline/segment_pipeline.h"

#include <fmt/format.h>

#include <utility>

#include "markerless/image/image_io.h"
#include "markerless/io/capture.h"
#include "markerless/util/error.h"
#include "markerless/util/staged_directory.h"

namespace markerless {

namespace fs = std::filesystem;

std::string SegmentPipelineSummary::EvalTable() const {
  if (camera_metrics.empty()) return "";
  std::string table = fmt::format("{:<12} {:>7} {:>9} {:>7} {:>7} {:>7}\n", "camera", "frames",
                                  "precision", "recall", "F1", "IoU");
  auto row = [&table](const std::string& name, const MaskMetrics& m) {
    table += fmt::format("{:<12} {:>7} {:>9.4f} {:>7.4f} {:>7.4f} {:>7.4f}\n", name, m.frames,
                         m.Precision(), m.Recall(), m.F1(), m.Iou());
  };
  for (std::size_t c = 0; c < camera_metrics.size(); ++c)
    row(c < summary.cameras.size() ? summary.cameras[c].camera : std::to_string(c), camera_metrics[c]);
  row("overall", overall);
  return table;
}

bool SegmentPipelineOptions::Check(std::string* why) const {
  const auto fail = [why](std::string message) {
    if (why) *why = std::move(message);
    return false;
  };
  if (capture.empty()) return fail("no capture folder given");
  CaptureSegmenterOptions segmenter_options = segmenter;
  try {
    segmenter_options.colour_mode = ParseSegmentColourMode(colour_mode);
  } catch (const InvalidInputError& error) {
    return fail(error.what());
  }
  std::string reason;
  if (!segmenter_options.Check(&reason)) return fail(reason);
  return true;
}

std::string SegmentPipelineSummary::ToString() const {
  return fmt::format("{}; masks in {}", summary.ToString(), masks_dir.string());
}

SegmentPipelineSummary RunSegmentPipeline(
    const SegmentPipelineOptions& options,
    const std::function<void(int done, int total)>& progress) {
  if (std::string why; !options.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  CaptureSegmenterOptions segmenter_options = options.segmenter;
  segmenter_options.colour_mode = ParseSegmentColourMode(options.colour_mode);
  // Cheap checks first: the output folder, then the capture.
  if (!options.out.empty() && fs::exists(options.out) && !options.overwrite)
    MARKERLESS_THROW(InvalidInputError, "{} exists; pass --overwrite to replace it",
                     options.out.string());
  const Capture capture = Capture::Open(options.capture);
  if (options.out.empty() && !options.overwrite &&
      (capture.manifest().masks.present() || fs::exists(capture.dir() / "masks")))
    MARKERLESS_THROW(InvalidInputError,
                     "capture {} already has masks ({}); pass --overwrite to replace them",
                     capture.dir().string(), (capture.dir() / "masks").string());
  if (options.eval && !capture.HasGroundTruthMasks()) {
    MARKERLESS_THROW(InvalidInputError,
                     "--eval: capture {} has no ground-truth masks (\"ground_truth_masks\" in {})",
                     capture.dir().string(), kCaptureManifestFile);
  }
  CaptureSegmenter segmenter(capture, segmenter_options);

  const bool into_capture = options.out.empty();
  const fs::path final_dir = into_capture ? capture.dir() / "masks" : options.out;
  StagedDirectory staged(final_dir, options.overwrite);
  for (const Camera& camera : capture.rig().cameras) fs::create_directories(staged.staging() / camera.name);

  SegmentPipelineSummary result;
  result.masks_dir = final_dir;
  if (options.eval) result.camera_metrics.resize(capture.NumCameras());
  const std::vector<std::string> names = capture.rig().Names();
  result.summary = segmenter.SegmentAll(
      [&](int camera, int frame, const GrayImage& mask, const FrameSegmentStats&) {
        WritePng(staged.staging() / names[camera] / fmt::format("{:06}.png", frame), mask);
        if (options.eval) {
          // Calls for one camera are serial, so its metrics need no lock.
          result.camera_metrics[camera].Add(
              mask, capture.ReadGroundTruthMask(camera, frame),
              fmt::format("camera '{}' frame {}", names[camera], frame));
        }
      },
      progress);
  for (const MaskMetrics& metrics : result.camera_metrics) result.overall.Merge(metrics);
  staged.Commit();
  if (into_capture) {
    CaptureManifest manifest = capture.manifest();
    manifest.masks = ImageSequence("masks", capture.NumFrames());
    WriteCaptureManifest(capture.dir() / kCaptureManifestFile, manifest);
  }
  return result;
}

}  // namespace markerless
