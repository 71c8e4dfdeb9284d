#include "markerless/io/text_reader.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>

#include <fmt/format.h>

#include "markerless/util/error.h"

namespace markerless {

TextReader::TextReader(std::string text, std::string path)
    : text_(std::move(text)), path_(std::move(path)) {}

bool TextReader::NextLine(std::string_view comment_chars) {
  previous_position_ = position_;
  previous_line_number_ = line_number_;
  while (position_ < text_.size()) {
    std::size_t end = text_.find('\n', position_);
    if (end == std::string::npos) end = text_.size();
    line_start_ = position_;
    std::string_view line(text_.data() + position_, end - position_);
    position_ = end + 1;
    ++line_number_;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::size_t first = line.find_first_not_of(" \t\f\v");
    if (first == std::string_view::npos) continue;
    if (comment_chars.find(line[first]) != std::string_view::npos) continue;
    line_ = line;
    tokens_.clear();
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
      std::size_t j = i;
      while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
      if (j > i) tokens_.emplace_back(line.substr(i, j - i));
      i = j;
    }
    return true;
  }
  line_ = {};
  tokens_.clear();
  return false;
}

void TextReader::UnreadLine() {
  position_ = previous_position_;
  line_number_ = previous_line_number_;
}

const std::string& TextReader::token(std::size_t i) const {
  if (i >= tokens_.size())
    Fail(fmt::format("expected at least {} values on this line, found {}", i + 1, tokens_.size()));
  return tokens_[i];
}

void TextReader::Fail(const std::string& message) const {
  throw ParseError(path_, line_number_, message);
}

double TextReader::ParseNumber(std::string_view text, std::string_view what) const {
  const std::string copy(text);
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(copy.c_str(), &end);
  if (copy.empty() || end != copy.c_str() + copy.size() || errno == ERANGE)
    Fail(fmt::format("{}: '{}' is not a number", what, copy));
  if (!std::isfinite(value)) Fail(fmt::format("{}: '{}' is not a finite number", what, copy));
  return value;
}

double TextReader::Number(std::size_t i) const {
  return ParseNumber(token(i), fmt::format("value {}", i + 1));
}

int TextReader::Integer(std::size_t i) const {
  const std::string& text = token(i);
  int value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size())
    Fail(fmt::format("value {}: '{}' is not an integer", i + 1, text));
  return value;
}

void TextReader::ExpectTokens(std::size_t n, std::string_view what) const {
  if (tokens_.size() < n)
    Fail(fmt::format("{}: expected {} values, found {}", what, n, tokens_.size()));
}

std::string_view TrimBlanks(std::string_view text) {
  const std::size_t first = text.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const std::size_t last = text.find_last_not_of(" \t\r");
  return text.substr(first, last - first + 1);
}

std::vector<std::string_view> SplitCsvLine(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(TrimBlanks(line.substr(start, comma == std::string_view::npos ? comma : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

}  // namespace markerless
