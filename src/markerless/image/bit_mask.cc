#include "markerless/image/bit_mask.h"

#include <algorithm>
#include <bit>

#include "markerless/util/cpu_dispatch.h"
#include "markerless/util/error.h"

namespace markerless {

namespace {

using U64 = std::uint64_t;
using I64 = std::int64_t;

// ---------------------------------------------------------------------------------------------
// Popcount kernels, compiled with and without POPCNT (util/cpu_dispatch.h).

enum class CountOp { kXor, kAndNot, kAnd, kSelf };

template <CountOp op>
inline I64 CountWordsImpl(const U64* a, const U64* b, std::size_t n) {
  I64 count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    U64 w;
    if constexpr (op == CountOp::kXor) {
      w = a[i] ^ b[i];
    } else if constexpr (op == CountOp::kAndNot) {
      w = a[i] & ~b[i];
    } else if constexpr (op == CountOp::kAnd) {
      w = a[i] & b[i];
    } else {
      w = a[i];
    }
    count += std::popcount(w);
  }
  return count;
}

MARKERLESS_POPCNT_CLONES I64 CountXorWords(const U64* a, const U64* b, std::size_t n) {
  return CountWordsImpl<CountOp::kXor>(a, b, n);
}
MARKERLESS_POPCNT_CLONES I64 CountAndNotWords(const U64* a, const U64* b, std::size_t n) {
  return CountWordsImpl<CountOp::kAndNot>(a, b, n);
}
MARKERLESS_POPCNT_CLONES I64 CountAndWords(const U64* a, const U64* b, std::size_t n) {
  return CountWordsImpl<CountOp::kAnd>(a, b, n);
}
MARKERLESS_POPCNT_CLONES I64 CountWords(const U64* a, std::size_t n) {
  return CountWordsImpl<CountOp::kSelf>(a, a, n);
}

void CheckSameSize(const BitMask& a, const BitMask& b, const char* what) {
  if (a.width() != b.width() || a.height() != b.height()) {
    MARKERLESS_THROW(InvalidInputError, "{}: mask sizes differ ({}x{} vs {}x{})", what, a.width(),
                     a.height(), b.width(), b.height());
  }
}

// ---------------------------------------------------------------------------------------------
// Row flood fill: the runs of `open` (1 = passable) that contain a seed bit, over a row of n
// words. Kogge-Stone segmented OR scans within a word, the carry crossing word boundaries.
inline U64 FillTowardsHigh(U64 open, U64 seeds) {
  U64 f = seeds & open, p = open;
  for (int k = 1; k < 64; k <<= 1) {
    f |= (f << k) & p;
    p &= p << k;
  }
  return f;
}
inline U64 FillTowardsLow(U64 open, U64 seeds) {
  U64 f = seeds & open, p = open;
  for (int k = 1; k < 64; k <<= 1) {
    f |= (f >> k) & p;
    p &= p >> k;
  }
  return f;
}
// out[w] = runs of open[] containing a bit of seeds[] (out may alias seeds).
void FillRuns(const U64* open, const U64* seeds, U64* out, int n) {
  U64 carry = 0;  // bit 0: the run reaching the previous word's top bit is filled
  for (int w = 0; w < n; ++w) {
    const U64 f = FillTowardsHigh(open[w], seeds[w] | carry);
    out[w] = f;
    carry = f >> 63;
  }
  carry = 0;
  for (int w = n - 1; w >= 0; --w) {
    const U64 f = FillTowardsLow(open[w], out[w] | (carry << 63));
    out[w] = f;
    carry = f & 1;
  }
}

// Rows of a mask shifted by one pixel: left_of(x) = row(x - 1), right_of(x) = row(x + 1).
inline U64 ShiftedFromLeft(const U64* row, int w) {  // bit x holds pixel x - 1
  return (row[w] << 1) | (w > 0 ? row[w - 1] >> 63 : 0);
}
inline U64 ShiftedFromRight(const U64* row, int w, int n) {  // bit x holds pixel x + 1
  return (row[w] >> 1) | (w + 1 < n ? row[w + 1] << 63 : 0);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// BitMask

BitMask::BitMask(int width, int height) { Resize(width, height); }

void BitMask::Resize(int width, int height) {
  if (width < 0 || height < 0)
    MARKERLESS_THROW(InvalidInputError, "BitMask size {}x{} must not be negative", width, height);
  width_ = width;
  height_ = height;
  words_per_row_ = (width + 63) / 64;
  words_.assign(static_cast<std::size_t>(words_per_row_) * height, 0);
}

void BitMask::Clear() { std::fill(words_.begin(), words_.end(), 0); }

std::int64_t BitMask::Count() const { return CountWords(words_.data(), words_.size()); }

bool BitMask::operator==(const BitMask& other) const {
  return width_ == other.width_ && height_ == other.height_ && words_ == other.words_;
}

std::int64_t CountXor(const BitMask& a, const BitMask& b) {
  CheckSameSize(a, b, "CountXor");
  return CountXorWords(a.words().data(), b.words().data(), a.words().size());
}

std::int64_t CountAndNot(const BitMask& a, const BitMask& b) {
  CheckSameSize(a, b, "CountAndNot");
  return CountAndNotWords(a.words().data(), b.words().data(), a.words().size());
}

std::int64_t CountAnd(const BitMask& a, const BitMask& b) {
  CheckSameSize(a, b, "CountAnd");
  return CountAndWords(a.words().data(), b.words().data(), a.words().size());
}

void OrInto(const BitMask& source, BitMask* target) {
  CheckSameSize(source, *target, "OrInto");
  const std::span<const U64> in = source.words();
  const std::span<U64> out = target->words();
  for (std::size_t i = 0; i < in.size(); ++i) out[i] |= in[i];
}

std::string MaskToString(const BitMask& mask) {
  std::string text;
  text.reserve(static_cast<std::size_t>(mask.width() + 1) * mask.height());
  for (int y = 0; y < mask.height(); ++y) {
    for (int x = 0; x < mask.width(); ++x) text.push_back(mask.Get(x, y) ? '#' : '.');
    text.push_back('\n');
  }
  return text;
}

GrayImage MaskToGray(const BitMask& mask) {
  GrayImage image(mask.width(), mask.height(), 0);
  for (int y = 0; y < mask.height(); ++y)
    for (int x = 0; x < mask.width(); ++x)
      if (mask.Get(x, y)) image.at(x, y) = 255;
  return image;
}

BitMask MaskFromGray(const GrayImage& image, std::uint8_t threshold) {
  if (!image.IsConsistent()) {
    MARKERLESS_THROW(InvalidInputError, "MaskFromGray: image {}x{} holds {} values", image.width,
                     image.height, image.data.size());
  }
  BitMask mask(image.width, image.height);
  for (int y = 0; y < image.height; ++y) {
    U64* row = mask.Row(y);
    const std::uint8_t* in = image.data.data() + static_cast<std::size_t>(y) * image.width;
    for (int x = 0; x < image.width; ++x)
      if (in[x] >= threshold) row[x >> 6] |= U64{1} << (x & 63);
  }
  return mask;
}

MARKERLESS_POPCNT_CLONES void DownsampleMask(const BitMask& mask, int factor, BitMask* coarse) {
  if (factor < 1) MARKERLESS_THROW(InvalidInputError, "DownsampleMask: factor {} must be >= 1", factor);
  if (coarse == &mask) MARKERLESS_THROW(InvalidInputError, "DownsampleMask: output aliases input");
  const int width = mask.width(), height = mask.height();
  coarse->Resize((width + factor - 1) / factor, (height + factor - 1) / factor);
  for (int cy = 0; cy < coarse->height(); ++cy) {
    const int y_begin = cy * factor, y_end = std::min(height, y_begin + factor);
    U64* out = coarse->Row(cy);
    for (int cx = 0; cx < coarse->width(); ++cx) {
      const int x_begin = cx * factor, x_end = std::min(width, x_begin + factor);
      int count = 0;
      for (int y = y_begin; y < y_end; ++y) {
        const U64* row = mask.Row(y);
        // Bits [x_begin, x_end) may span several words.
        for (int x = x_begin; x < x_end;) {
          const int w = x >> 6, bit = x & 63;
          const int n = std::min(64 - bit, x_end - x);
          const U64 bits = row[w] >> bit;
          count += std::popcount(n == 64 ? bits : bits & ((U64{1} << n) - 1));
          x += n;
        }
      }
      const int total = (x_end - x_begin) * (y_end - y_begin);
      if (2 * count >= total) out[cx >> 6] |= U64{1} << (cx & 63);
    }
  }
}

BitMask DownsampleMask(const BitMask& mask, int factor) {
  BitMask coarse;
  DownsampleMask(mask, factor, &coarse);
  return coarse;
}

namespace {

// outside: clear pixels of `mask` 4-connected to a clear border pixel. Written into *outside.
void ComputeOutside(const BitMask& mask, BitMask* outside) {
  const int width = mask.width(), height = mask.height(), n = mask.words_per_row();
  outside->Resize(width, height);
  if (mask.empty()) return;
  const U64 last_mask = mask.LastWordMask();
  // open(y)[w] = clear pixels; computed on the fly.
  auto open_word = [&](int y, int w) {
    return ~mask.Row(y)[w] & (w == n - 1 ? last_mask : ~U64{0});
  };
  constexpr int kStackWords = 256;
  U64 stack_open[kStackWords], stack_seeds[kStackWords];
  std::vector<U64> heap_open, heap_seeds;
  U64* open = stack_open;
  U64* seeds = stack_seeds;
  if (n > kStackWords) {
    heap_open.resize(n);
    heap_seeds.resize(n);
    open = heap_open.data();
    seeds = heap_seeds.data();
  }
  const U64 first_bit = 1, last_bit = U64{1} << ((width - 1) & 63);
  // Seeds on the border: rows 0 and height - 1 whole, columns 0 and width - 1.
  for (int y = 0; y < height; ++y) {
    U64* out = outside->Row(y);
    for (int w = 0; w < n; ++w) {
      open[w] = open_word(y, w);
      seeds[w] = (y == 0 || y == height - 1) ? open[w] : 0;
    }
    seeds[0] |= open[0] & first_bit;
    seeds[n - 1] |= open[n - 1] & last_bit;
    FillRuns(open, seeds, out, n);
  }
  // Alternate downward and upward sweeps until nothing changes.
  for (bool changed = true; changed;) {
    changed = false;
    for (int pass = 0; pass < 2; ++pass) {
      const bool down = pass == 0;
      for (int i = 1; i < height; ++i) {
        const int y = down ? i : height - 1 - i;
        const U64* neighbour = outside->Row(down ? y - 1 : y + 1);
        U64* out = outside->Row(y);
        bool grows = false;
        for (int w = 0; w < n; ++w) {
          open[w] = open_word(y, w);
          seeds[w] = out[w] | (neighbour[w] & open[w]);
          grows |= seeds[w] != out[w];
        }
        if (!grows) continue;
        FillRuns(open, seeds, out, n);
        changed = true;
      }
    }
  }
}

}  // namespace

void FillHoles(const BitMask& mask, BitMask* filled) {
  if (filled == &mask) MARKERLESS_THROW(InvalidInputError, "FillHoles: output aliases input");
  ComputeOutside(mask, filled);
  const U64 last_mask = mask.LastWordMask();
  const int n = mask.words_per_row();
  for (int y = 0; y < mask.height(); ++y) {
    U64* row = filled->Row(y);
    for (int w = 0; w < n; ++w) row[w] = ~row[w] & (w == n - 1 ? last_mask : ~U64{0});
  }
}

void ExtractOuterContour(const BitMask& mask, BitMask* contour) {
  if (contour == &mask)
    MARKERLESS_THROW(InvalidInputError, "ExtractOuterContour: output aliases input");
  ComputeOutside(mask, contour);  // contour holds `outside` until rewritten row by row below
  const int height = mask.height(), n = mask.words_per_row();
  if (mask.empty()) return;
  const U64 last_mask = mask.LastWordMask();
  constexpr int kStackWords = 256;
  U64 stack_rows[3 * kStackWords];
  std::vector<U64> heap_rows;
  U64* rows = stack_rows;
  if (n > kStackWords) {
    heap_rows.resize(3 * static_cast<std::size_t>(n));
    rows = heap_rows.data();
  }
  // Filled rows y - 1, y, y + 1 in a ring of three (rows outside the image are empty).
  auto load_filled = [&](int y, U64* out) {
    if (y < 0 || y >= height) {
      std::fill(out, out + n, 0);
      return;
    }
    const U64* outside = contour->Row(y);
    for (int w = 0; w < n; ++w) out[w] = ~outside[w] & (w == n - 1 ? last_mask : ~U64{0});
  };
  U64* previous = rows;
  U64* current = rows + n;
  U64* next = rows + 2 * n;
  std::fill(previous, previous + n, 0);
  load_filled(0, current);
  for (int y = 0; y < height; ++y) {
    load_filled(y + 1, next);  // reads row y + 1 before it is overwritten
    U64* out = contour->Row(y);
    for (int w = 0; w < n; ++w) {
      // Erosion: a filled pixel whose four neighbours are filled (outside the image = empty).
      const U64 interior = current[w] & previous[w] & next[w] & ShiftedFromLeft(current, w) &
                           ShiftedFromRight(current, w, n);
      out[w] = current[w] & ~interior;
    }
    std::swap(previous, current);
    std::swap(current, next);
  }
}

}  // namespace markerless
