#include "markerless/io/toml_reader.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <set>

#include <fmt/format.h>

#include "markerless/io/text_reader.h"
#include "markerless/util/error.h"

namespace markerless {

std::string_view TomlValue::TypeName() const {
  switch (type) {
    case Type::kString:
      return "string";
    case Type::kInteger:
      return "integer";
    case Type::kFloat:
      return "float";
    case Type::kBool:
      return "boolean";
    case Type::kArray:
      return "array";
  }
  return "?";
}

const TomlValue* TomlTable::Find(std::string_view key) const {
  for (const auto& [name, value] : entries)
    if (name == key) return &value;
  return nullptr;
}

const TomlTable* TomlDocument::Find(std::string_view name) const {
  for (const TomlTable& table : tables)
    if (table.name == name) return &table;
  return nullptr;
}

namespace {

constexpr std::string_view kComment = "#";
constexpr int kMaxArrayDepth = 32;

bool IsBareKeyChar(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-';
}

// Printable form of a character for messages.
std::string Shown(char c) {
  const auto u = static_cast<unsigned char>(c);
  if (u >= 0x20 && u < 0x7f) return fmt::format("'{}'", c);
  return fmt::format("byte 0x{:02x}", u);
}

void AppendUtf8(std::uint32_t code, std::string* out) {
  if (code < 0x80) {
    out->push_back(static_cast<char>(code));
  } else if (code < 0x800) {
    out->push_back(static_cast<char>(0xC0 | (code >> 6)));
    out->push_back(static_cast<char>(0x80 | (code & 0x3F)));
  } else if (code < 0x10000) {
    out->push_back(static_cast<char>(0xE0 | (code >> 12)));
    out->push_back(static_cast<char>(0x80 | ((code >> 6) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | (code & 0x3F)));
  } else {
    out->push_back(static_cast<char>(0xF0 | (code >> 18)));
    out->push_back(static_cast<char>(0x80 | ((code >> 12) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | ((code >> 6) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | (code & 0x3F)));
  }
}

class Parser {
 public:
  Parser(std::string text, const std::string& path) : reader_(std::move(text), path) {}

  TomlDocument Parse() {
    TomlDocument document;
    document.tables.emplace_back();
    std::set<std::string, std::less<>> table_names;
    while (reader_.NextLine(kComment)) {
      line_ = reader_.line();
      position_ = 0;
      SkipSpace();
      if (line_[position_] == '[') {
        TomlTable& table = document.tables.emplace_back();
        table.line = reader_.line_number();
        table.name = ParseTableHeader();
        if (!table_names.insert(table.name).second)
          reader_.Fail(fmt::format("table [{}] is defined twice", table.name));
        continue;
      }
      TomlTable& table = document.tables.back();
      std::string key = ParseKey();
      SkipSpace();
      if (Peek() == '.') reader_.Fail(fmt::format("dotted key '{}.' is not supported", key));
      if (Peek() != '=') {
        reader_.Fail(fmt::format("expected '=' after key '{}', found {}", key,
                                 AtLineEnd() ? "the end of the line" : Shown(Peek())));
      }
      ++position_;
      SkipSpace();
      if (AtLineEnd()) reader_.Fail(fmt::format("key '{}' has no value", key));
      TomlValue value = ParseValue(0);
      ExpectLineEnd("value");
      if (table.Find(key) != nullptr) {
        reader_.Fail(fmt::format("key '{}' appears twice in table [{}]", key, table.name));
      }
      table.entries.emplace_back(std::move(key), std::move(value));
    }
    return document;
  }

 private:
  char Peek() const { return position_ < line_.size() ? line_[position_] : '\0'; }
  void SkipSpace() {
    while (position_ < line_.size() && (line_[position_] == ' ' || line_[position_] == '\t'))
      ++position_;
  }
  bool AtLineEnd() {
    SkipSpace();
    return position_ >= line_.size() || line_[position_] == '#';
  }
  void ExpectLineEnd(std::string_view after) {
    if (!AtLineEnd()) reader_.Fail(fmt::format("unexpected {} after the {}", Shown(Peek()), after));
  }
  // Inside an array: skips blanks, comments and line breaks.
  void SkipSpaceAndNewlines() {
    while (AtLineEnd()) {
      if (!reader_.NextLine(kComment)) reader_.Fail("file ends inside an array (missing ']')");
      line_ = reader_.line();
      position_ = 0;
    }
  }

  std::string ParseTableHeader() {
    ++position_;  // '['
    if (Peek() == '[') reader_.Fail("arrays of tables ([[...]]) are not supported");
    std::string name;
    while (true) {
      SkipSpace();
      name += ParseKey();
      SkipSpace();
      if (Peek() == '.') {
        name += '.';
        ++position_;
        continue;
      }
      if (Peek() != ']') {
        reader_.Fail(fmt::format("expected ']' to close table header, found {}",
                                 position_ < line_.size() ? Shown(Peek()) : "the end of the line"));
      }
      ++position_;
      break;
    }
    ExpectLineEnd("table header");
    return name;
  }

  std::string ParseKey() {
    const char c = Peek();
    if (c == '"' || c == '\'') {
      std::string key = ParseString();
      return key;
    }
    const std::size_t start = position_;
    while (position_ < line_.size() && IsBareKeyChar(line_[position_])) ++position_;
    if (position_ == start) {
      reader_.Fail(fmt::format("expected a key, found {}",
                               position_ < line_.size() ? Shown(Peek()) : "the end of the line"));
    }
    return std::string(line_.substr(start, position_ - start));
  }

  std::string ParseString() {
    const char quote = line_[position_];
    if (line_.substr(position_, 3) == std::string(3, quote))
      reader_.Fail("multi-line strings are not supported");
    ++position_;
    std::string out;
    while (true) {
      if (position_ >= line_.size()) reader_.Fail("unterminated string");
      const char c = line_[position_++];
      if (c == quote) return out;
      if (c != '\\' || quote == '\'') {
        out.push_back(c);
        continue;
      }
      if (position_ >= line_.size()) reader_.Fail("unterminated string");
      const char escape = line_[position_++];
      switch (escape) {
        case '"':
          out.push_back('"');
          break;
        case '\\':
          out.push_back('\\');
          break;
        case 'b':
          out.push_back('\b');
          break;
        case 't':
          out.push_back('\t');
          break;
        case 'n':
          out.push_back('\n');
          break;
        case 'f':
          out.push_back('\f');
          break;
        case 'r':
          out.push_back('\r');
          break;
        case 'u':
        case 'U': {
          const std::size_t digits = escape == 'u' ? 4 : 8;
          if (position_ + digits > line_.size()) reader_.Fail("truncated \\u escape in string");
          std::uint32_t code = 0;
          for (std::size_t i = 0; i < digits; ++i) {
            const char h = line_[position_++];
            int v = -1;
            if (h >= '0' && h <= '9') v = h - '0';
            if (h >= 'a' && h <= 'f') v = h - 'a' + 10;
            if (h >= 'A' && h <= 'F') v = h - 'A' + 10;
            if (v < 0) reader_.Fail(fmt::format("bad hex digit {} in \\u escape", Shown(h)));
            code = code * 16 + static_cast<std::uint32_t>(v);
          }
          if (code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF))
            reader_.Fail(fmt::format("\\u escape U+{:X} is not a Unicode scalar value", code));
          AppendUtf8(code, &out);
          break;
        }
        default:
          reader_.Fail(fmt::format("unknown escape \\{} in string", Shown(escape)));
      }
    }
  }

  TomlValue ParseValue(int depth) {
    TomlValue value;
    value.line = reader_.line_number();
    const char c = Peek();
    if (c == '"' || c == '\'') {
      value.type = TomlValue::Type::kString;
      value.string = ParseString();
      return value;
    }
    if (c == '{') reader_.Fail("inline tables are not supported");
    if (c == '[') {
      if (depth >= kMaxArrayDepth) reader_.Fail("arrays nested too deeply");
      value.type = TomlValue::Type::kArray;
      ++position_;
      while (true) {
        SkipSpaceAndNewlines();
        if (Peek() == ']') {
          ++position_;
          return value;
        }
        value.array.push_back(ParseValue(depth + 1));
        SkipSpaceAndNewlines();
        if (Peek() == ',') {
          ++position_;
        } else if (Peek() != ']') {
          reader_.Fail(fmt::format("expected ',' or ']' in array, found {}", Shown(Peek())));
        }
      }
    }
    // A bare scalar: up to a delimiter.
    const std::size_t start = position_;
    while (position_ < line_.size()) {
      const char d = line_[position_];
      if (d == ',' || d == ']' || d == '#' || d == ' ' || d == '\t') break;
      ++position_;
    }
    const std::string_view token = line_.substr(start, position_ - start);
    if (token.empty()) reader_.Fail(fmt::format("expected a value, found {}", Shown(Peek())));
    if (token == "true" || token == "false") {
      value.type = TomlValue::Type::kBool;
      value.boolean = token == "true";
      return value;
    }
    ParseNumber(token, &value);
    return value;
  }

  void ParseNumber(std::string_view token, TomlValue* value) {
    auto fail = [&]() {
      reader_.Fail(
          fmt::format("'{}' is not a TOML value (number, string, boolean or array)", token));
    };
    std::string digits;
    for (char c : token)
      if (c != '_') digits.push_back(c);
    std::string_view unsigned_part = digits;
    const bool negative = !unsigned_part.empty() && unsigned_part[0] == '-';
    if (!unsigned_part.empty() && (unsigned_part[0] == '+' || unsigned_part[0] == '-'))
      unsigned_part.remove_prefix(1);
    if (unsigned_part == "inf" || unsigned_part == "nan") {
      value->type = TomlValue::Type::kFloat;
      value->number = unsigned_part == "nan" ? std::numeric_limits<double>::quiet_NaN()
                                             : std::numeric_limits<double>::infinity();
      if (negative) value->number = -value->number;
      return;
    }
    if (unsigned_part.empty() ||
        !(std::isdigit(static_cast<unsigned char>(unsigned_part[0])) || unsigned_part[0] == '.'))
      fail();
    int base = 10;
    if (unsigned_part.size() > 2 && unsigned_part[0] == '0') {
      if (unsigned_part[1] == 'x') base = 16;
      if (unsigned_part[1] == 'o') base = 8;
      if (unsigned_part[1] == 'b') base = 2;
    }
    errno = 0;
    char* end = nullptr;
    if (base != 10) {
      if (digits[0] == '+' || digits[0] == '-') fail();  // TOML: no sign on hex/oct/bin
      const std::string body(unsigned_part.substr(2));
      const long long integer = std::strtoll(body.c_str(), &end, base);
      if (body.empty() || end != body.c_str() + body.size() || errno == ERANGE) fail();
      value->type = TomlValue::Type::kInteger;
      value->number = static_cast<double>(integer);
      return;
    }
    const bool is_float = digits.find_first_of(".eE") != std::string::npos;
    if (!is_float && digits.find_first_not_of("+-0123456789") != std::string::npos) fail();
    const double number = std::strtod(digits.c_str(), &end);
    if (end != digits.c_str() + digits.size()) fail();
    if (errno == ERANGE && std::abs(number) > 1.0)
      reader_.Fail(fmt::format("number '{}' is out of range", token));
    value->type = is_float ? TomlValue::Type::kFloat : TomlValue::Type::kInteger;
    value->number = number;
  }

  TextReader reader_;
  std::string_view line_;
  std::size_t position_ = 0;
};

}  // namespace

TomlDocument ParseToml(std::string text, const std::string& path) {
  return Parser(std::move(text), path).Parse();
}

std::string TomlQuote(std::string_view text) {
  std::string out = "\"";
  for (char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out.push_back('\\');
      out.push_back(c);
    } else if (u < 0x20 || u == 0x7f) {
      out += fmt::format("\\u{:04X}", u);
    } else {
      out.push_back(c);
    }
  }
  out.push_back('"');
  return out;
}

std::string TomlFloat(double value) {
  std::string text = fmt::format("{}", value);
  if (text.find_first_of(".eEn") == std::string::npos) text += ".0";  // 'n': inf, nan
  return text;
}

}  // namespace markerless
