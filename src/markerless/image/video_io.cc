#include "markerless/image/video_io.h"

#include <cmath>
#include <string>
#include <system_error>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <opencv2/videoio/registry.hpp>

#include "markerless/util/error.h"
#include "markerless/util/file_util.h"

namespace markerless {

namespace {

// FFmpeg when OpenCV has it (deterministic decoding, no GStreamer or image-sequence guessing),
// else whatever backend OpenCV picks.
int PreferredBackend() {
  return cv::videoio_registry::hasBackend(cv::CAP_FFMPEG) ? cv::CAP_FFMPEG : cv::CAP_ANY;
}

}  // namespace

// --- VideoReader ------------------------------------------------------------------------------

struct VideoReader::State {
  std::filesystem::path path;
  cv::VideoCapture capture;
  cv::Mat bgr;  // decoder output, reused
  int width = 0;
  int height = 0;
  double frame_rate_hz = 0;
  std::int64_t frame_count = 0;
  std::int64_t position = 0;

  void Open() {
    capture.release();
    position = 0;
    bool opened = false;
    try {
      opened = capture.open(path.string(), PreferredBackend());
    } catch (const cv::Exception& error) {
      MARKERLESS_THROW(IoError, "{}: cannot open video: {}", path.string(), error.what());
    }
    if (!opened || !capture.isOpened()) {
      MARKERLESS_THROW(IoError, "{}: cannot open video (not a video file, or no decoder for it)",
                       path.string());
    }
    width = static_cast<int>(capture.get(cv::CAP_PROP_FRAME_WIDTH));
    height = static_cast<int>(capture.get(cv::CAP_PROP_FRAME_HEIGHT));
    const double fps = capture.get(cv::CAP_PROP_FPS);
    frame_rate_hz = std::isfinite(fps) && fps > 0 ? fps : 0.0;
    const double count = capture.get(cv::CAP_PROP_FRAME_COUNT);
    frame_count = std::isfinite(count) && count > 0 ? static_cast<std::int64_t>(count) : 0;
    if (width < 1 || height < 1) {
      MARKERLESS_THROW(IoError, "{}: video reports an invalid frame size {}x{}", path.string(),
                       width, height);
    }
  }

  bool Grab() {
    bool ok = false;
    try {
      ok = capture.grab();
    } catch (const cv::Exception& error) {
      MARKERLESS_THROW(IoError, "{}: decoding frame {} failed: {}", path.string(), position,
                       error.what());
    }
    if (ok) ++position;
    return ok;
  }
};

VideoReader::VideoReader(const std::filesystem::path& path) : state_(std::make_unique<State>()) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    MARKERLESS_THROW(IoError, "{}: cannot open video: no such file", path.string());
  }
  state_->path = path;
  state_->Open();
}

VideoReader::~VideoReader() = default;
VideoReader::VideoReader(VideoReader&&) noexcept = default;
VideoReader& VideoReader::operator=(VideoReader&&) noexcept = default;

const std::filesystem::path& VideoReader::path() const { return state_->path; }
int VideoReader::width() const { return state_->width; }
int VideoReader::height() const { return state_->height; }
double VideoReader::frame_rate_hz() const { return state_->frame_rate_hz; }
std::int64_t VideoReader::frame_count() const { return state_->frame_count; }
std::int64_t VideoReader::position() const { return state_->position; }

bool VideoReader::Read(RgbImage* frame) {
  MARKERLESS_CHECK(frame != nullptr, "VideoReader::Read needs an output image");
  State& s = *state_;
  if (!s.Grab()) return false;
  try {
    if (!s.capture.retrieve(s.bgr) || s.bgr.empty()) {
      MARKERLESS_THROW(IoError, "{}: frame {} could not be decoded", s.path.string(),
                       s.position - 1);
    }
  } catch (const cv::Exception& error) {
    MARKERLESS_THROW(IoError, "{}: decoding frame {} failed: {}", s.path.string(), s.position - 1,
                     error.what());
  }
  if (s.bgr.type() != CV_8UC3) {
    MARKERLESS_THROW(IoError, "{}: frame {} is not 8-bit 3-channel (OpenCV type {})",
                     s.path.string(), s.position - 1, s.bgr.type());
  }
  if (frame->width != s.bgr.cols || frame->height != s.bgr.rows || !frame->IsConsistent()) {
    *frame = RgbImage(s.bgr.cols, s.bgr.rows);
  }
  cv::Mat rgb(frame->height, frame->width, CV_8UC3, frame->data.data());
  cv::cvtColor(s.bgr, rgb, cv::COLOR_BGR2RGB);  // writes into frame->data (same size and type)
  return true;
}

void VideoReader::Seek(std::int64_t frame) {
  MARKERLESS_CHECK(frame >= 0, "{}: cannot seek to frame {}", state_->path.string(), frame);
  State& s = *state_;
  if (frame < s.position) s.Open();
  while (s.position < frame) {
    if (!s.Grab()) {
      // Past the end: the next Read returns false. Keep position at the requested frame so
      // that it stays meaningful for the caller.
      s.position = frame;
      return;
    }
  }
}

// --- VideoWriter ------------------------------------------------------------------------------

struct VideoWriter::State {
  std::filesystem::path path;
  cv::VideoWriter writer;
  cv::Mat bgr;  // conversion buffer, reused
  int width = 0;
  int height = 0;
  std::int64_t frames_written = 0;
  bool closed = false;
};

VideoWriter::VideoWriter(const std::filesystem::path& path, double frame_rate_hz, int width,
                         int height)
    : state_(std::make_unique<State>()) {
  MARKERLESS_CHECK(std::isfinite(frame_rate_hz) && frame_rate_hz > 0,
                   "{}: video frame rate {} must be positive", path.string(), frame_rate_hz);
  MARKERLESS_CHECK(width >= 1 && height >= 1, "{}: invalid video frame size {}x{}", path.string(),
                   width, height);
  const std::string extension = LowerExtension(path);
  int fourcc = 0;
  if (extension == ".mp4") {
    fourcc = cv::VideoWriter::fourcc('m', 'p', '4', 'v');
  } else if (extension == ".avi") {
    fourcc = cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
  } else if (extension == ".mkv") {
    fourcc = cv::VideoWriter::fourcc('F', 'F', 'V', '1');  // lossless
  } else {
    MARKERLESS_THROW(InvalidInputError,
                     "{}: unsupported video extension '{}' (use .mp4, .avi or .mkv)", path.string(),
                     extension);
  }
  State& s = *state_;
  s.path = path;
  s.width = width;
  s.height = height;
  bool opened = false;
  try {
    opened = s.writer.open(path.string(), PreferredBackend(), fourcc, frame_rate_hz,
                           cv::Size(width, height), true);
  } catch (const cv::Exception& error) {
    MARKERLESS_THROW(IoError, "{}: cannot open video for writing: {}", path.string(), error.what());
  }
  if (!opened || !s.writer.isOpened()) {
    MARKERLESS_THROW(IoError, "{}: cannot open video for writing (folder missing or no encoder)",
                     path.string());
  }
}

VideoWriter::~VideoWriter() {
  if (state_ && !state_->closed) {
    try {
      state_->writer.release();
    } catch (...) {
      // Destructors never throw; Close() reports errors.
    }
  }
}
VideoWriter::VideoWriter(VideoWriter&&) noexcept = default;
VideoWriter& VideoWriter::operator=(VideoWriter&&) noexcept = default;

void VideoWriter::Write(const RgbImage& frame) {
  State& s = *state_;
  MARKERLESS_CHECK(!s.closed, "{}: Write after Close", s.path.string());
  if (frame.width != s.width || frame.height != s.height || !frame.IsConsistent()) {
    MARKERLESS_THROW(InvalidInputError, "{}: frame {} is {}x{} ({} values), the video is {}x{}",
                     s.path.string(), s.frames_written, frame.width, frame.height,
                     frame.data.size(), s.width, s.height);
  }
  const cv::Mat rgb(frame.height, frame.width, CV_8UC3,
                    const_cast<std::uint8_t*>(frame.data.data()));
  cv::cvtColor(rgb, s.bgr, cv::COLOR_RGB2BGR);
  try {
    s.writer.write(s.bgr);
  } catch (const cv::Exception& error) {
    MARKERLESS_THROW(IoError, "{}: writing frame {} failed: {}", s.path.string(), s.frames_written,
                     error.what());
  }
  ++s.frames_written;
}

void VideoWriter::Close() {
  State& s = *state_;
  if (s.closed) return;
  s.closed = true;
  try {
    s.writer.release();
  } catch (const cv::Exception& error) {
    MARKERLESS_THROW(IoError, "{}: closing the video failed: {}", s.path.string(), error.what());
  }
}

std::int64_t VideoWriter::frames_written() const { return state_->frames_written; }

}  // namespace markerless
