// Image types: plain row-major pixel buffers with interleaved channels (no OpenCV here).
//
// Pixel (x, y) is column x (to the right) and row y (down); its centre is at pixel coordinates
// (x, y) in the camera convention (camera.h), so pixel (0, 0) covers [-0.5, 0.5]^2.
// Channel c of pixel (x, y) is data[(y * width + x) * kChannels + c]. RGB images store red,
// green, blue in that order (not OpenCV's BGR).
#pragma once

#include <cassert>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace markerless {

template <typename T, int Channels>
struct Image {
  using Value = T;
  static constexpr int kChannels = Channels;

  int width = 0;
  int height = 0;
  std::vector<T> data;  // width * height * kChannels values, row-major, channels interleaved

  Image() = default;
  // A width x height image with every value set to `fill`.
  Image(int width_in, int height_in, T fill = T{})
      : width(width_in),
        height(height_in),
        data(static_cast<std::size_t>(width_in) * height_in * Channels, fill) {
    assert(width_in >= 0 && height_in >= 0);
  }

  bool empty() const { return width == 0 || height == 0; }
  std::size_t NumPixels() const { return static_cast<std::size_t>(width) * height; }
  bool Contains(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  // True when data holds exactly width * height * kChannels values.
  bool IsConsistent() const {
    return width >= 0 && height >= 0 && data.size() == NumPixels() * Channels;
  }

  T& at(int x, int y, int c = 0) {
    assert(Contains(x, y) && c >= 0 && c < Channels);
    return data[(static_cast<std::size_t>(y) * width + x) * Channels + c];
  }
  const T& at(int x, int y, int c = 0) const {
    assert(Contains(x, y) && c >= 0 && c < Channels);
    return data[(static_cast<std::size_t>(y) * width + x) * Channels + c];
  }
  // The kChannels values of pixel (x, y).
  T* pixel(int x, int y) { return &at(x, y, 0); }
  const T* pixel(int x, int y) const { return &at(x, y, 0); }

  void Fill(T value) { data.assign(data.size(), value); }
  bool operator==(const Image&) const = default;
};

using RgbImage = Image<std::uint8_t, 3>;    // 8-bit red, green, blue
using GrayImage = Image<std::uint8_t, 1>;   // 8-bit intensity (also masks: 0 / 255)
using FloatImage = Image<float, 1>;         // e.g. depth [m] or distance [pixels]
using Int32Image = Image<std::int32_t, 1>;  // e.g. per-pixel triangle or label indices

}  // namespace markerless
