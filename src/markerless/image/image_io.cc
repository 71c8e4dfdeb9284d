#include "markerless/image/image_io.h"

#include <cstring>
#include <ostream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "markerless/util/error.h"
#include "markerless/util/file_util.h"

namespace markerless {

namespace {

template <typename ImageT>
void CheckWritable(const std::filesystem::path& path, const ImageT& image) {
  if (image.width < 1 || image.height < 1 || !image.IsConsistent()) {
    MARKERLESS_THROW(
        InvalidInputError, "{}: cannot write a {}x{} image with {} values ({} channel(s) expected)",
        path.string(), image.width, image.height, image.data.size(), ImageT::kChannels);
  }
}

// Encodes `mat` (8-bit grey or BGR) as PNG in memory and writes it atomically.
void WritePngMat(const std::filesystem::path& path, const cv::Mat& mat) {
  std::vector<unsigned char> bytes;
  try {
    if (!cv::imencode(".png", mat, bytes)) {
      MARKERLESS_THROW(IoError, "{}: PNG encoding failed", path.string());
    }
  } catch (const cv::Exception& error) {
    MARKERLESS_THROW(IoError, "{}: PNG encoding failed: {}", path.string(), error.what());
  }
  WriteFileAtomically(
      path,
      [&](std::ostream& out) {
        out.write(reinterpret_cast<const char*>(bytes.data()),
                  static_cast<std::streamsize>(bytes.size()));
      },
      /*binary=*/true);
}

// Decodes a whole file with OpenCV; `flags` is cv::IMREAD_COLOR or cv::IMREAD_GRAYSCALE.
cv::Mat DecodeFile(const std::filesystem::path& path, int flags) {
  std::error_code ignored;
  if (std::filesystem::is_directory(path, ignored)) {
    MARKERLESS_THROW(IoError, "{}: is a folder, not an image file", path.string());
  }
  const std::string bytes = ReadFileToString(path);  // IoError naming the path
  if (bytes.empty()) throw ParseError(path.string(), 0, "empty file, not an image");
  cv::Mat decoded;
  try {
    const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1,
                         const_cast<char*>(bytes.data()));
    decoded = cv::imdecode(buffer, flags);
  } catch (const cv::Exception& error) {
    throw ParseError(path.string(), 0, std::string("cannot decode image: ") + error.what());
  }
  if (decoded.empty()) {
    throw ParseError(path.string(), 0, "not an image in a format OpenCV can decode");
  }
  return decoded;
}

}  // namespace

void WritePng(const std::filesystem::path& path, const RgbImage& image) {
  CheckWritable(path, image);
  const cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.data.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  WritePngMat(path, bgr);
}

void WritePng(const std::filesystem::path& path, const GrayImage& image) {
  CheckWritable(path, image);
  const cv::Mat gray(image.height, image.width, CV_8UC1, const_cast<uint8_t*>(image.data.data()));
  WritePngMat(path, gray);
}

RgbImage ReadImageRgb(const std::filesystem::path& path) {
  const cv::Mat bgr = DecodeFile(path, cv::IMREAD_COLOR);
  RgbImage image(bgr.cols, bgr.rows);
  cv::Mat rgb(image.height, image.width, CV_8UC3, image.data.data());
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);  // writes into image.data (same size and type)
  return image;
}

GrayImage ReadImageGray(const std::filesystem::path& path) {
  const cv::Mat gray = DecodeFile(path, cv::IMREAD_GRAYSCALE);
  GrayImage image(gray.cols, gray.rows);
  for (int y = 0; y < gray.rows; ++y)
    std::memcpy(image.pixel(0, y), gray.ptr<uint8_t>(y), static_cast<std::size_t>(gray.cols));
  return image;
}

}  // namespace markerless
