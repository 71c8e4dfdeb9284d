#include "markerless/pipeline/option_values.h"

#include <charconv>
#include <cmath>
#include <optional>

#include "markerless/util/error.h"
#include "markerless/util/require.h"
#include "markerless/util/strings.h"

namespace markerless {
namespace {

// A non-negative integer filling all of `text`.
std::optional<int> ParseIndex(std::string_view text) {
  int value = -1;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || error != std::errc() || end != text.data() + text.size() || value < 0)
    return std::nullopt;
  return value;
}

std::optional<double> ParseNumber(std::string_view text) {
  double value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || error != std::errc() || end != text.data() + text.size() ||
      !std::isfinite(value))
    return std::nullopt;
  return value;
}

}  // namespace

FrameRange ParseFrameRange(const std::string& spec, FrameRange available, std::string_view flag) {
  MARKERLESS_REQUIRE(available.Count() >= 1, "{}: there are no frames to choose from", flag);
  const std::string_view text = TrimWhitespace(spec);
  if (text.empty()) return available;
  const std::size_t colon = text.find(':');
  if (colon == std::string_view::npos) {
    const std::optional<int> n = ParseIndex(text);
    MARKERLESS_REQUIRE(n.has_value(),
                     "{} '{}': expected N (the first N frames), A:B (0-based, both ends "
                     "included), A: or :B",
                     flag, spec);
    MARKERLESS_REQUIRE(*n >= 1 && *n <= available.Count(),
                     "{} {}: there are {} frames ({}..{}), so N must be 1..{}", flag, spec,
                     available.Count(), available.first, available.last, available.Count());
    return {available.first, available.first + *n - 1};
  }
  const std::string_view a = TrimWhitespace(text.substr(0, colon));
  const std::string_view b = TrimWhitespace(text.substr(colon + 1));
  const std::optional<int> first = a.empty() ? std::optional<int>(available.first) : ParseIndex(a);
  const std::optional<int> last = b.empty() ? std::optional<int>(available.last) : ParseIndex(b);
  MARKERLESS_REQUIRE(first.has_value() && last.has_value() && !(a.empty() && b.empty()),
                   "{} '{}': expected N (the first N frames), A:B (0-based, both ends included), "
                   "A: or :B",
                   flag, spec);
  MARKERLESS_REQUIRE(available.first <= *first && *first <= *last && *last <= available.last,
                   "{} {}: out of range; the frames are {}..{} (A:B includes both ends) and A <= B",
                   flag, spec, available.first, available.last);
  return {*first, *last};
}

FrameRange ParseFrameRange(const std::string& spec, int frame_count, std::string_view flag) {
  MARKERLESS_REQUIRE(frame_count >= 1, "{} '{}': there are no frames (0 frames)", flag, spec);
  return ParseFrameRange(spec, FrameRange{0, frame_count - 1}, flag);
}

std::pair<int, int> ParseImageSize(const std::string& text, std::string_view flag) {
  const std::size_t x = text.find('x');
  if (x != std::string::npos) {
    const std::optional<double> w = ParseNumber(std::string_view(text).substr(0, x));
    const std::optional<double> h = ParseNumber(std::string_view(text).substr(x + 1));
    if (w && h && *w == std::floor(*w) && *h == std::floor(*h) && *w >= 1 && *h >= 1 &&
        *w <= 16384 && *h <= 16384)
      return {static_cast<int>(*w), static_cast<int>(*h)};
  }
  MARKERLESS_THROW(InvalidInputError,
                   "{} '{}' is not WIDTHxHEIGHT with sizes in 1..16384 (e.g. 640x480)", flag, text);
}

std::array<double, 3> ParseTriple(const std::string& text, const std::string& what) {
  std::array<double, 3> values{};
  std::size_t start = 0;
  for (int k = 0; k < 3; ++k) {
    const std::size_t comma = k < 2 ? text.find(',', start) : text.size();
    const std::optional<double> value =
        comma == std::string::npos ? std::nullopt
                                   : ParseNumber(std::string_view(text).substr(start, comma - start));
    if (!value || (k == 2 && text.find(',', start) != std::string::npos))
      MARKERLESS_THROW(InvalidInputError, "{} '{}' is not three numbers separated by commas", what,
                       text);
    values[k] = *value;
    start = comma + 1;
  }
  return values;
}

Eigen::Vector3d ParseWorldUp(const std::string& text, std::string_view flag) {
  if (text == "y" || text == "Y" || text == "+y") return Eigen::Vector3d::UnitY();
  if (text == "z" || text == "Z" || text == "+z") return Eigen::Vector3d::UnitZ();
  MARKERLESS_THROW(InvalidInputError, "{} '{}' is neither y nor z", flag, text);
}

}  // namespace markerless
