// Small string helpers shared by the parsers (ASCII only: file keywords, units, flags).
#pragma once

#include <string>
#include <string_view>

namespace markerless {

// `text` without leading and trailing ASCII whitespace (space, \t, \r, \n, \f, \v).
inline std::string_view TrimWhitespace(std::string_view text) {
  constexpr std::string_view kWhitespace = " \t\r\n\f\v";
  const std::size_t first = text.find_first_not_of(kWhitespace);
  if (first == std::string_view::npos) return {};
  return text.substr(first, text.find_last_not_of(kWhitespace) - first + 1);
}

// `text` with ASCII letters A-Z lowered (other bytes unchanged; locale-independent).
inline std::string ToLowerAscii(std::string_view text) {
  std::string lower(text);
  for (char& c : lower)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return lower;
}

}  // namespace markerless
