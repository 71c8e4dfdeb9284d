// Reading and writing video files through OpenCV's videoio (kept private behind a pimpl).
//
// Frames are RgbImage in red, green, blue order (image.h), converted from and to OpenCV's BGR.
// Frame indices are 0-based; frame k is the (k+1)-th frame the decoder returns. Errors name the
// file: IoError when the file cannot be opened (missing, not a video, no codec) or written.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>

#include "markerless/image/image.h"

namespace markerless {

// Sequential decoding of a video file into RgbImage.
class VideoReader {
 public:
  explicit VideoReader(const std::filesystem::path& path);  // IoError naming the file
  ~VideoReader();
  VideoReader(VideoReader&&) noexcept;
  VideoReader& operator=(VideoReader&&) noexcept;

  const std::filesystem::path& path() const;
  int width() const;                 // [pixels], of the decoded frames
  int height() const;                // [pixels]
  double frame_rate_hz() const;      // as stored in the container (0 when unknown)
  std::int64_t frame_count() const;  // as reported by the container (may be approximate)

  // Decodes the next frame into *frame (resized as needed; no allocation when its size already
  // matches). Returns false at the end of the stream (frame untouched).
  bool Read(RgbImage* frame);
  std::int64_t position() const;  // index of the frame the next Read returns

  // Makes the next Read return frame `frame` exactly: decodes forward from the current position,
  // or reopens the file and decodes forward from the start when seeking backwards. (Container
  // seeking is not used: it lands on key frames and is inexact for many codecs.)
  // InvalidInputError for a negative frame; a frame past the end makes the next Read return false.
  void Seek(std::int64_t frame);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// Encodes RgbImage frames into a video file: fourcc "mp4v" for .mp4, "MJPG" for .avi (both lossy),
// "FFV1" for .mkv (lossless: frames decode to the exact pixels written); other extensions:
// InvalidInputError. IoError when the encoder cannot be opened. Every frame must
// have the width and height given at construction (InvalidInputError otherwise).
// The file is written in place (not atomically); write it inside a StagedDirectory.
class VideoWriter {
 public:
  VideoWriter(const std::filesystem::path& path, double frame_rate_hz, int width, int height);
  ~VideoWriter();  // closes
  VideoWriter(VideoWriter&&) noexcept;
  VideoWriter& operator=(VideoWriter&&) noexcept;

  void Write(const RgbImage& frame);
  void Close();  // flushes and closes; Write after Close is an InvalidInputError
  std::int64_t frames_written() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace markerless
