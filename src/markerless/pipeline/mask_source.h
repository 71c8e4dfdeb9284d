// Where the tracker's silhouettes come from: the capture's masks/, masks segmented on the fly
// from its background frames (segment/capture_segmenter.h), or its ground-truth masks.
#pragma once

#include <memory>
#include <string>

#include "markerless/image/image.h"
#include "markerless/io/capture.h"
#include "markerless/segment/capture_segmenter.h"

namespace markerless {

// Reads the masks of one frame from the chosen source. kind: "auto" (the capture's masks, else
// segmented from its background frames), "capture", "segment" or "truth". InvalidInputError (at
// construction) for an unknown kind or a capture lacking what the kind needs.
class MaskSource {
 public:
  MaskSource(const Capture& capture, const std::string& kind,
             const CaptureSegmenterOptions& segmenter_options);

  // capture | segment | truth ("auto" resolved).
  const std::string& kind() const { return kind_; }

  // The mask of one camera at one frame (0 background, 255 foreground).
  void Read(int camera, int frame, GrayImage* mask);

 private:
  const Capture& capture_;
  std::string kind_;
  std::unique_ptr<CaptureSegmenter> segmenter_;
};

}  // namespace markerless
