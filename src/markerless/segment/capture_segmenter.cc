#include "markerless/segment/capture_segmenter.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>

#include "markerless/util/error.h"
#include "markerless/util/parallel.h"
#include "markerless/util/timer.h"

namespace markerless {

namespace {

// Runs body(camera) for every camera on a pool of `threads` workers; exceptions are
// collected per camera and the one of the lowest camera index is rethrown (deterministic).
template <typename Body>
void ForEachCamera(int cameras, int threads, Body&& body) {
  std::vector<std::exception_ptr> errors(cameras);
  WorkerPool pool(threads);
  pool.ForEach(cameras, [&](int camera) {
    try {
      body(camera);
    } catch (...) {
      errors[camera] = std::current_exception();
    }
  });
  for (const std::exception_ptr& error : errors)
    if (error) std::rethrow_exception(error);
}

bool IsGrayFrame(const RgbImage& frame) {
  const std::uint8_t* p = frame.data.data();
  const std::size_t n = frame.NumPixels();
  for (std::size_t i = 0; i < n; ++i, p += 3)
    if (p[0] != p[1] || p[1] != p[2]) return false;
  return true;
}

std::string CaptureName(const Capture& capture) { return capture.dir().string(); }

}  // namespace

BackgroundModelOptions CaptureModelDefaults() {
  BackgroundModelOptions options;
  options.false_positive_rate = 1e-5;
  options.shadow.enabled = true;  // real rigs have floor shadows
  options.gain.enabled = true;
  return options;
}

MaskCleanupOptions CaptureCleanupDefaults() {
  MaskCleanupOptions options;
  options.closing_radius = 1;
  options.max_hole_area_fraction = 0.0003;
  return options;
}

SegmentColourMode ParseSegmentColourMode(std::string_view name) {
  if (name == "auto") return SegmentColourMode::kAuto;
  if (name == "colour" || name == "color") return SegmentColourMode::kColour;
  if (name == "gray" || name == "grey") return SegmentColourMode::kGray;
  MARKERLESS_THROW(InvalidInputError, "colour mode '{}' is not auto, colour or gray", name);
}

bool CaptureSegmenterOptions::Check(std::string* why) const {
  std::string problem;
  // num_components and colour are set per capture; check the rest with valid values there.
  BackgroundModelOptions m = model;
  m.num_components = 3;
  if (!m.Check(&problem)) {
  } else if (cleanup && !cleanup_options.Check(&problem)) {
  } else if (threads < 0) {
    problem = fmt::format("threads = {} is negative", threads);
  } else if (max_logged_warnings_per_camera < 0) {
    problem = fmt::format("max_logged_warnings_per_camera = {} is negative",
                          max_logged_warnings_per_camera);
  }
  if (why != nullptr) *why = problem;
  return problem.empty();
}

double FrameSegmentStats::ForegroundFraction() const {
  return cleanup.pixels > 0 ? cleanup.ForegroundFraction() : classify.ForegroundFraction();
}

int CaptureSegmentSummary::Warnings() const {
  int count = 0;
  for (const CameraSegmentSummary& camera : cameras) count += static_cast<int>(camera.warnings.size());
  return count;
}

std::string CaptureSegmentSummary::ToString() const {
  double fraction_sum = 0;
  int empty = 0, full = 0;
  for (const CameraSegmentSummary& camera : cameras) {
    fraction_sum += camera.foreground_fraction_sum;
    empty += camera.empty_frames;
    full += camera.all_foreground_frames;
  }
  const int masks = frames * static_cast<int>(cameras.size());
  const double seconds = segment_seconds > 0 ? segment_seconds : 1e-9;
  return fmt::format(
      "segmented {} frames x {} cameras = {} masks in {:.2f} s ({:.1f} masks/s; learning {:.2f} s); "
      "mean foreground {:.2f}%; {} empty, {} all-foreground",
      frames, cameras.size(), masks, segment_seconds, masks / seconds, learn_seconds,
      masks > 0 ? 100.0 * fraction_sum / masks : 0.0, empty, full);
}

struct CaptureSegmenter::CameraState {
  std::string name;
  BackgroundModel model;
  BackgroundLearnSummary learn;
  std::unique_ptr<MaskCleaner> cleaner;  // null when the clean-up is off
  RgbImage frame;                        // scratch for SegmentFrame
};

CaptureSegmenter::~CaptureSegmenter() = default;
CaptureSegmenter::CaptureSegmenter(CaptureSegmenter&&) noexcept = default;
CaptureSegmenter& CaptureSegmenter::operator=(CaptureSegmenter&&) noexcept = default;

CaptureSegmenter::CaptureSegmenter(const Capture& capture, const CaptureSegmenterOptions& options)
    : capture_(&capture), options_(options) {
  const std::string name = CaptureName(capture);
  if (std::string why; !options.Check(&why))
    MARKERLESS_THROW(InvalidInputError, "segmenting capture {}: {}", name, why);
  const CaptureManifest& manifest = capture.manifest();
  const int periods = manifest.background_periods;
  const int background = capture.NumBackgroundFrames();
  if (background == 0) {
    MARKERLESS_THROW(InvalidInputError,
                     "capture {} has no background-only frames (no \"background\" in {}); the "
                     "background model is learned from them (markerless synth writes {} periods "
                     "of them; record the empty scene before the subject enters)",
                     name, kCaptureManifestFile, periods);
  }
  if (periods < 1 || periods > BackgroundModel::kMaxComponents) {
    MARKERLESS_THROW(InvalidInputError,
                     "capture {}: background_periods = {} is outside 1..{} (one mixture component "
                     "per period)",
                     name, periods, BackgroundModel::kMaxComponents);
  }

  Timer timer;
  const int cameras = capture.NumCameras();
  cameras_.resize(cameras);
  ForEachCamera(cameras, options.threads, [&](int camera) {
    auto state = std::make_unique<CameraState>();
    state->name = capture.rig().cameras[camera].name;
    // All background frames of this camera (the model needs them all at once).
    std::vector<RgbImage> frames(background);
    bool gray = true;
    for (int i = 0; i < background; ++i) {
      frames[i] = capture.ReadBackgroundFrame(camera, i);
      if (i > 0 && (frames[i].width != frames[0].width || frames[i].height != frames[0].height)) {
        MARKERLESS_THROW(InvalidInputError,
                         "capture {}: camera '{}' background frame {} is {}x{} but background "
                         "frame 0 is {}x{}",
                         name, state->name, i, frames[i].width, frames[i].height, frames[0].width,
                         frames[0].height);
      }
      gray = gray && IsGrayFrame(frames[i]);
    }
    BackgroundModelOptions model_options = options.model;
    model_options.num_components = periods;
    switch (options.colour_mode) {
      case SegmentColourMode::kAuto: model_options.colour = !gray; break;
      case SegmentColourMode::kColour:
        if (gray) {
          MARKERLESS_THROW(InvalidInputError,
                           "capture {}: camera '{}' is grayscale (every background frame, from "
                           "frame 0, has R = G = B) but a colour model was asked for; use a "
                           "grayscale model (colour mode gray or auto)",
                           name, state->name);
        }
        model_options.colour = true;
        break;
      case SegmentColourMode::kGray: model_options.colour = false; break;
    }
    try {
      state->model = BackgroundModel::Learn(state->name, frames, model_options, &state->learn);
    } catch (const InvalidInputError& error) {
      MARKERLESS_THROW(InvalidInputError, "capture {}: camera '{}': {}", name, state->name,
                       error.what());
    }
    if (options.cleanup) state->cleaner = std::make_unique<MaskCleaner>(options.cleanup_options);
    cameras_[camera] = std::move(state);
  });
  learn_seconds_ = timer.ElapsedSeconds();
}

const BackgroundModel& CaptureSegmenter::model(int camera) const {
  MARKERLESS_CHECK(camera >= 0 && camera < NumCameras(), "camera {} out of range 0..{}", camera,
                   NumCameras() - 1);
  return cameras_[camera]->model;
}

const BackgroundLearnSummary& CaptureSegmenter::learn_summary(int camera) const {
  MARKERLESS_CHECK(camera >= 0 && camera < NumCameras(), "camera {} out of range 0..{}", camera,
                   NumCameras() - 1);
  return cameras_[camera]->learn;
}

FrameSegmentStats CaptureSegmenter::Segment(int camera, const RgbImage& frame, int frame_index,
                                            GrayImage* mask) {
  MARKERLESS_CHECK(camera >= 0 && camera < NumCameras(), "camera {} out of range 0..{}", camera,
                   NumCameras() - 1);
  MARKERLESS_CHECK(mask != nullptr, "mask must not be null");
  CameraState& state = *cameras_[camera];
  FrameSegmentStats stats;
  stats.classify = state.model.Classify(frame, mask, nullptr, frame_index);
  if (state.cleaner) {
    stats.cleanup = state.cleaner->Clean(mask);
    stats.warning = stats.cleanup.Warning(state.name, frame_index);
  } else {
    // The same flags as the clean-up would raise, from the raw mask.
    stats.cleanup.pixels = stats.classify.pixels;
    stats.cleanup.input_foreground = stats.cleanup.output_foreground = stats.classify.foreground_pixels;
    stats.cleanup.empty = stats.classify.foreground_pixels == 0;
    stats.cleanup.all_foreground = stats.classify.ForegroundFraction() >
                                   options_.cleanup_options.all_foreground_fraction;
    stats.warning = stats.cleanup.Warning(state.name, frame_index);
  }
  return stats;
}

GrayImage CaptureSegmenter::SegmentFrame(int camera, int frame, FrameSegmentStats* stats) {
  MARKERLESS_CHECK(camera >= 0 && camera < NumCameras(), "camera {} out of range 0..{}", camera,
                   NumCameras() - 1);
  CameraState& state = *cameras_[camera];
  state.frame = capture_->ReadFrame(camera, frame);
  GrayImage mask;
  FrameSegmentStats frame_stats = Segment(camera, state.frame, frame, &mask);
  if (stats != nullptr) *stats = std::move(frame_stats);
  return mask;
}

CaptureSegmentSummary CaptureSegmenter::SegmentAll(
    const SegmentSink& sink, const std::function<void(int done, int total)>& progress,
    int first_frame, int last_frame) {
  const int frames = capture_->NumFrames();
  if (last_frame < 0) last_frame = frames - 1;
  MARKERLESS_CHECK(first_frame >= 0 && first_frame <= last_frame && last_frame < frames,
                   "frame range {}..{} is not inside the capture's frames 0..{}", first_frame,
                   last_frame, frames - 1);
  const int count = last_frame - first_frame + 1;
  const int cameras = NumCameras();
  const int total = count * cameras;

  CaptureSegmentSummary summary;
  summary.frames = count;
  summary.learn_seconds = learn_seconds_;
  summary.cameras.resize(cameras);
  std::mutex progress_mutex;
  int done = 0;
  Timer timer;
  ForEachCamera(cameras, options_.threads, [&](int camera) {
    CameraState& state = *cameras_[camera];
    CameraSegmentSummary& camera_summary = summary.cameras[camera];
    camera_summary.camera = state.name;
    camera_summary.colour = state.model.num_channels() == 3;
    camera_summary.learn = state.learn;
    GrayImage mask;
    for (int frame = first_frame; frame <= last_frame; ++frame) {
      state.frame = capture_->ReadFrame(camera, frame);
      const FrameSegmentStats stats = Segment(camera, state.frame, frame, &mask);
      ++camera_summary.frames;
      camera_summary.foreground_fraction_sum += stats.ForegroundFraction();
      camera_summary.empty_frames += stats.cleanup.empty;
      camera_summary.all_foreground_frames += stats.cleanup.all_foreground;
      if (stats.warning) camera_summary.warnings.push_back(*stats.warning);
      if (sink) sink(camera, frame, mask, stats);
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(++done, total);
      }
    }
  });
  summary.segment_seconds = timer.ElapsedSeconds();
  for (const CameraSegmentSummary& camera : summary.cameras) {
    const int logged =
        std::min<int>(camera.warnings.size(), options_.max_logged_warnings_per_camera);
    for (int i = 0; i < logged; ++i) spdlog::warn("{}", camera.warnings[i]);
    if (static_cast<int>(camera.warnings.size()) > logged) {
      spdlog::warn("camera '{}': {} more frames with empty or all-foreground masks ({} empty, {} "
                   "all-foreground in all)",
                   camera.camera, camera.warnings.size() - logged, camera.empty_frames,
                   camera.all_foreground_frames);
    }
  }
  return summary;
}

}  // namespace markerless
