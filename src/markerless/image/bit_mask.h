// Bit-packed binary masks and their bit operations: the mask type that render, segment, track and
// eval share.
//
// Pixel convention (camera.h, image.h): pixel (x, y) is column x, row y; its centre is at pixel
// coordinates (x, y). Masks are bit-packed so that the tracker compares a rendered silhouette
// with an observed one by XOR and popcount over 64-bit words.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "markerless/image/image.h"

namespace markerless {

// Bit-packed binary mask, row-major. Row y is words_per_row() uint64 words; pixel x is bit
// (x % 64) (LSB first) of word x / 64. Padding bits past width are always 0 (all ops keep that
// invariant; code writing through Row() must too).
class BitMask {
 public:
  BitMask() = default;
  BitMask(int width, int height);  // all clear; InvalidInputError for a negative size
  // Clears; reuses the capacity (no allocation when width x height fits what was held).
  void Resize(int width, int height);

  int width() const { return width_; }
  int height() const { return height_; }
  int words_per_row() const { return words_per_row_; }
  bool empty() const { return width_ == 0 || height_ == 0; }

  bool Get(int x, int y) const {
    return (words_[Index(x, y)] >> (x & 63)) & 1u;
  }
  void Set(int x, int y, bool value = true) {
    const std::uint64_t bit = std::uint64_t{1} << (x & 63);
    std::uint64_t& word = words_[Index(x, y)];
    word = value ? (word | bit) : (word & ~bit);
  }
  std::uint64_t* Row(int y) { return words_.data() + static_cast<std::size_t>(y) * words_per_row_; }
  const std::uint64_t* Row(int y) const {
    return words_.data() + static_cast<std::size_t>(y) * words_per_row_;
  }
  // All height * words_per_row words, row after row.
  std::span<std::uint64_t> words() { return words_; }
  std::span<const std::uint64_t> words() const { return words_; }
  // The valid bits of the last word of a row (all ones when width % 64 == 0).
  std::uint64_t LastWordMask() const {
    return (width_ & 63) ? (std::uint64_t{1} << (width_ & 63)) - 1 : ~std::uint64_t{0};
  }

  void Clear();
  std::int64_t Count() const;  // set pixels (popcount)
  bool operator==(const BitMask& other) const;

 private:
  std::size_t Index(int x, int y) const {
    return static_cast<std::size_t>(y) * words_per_row_ + (x >> 6);
  }

  int width_ = 0;
  int height_ = 0;
  int words_per_row_ = 0;
  std::vector<std::uint64_t> words_;
};

// Pixel counts of set operations; the sizes must match (InvalidInputError naming both).
std::int64_t CountXor(const BitMask& a, const BitMask& b);     // |a xor b|
std::int64_t CountAndNot(const BitMask& a, const BitMask& b);  // |a and not b|
std::int64_t CountAnd(const BitMask& a, const BitMask& b);     // |a and b|
void OrInto(const BitMask& source, BitMask* target);           // target |= source (same size)

// The mask as text for test failure messages: one line per row, '#' set and '.' clear.
std::string MaskToString(const BitMask& mask);

GrayImage MaskToGray(const BitMask& mask);  // 255 set, 0 clear
BitMask MaskFromGray(const GrayImage& image, std::uint8_t threshold = 128);  // value >= threshold -> set

// Box-downsample by an integer factor >= 1: the coarse image is ceil(width / factor) x
// ceil(height / factor); coarse pixel (X, Y) covers the fine pixels [factor X, factor X + factor)
// x [factor Y, ...) that exist, and is set when >= half of them are.
BitMask DownsampleMask(const BitMask& mask, int factor);
void DownsampleMask(const BitMask& mask, int factor, BitMask* coarse);  // reuses coarse's storage

// The mask with its holes filled: clear pixels not 4-connected (through clear pixels) to a clear
// pixel on the image border become set. `filled` must not be `&mask`; its storage is reused.
void FillHoles(const BitMask& mask, BitMask* filled);
// Outer contour: set pixels of the hole-filled mask with a 4-neighbour outside it (or on the image
// border). Contour pixels are a subset of the mask; inner (hole) boundaries are not included.
// `contour` must not be `&mask`; its storage is reused (no allocation once it is large enough,
// for widths up to 16384).
void ExtractOuterContour(const BitMask& mask, BitMask* contour);

}  // namespace markerless
