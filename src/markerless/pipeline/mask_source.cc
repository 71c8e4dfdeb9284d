#include "markerless/pipeline/mask_source.h"

#include "markerless/image/image_io.h"
#include "markerless/util/error.h"
#include "markerless/util/require.h"

namespace markerless {

MaskSource::MaskSource(const Capture& capture, const std::string& kind,
                       const CaptureSegmenterOptions& segmenter_options)
    : capture_(capture) {
  kind_ = kind;
  if (kind_ == "auto") {
    if (capture.manifest().masks.present()) {
      kind_ = "capture";
    } else if (capture.NumBackgroundFrames() > 0) {
      kind_ = "segment";
    } else {
      MARKERLESS_THROW(InvalidInputError,
                       "capture {} has neither masks nor background frames: run `markerless "
                       "segment` on a capture with background frames, or add masks/ to it",
                       capture.dir().string());
    }
  }
  if (kind_ == "capture") {
    MARKERLESS_REQUIRE(capture.manifest().masks.present(),
                     "--masks capture: capture {} has no masks (capture.json \"masks\"); run "
                     "`markerless segment` first",
                     capture.dir().string());
  } else if (kind_ == "segment") {
    if (capture.NumBackgroundFrames() == 0)
      MARKERLESS_THROW(InvalidInputError,
                       "--masks segment: capture {} has no background frames to segment with",
                       capture.dir().string());
    segmenter_ = std::make_unique<CaptureSegmenter>(capture, segmenter_options);
  } else if (kind_ == "truth") {
    MARKERLESS_REQUIRE(capture.HasGroundTruthMasks(),
                     "--masks truth: capture {} has no ground-truth masks",
                     capture.dir().string());
  } else {
    MARKERLESS_THROW(InvalidInputError,
                     "--masks '{}': expected auto, capture, segment or truth", kind);
  }
}

void MaskSource::Read(int camera, int frame, GrayImage* mask) {
  if (kind_ == "capture") {
    *mask = ReadImageGray(capture_.FramePath(capture_.manifest().masks, camera, frame));
  } else if (kind_ == "truth") {
    *mask = capture_.ReadGroundTruthMask(camera, frame);
  } else {
    *mask = segmenter_->SegmentFrame(camera, frame);
  }
}

}  // namespace markerless
