#include "markerless/io/json_reader.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

#include "markerless/util/error.h"

namespace markerless {

using Json = nlohmann::json;

namespace {

// 1-based line of byte `offset` in text.
std::size_t LineOfOffset(std::string_view text, std::size_t offset) {
  offset = std::min(offset, text.size());
  return 1 + static_cast<std::size_t>(std::count(text.begin(), text.begin() + offset, '\n'));
}

// Position of the object key `key` directly inside the value that starts at or after `start`
// (the first '{' found there), skipping strings and nested values; npos when absent.
std::size_t FindDirectKey(std::string_view text, std::string_view key, std::size_t start) {
  int depth = 0;
  for (std::size_t i = start; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '"') {
      const std::size_t begin = i++;
      while (i < text.size() && text[i] != '"') i += text[i] == '\\' ? 2 : 1;
      if (i >= text.size()) return std::string_view::npos;
      if (depth == 1 && text.substr(begin + 1, i - begin - 1) == key) {
        const std::size_t colon = text.find_first_not_of(" \t\r\n", i + 1);
        if (colon != std::string_view::npos && text[colon] == ':') return begin;
      }
    } else if (c == '{' || c == '[') {
      ++depth;
    } else if (c == '}' || c == ']') {
      if (--depth <= 0) return std::string_view::npos;  // left the object
    }
  }
  return std::string_view::npos;
}

}  // namespace

JsonReader::JsonReader(const std::filesystem::path& path, std::string text)
    : path_(path.string()), text_(std::move(text)) {}

Json JsonReader::Parse() const {
  try {
    return Json::parse(text_);
  } catch (const Json::parse_error& error) {
    throw ParseError(path_, LineOfOffset(text_, error.byte == 0 ? 0 : error.byte - 1),
                     fmt::format("malformed JSON: {}", error.what()));
  } catch (const Json::exception& error) {  // e.g. a number that overflows a double
    throw ParseError(path_, 0, fmt::format("malformed JSON: {}", error.what()));
  }
}

std::size_t JsonReader::KeyLine(std::string_view dotted_key) const {
  const std::string_view text = text_;
  std::size_t position = std::string_view::npos;  // of the deepest key found so far
  std::size_t search_from = 0;
  while (true) {
    const std::size_t dot = dotted_key.find('.');
    std::string_view part = dotted_key.substr(0, dot);
    part = part.substr(0, part.find('['));  // "cameras[2]": the line of "cameras"
    const std::size_t found = FindDirectKey(text, part, search_from);
    if (found == std::string_view::npos) break;
    position = found;
    if (dot == std::string_view::npos) break;
    dotted_key.remove_prefix(dot + 1);
    // The key's value; a child key is only looked for when that value is an object.
    const std::size_t colon = text.find(':', found + part.size() + 2);
    const std::size_t value = text.find_first_not_of(" \t\r\n", colon + 1);
    if (value == std::string_view::npos || text[value] != '{') break;
    search_from = value;
  }
  return position == std::string_view::npos ? 0 : LineOfOffset(text, position);
}

void JsonReader::Fail(const std::string& key, const std::string& message) const {
  throw ParseError(path_, KeyLine(key), fmt::format("key '{}': {}", key, message));
}

void JsonReader::CheckKeys(const Json& object, const std::string& prefix,
                           std::initializer_list<std::string_view> allowed) const {
  for (const auto& [key, value] : object.items()) {
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end())
      Fail(prefix + key, fmt::format("unknown key (known: {})", fmt::join(allowed, ", ")));
  }
}

const Json& JsonReader::Required(const Json& object, const std::string& prefix,
                                 const std::string& key) const {
  const auto it = object.find(key);
  if (it == object.end()) Fail(prefix + key, "is missing");
  return *it;
}

const Json& JsonReader::Object(const Json& value, const std::string& key) const {
  if (!value.is_object()) Fail(key, fmt::format("expected an object, got {}", Describe(value)));
  return value;
}

const Json& JsonReader::Array(const Json& value, const std::string& key) const {
  if (!value.is_array()) Fail(key, fmt::format("expected an array, got {}", Describe(value)));
  return value;
}

std::string JsonReader::String(const Json& value, const std::string& key) const {
  if (!value.is_string()) Fail(key, fmt::format("expected a string, got {}", Describe(value)));
  return value.get<std::string>();
}

bool JsonReader::Bool(const Json& value, const std::string& key) const {
  if (!value.is_boolean())
    Fail(key, fmt::format("expected true or false, got {}", Describe(value)));
  return value.get<bool>();
}

double JsonReader::Number(const Json& value, const std::string& key) const {
  if (!value.is_number()) Fail(key, fmt::format("expected a number, got {}", Describe(value)));
  const double number = value.get<double>();
  if (!std::isfinite(number)) Fail(key, fmt::format("{} is not finite", number));
  return number;
}

int JsonReader::Integer(const Json& value, const std::string& key) const {
  if (!value.is_number_integer())
    Fail(key, fmt::format("expected an integer, got {}", Describe(value)));
  if (value.is_number_unsigned() ? value.get<std::uint64_t>() > std::numeric_limits<int>::max()
                                 : (value.get<std::int64_t>() > std::numeric_limits<int>::max() ||
                                    value.get<std::int64_t>() < std::numeric_limits<int>::min()))
    Fail(key, fmt::format("{} is out of range", value.dump()));
  return value.get<int>();
}

Eigen::Vector3d JsonReader::Vector3(const Json& value, const std::string& key) const {
  if (!value.is_array() || value.size() != 3)
    Fail(key, fmt::format("expected [x, y, z], got {}", Describe(value)));
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v[i] = Number(value[i], fmt::format("{}[{}]", key, i));
  return v;
}

std::string JsonReader::Describe(const Json& value) {
  std::string text = value.dump();
  if (text.size() > 40) text = text.substr(0, 37) + "...";
  return fmt::format("{} {}", value.type_name(), text);
}

}  // namespace markerless
