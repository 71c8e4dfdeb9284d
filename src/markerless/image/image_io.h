// Reading and writing image files (PNG, JPEG, ... through OpenCV's codecs, which stay private).
// Writes are atomic (encoded in memory, then file_util.h's WriteFileAtomically). Errors name
// the file: IoError when it cannot be read or written, ParseError when it cannot be decoded,
// InvalidInputError for an image whose size and data disagree.
#pragma once

#include <filesystem>

#include "markerless/image/image.h"

namespace markerless {

// 8-bit PNG files (RGB, or one grey channel), whatever the path's extension.
void WritePng(const std::filesystem::path& path, const RgbImage& image);
void WritePng(const std::filesystem::path& path, const GrayImage& image);

// Any image file OpenCV decodes, converted to 8-bit RGB (grey files are replicated) or to
// 8-bit grey (colour files use OpenCV's luma weights 0.299 R + 0.587 G + 0.114 B).
RgbImage ReadImageRgb(const std::filesystem::path& path);
GrayImage ReadImageGray(const std::filesystem::path& path);

}  // namespace markerless
