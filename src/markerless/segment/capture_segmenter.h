// Segmentation of a whole capture (io/capture.h): per camera, a static background model
// (background_model.h) learned from the capture's background-only frames, then every frame
// classified and cleaned (mask_cleanup.h) one at a time, in memory.
//
// Per camera: the background frames background/<camera>/ are split into
// manifest.background_periods consecutive periods, one mixture component per period
// (BackgroundModelOptions::num_components is set from the manifest). Colour or grayscale per the
// frames (ColourMode::kAuto: a camera whose background frames all have R = G = B everywhere gets a
// grayscale model). Masks are 0 / 255 (255 = foreground); a shadow pixel is 0 unless the shadow
// mask_value says otherwise (then the clean-up treats it as background).
//
// Threads: the constructor learns the cameras in parallel (oneTBB); SegmentAll runs the cameras
// in parallel, each camera's frames in increasing order (a video is decoded once). Every mask
// depends only on its camera's background frames and its own frame, so the results are identical
// for any thread count. Warnings (empty or all-foreground masks) name the camera and frame; they
// are collected and logged (spdlog warn) in camera then frame order, so the log is deterministic.
//
// Memory: learning holds one camera's background frames per worker (N W H 3 bytes) while it
// learns; the fixed state afterwards is BackgroundModel::BytesPerPixel() (k (4 d + 4) bytes: 48 for
// k = 3 colour) per pixel and camera, plus per camera one frame, one mask and the clean-up scratch:
// a sequence of any length runs in constant memory.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "markerless/image/image.h"
#include "markerless/io/capture.h"
#include "markerless/segment/background_model.h"
#include "markerless/segment/mask_cleanup.h"

namespace markerless {

enum class SegmentColourMode {
  kAuto,    // grayscale model when every background frame of the camera has R = G = B
  kColour,  // colour model (InvalidInputError for a grayscale camera, naming camera and frame)
  kGray,    // grayscale model (luma of colour frames)
};
// "auto" | "colour" (also "color") | "gray" (also "grey"); InvalidInputError otherwise.
SegmentColourMode ParseSegmentColourMode(std::string_view name);

// Defaults tuned on segment_quality_bench (synthetic captures with sensor noise and gain
// flicker): a low false-positive rate (gain flicker shifts every pixel of a frame a little; raw
// F1 0.966 at 1e-4, 0.982 at 1e-5 on the procedural room at 320x240) and a gentler clean-up
// (closing radius 2 and holes up to 0.2% of the image merge arms with the torso).
BackgroundModelOptions CaptureModelDefaults();       // fpr 1e-5, shadow suppression and gain on
MaskCleanupOptions CaptureCleanupDefaults();         // closing 1, holes <= 0.03% of W * H

struct CaptureSegmenterOptions {
  BackgroundModelOptions model = CaptureModelDefaults();  // num_components, colour set per camera
  SegmentColourMode colour_mode = SegmentColourMode::kAuto;
  bool cleanup = true;                // apply MaskCleaner to every raw mask
  MaskCleanupOptions cleanup_options = CaptureCleanupDefaults();
  int threads = 0;                    // worker threads (0: all cores); results identical
  int max_logged_warnings_per_camera = 5;  // further warnings are counted, not logged one by one
  bool Check(std::string* why = nullptr) const;
};

// What segmenting one (camera, frame) found.
struct FrameSegmentStats {
  ClassifyStats classify;             // the raw mask
  MaskCleanupStats cleanup;           // zero when the clean-up is off
  std::optional<std::string> warning; // empty or all-foreground mask (names camera and frame)
  double ForegroundFraction() const;  // of the final mask
};

struct CameraSegmentSummary {
  std::string camera;
  bool colour = true;                 // the model's kind
  BackgroundLearnSummary learn;
  int frames = 0;                     // frames segmented
  double foreground_fraction_sum = 0; // sum over frames of the final mask's foreground fraction
  int empty_frames = 0;
  int all_foreground_frames = 0;
  std::vector<std::string> warnings;  // every warning, frame order
};

struct CaptureSegmentSummary {
  std::vector<CameraSegmentSummary> cameras;
  int frames = 0;                     // frames per camera segmented
  double learn_seconds = 0;
  double segment_seconds = 0;
  int Warnings() const;
  std::string ToString() const;       // one line for the terminal
};

// Called once per (camera, frame) by SegmentAll, from worker threads: calls for one camera come
// from one thread at a time in increasing frame order; different cameras run concurrently, so a
// sink that shares state between cameras must lock. The mask is only valid during the call.
using SegmentSink =
    std::function<void(int camera, int frame, const GrayImage& mask, const FrameSegmentStats& stats)>;

class CaptureSegmenter {
 public:
  // Learns one model per camera (parallel over cameras). `capture` must outlive the segmenter.
  // InvalidInputError naming the capture (and camera / frame where one is at fault): bad options,
  // no background frames, too few for the periods, frames of different sizes, a grayscale camera
  // with SegmentColourMode::kColour.
  CaptureSegmenter(const Capture& capture, const CaptureSegmenterOptions& options);
  ~CaptureSegmenter();
  CaptureSegmenter(CaptureSegmenter&&) noexcept;
  CaptureSegmenter& operator=(CaptureSegmenter&&) noexcept;

  int NumCameras() const { return static_cast<int>(cameras_.size()); }
  const Capture& capture() const { return *capture_; }
  const CaptureSegmenterOptions& options() const { return options_; }
  const BackgroundModel& model(int camera) const;
  const BackgroundLearnSummary& learn_summary(int camera) const;

  // Reads frame `frame` of `camera` from the capture and segments it (below). Safe to call
  // concurrently for different cameras, not for the same camera.
  GrayImage SegmentFrame(int camera, int frame, FrameSegmentStats* stats = nullptr);
  // Segments an in-memory frame of `camera` into *mask (resized when needed; no allocation once
  // it has the frame's size and the camera's scratch is warm). frame_index names the frame in
  // messages. Same thread-safety as SegmentFrame.
  FrameSegmentStats Segment(int camera, const RgbImage& frame, int frame_index, GrayImage* mask);

  // Every frame of every camera (frames [first_frame, last_frame], -1: the last), calling sink
  // for each; progress(done, total) on any thread, serialised, done increasing. Logs the
  // warnings (see the file comment) and returns the summary.
  CaptureSegmentSummary SegmentAll(const SegmentSink& sink,
                                   const std::function<void(int done, int total)>& progress = {},
                                   int first_frame = 0, int last_frame = -1);

 private:
  struct CameraState;
  const Capture* capture_ = nullptr;
  CaptureSegmenterOptions options_;
  std::vector<std::unique_ptr<CameraState>> cameras_;
  double learn_seconds_ = 0;
};

}  // namespace markerless
