#include "markerless/io/toml_reader.h"

#include <algorithm>
#include <cstdint>
#include <string_view>
#include <utility>

#include <fmt/format.h>

// toml++ is used header-only (its parser compiled into this file alone), so the fuzzing and
// sanitizer builds instrument it with the rest; only this file includes it.
#define TOML_HEADER_ONLY 1
#define TOML_ENABLE_FORMATTERS 0
#include <toml++/toml.h>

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

// Arrays nested deeper than this are refused (no calibration needs more than 2 levels; the
// bound keeps the conversion's recursion shallow whatever toml++ accepts).
constexpr int kMaxArrayDepth = 32;

std::size_t LineOf(const toml::node& node) { return node.source().begin.line; }

// toml++ keeps a table's keys sorted; the reader's callers want file order (a rig's cameras in
// the order the file lists them), so nodes are ordered by where they start in the file.
bool StartsBefore(const toml::node& a, const toml::node& b) {
  const toml::source_position pa = a.source().begin, pb = b.source().begin;
  return pa.line != pb.line ? pa.line < pb.line : pa.column < pb.column;
}

// Appends the UTF-8 sequence at text[*i] (a byte >= 0x80) as a TOML escape \uXXXX or \UXXXXXXXX
// and moves *i to its last byte; ParseError for text that is not UTF-8.
void AppendEscapedCodePoint(std::string_view text, std::size_t* i, std::size_t line,
                            const std::string& path, std::string* out) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char lead = byte(*i);
  const int length = lead >= 0xf0 && lead <= 0xf4 ? 4 : lead >= 0xe0 ? 3 : lead >= 0xc2 ? 2 : 0;
  const auto fail = [&] {
    throw ParseError(path, line, fmt::format("not UTF-8 text (byte 0x{:02x})", lead));
  };
  if (length == 0 || (length == 3 && lead > 0xef) || *i + length > text.size()) fail();
  std::uint32_t code = lead & (0x7f >> length);
  for (int k = 1; k < length; ++k) {
    if ((byte(*i + k) & 0xc0) != 0x80) fail();
    code = (code << 6) | (byte(*i + k) & 0x3f);
  }
  const std::uint32_t smallest[] = {0, 0, 0x80, 0x800, 0x10000};
  if (code < smallest[length] || code > 0x10ffff || (code >= 0xd800 && code <= 0xdfff)) fail();
  *out += code <= 0xffff ? fmt::format("\\u{:04X}", code) : fmt::format("\\U{:08X}", code);
  *i += length - 1;
}

// toml++ 3.3.0 (Debian 12) reaches __builtin_unreachable — undefined behaviour — when it tests
// some non-ASCII characters for whitespace: its is_non_ascii_horizontal_whitespace misses
// U+00A1..U+0499, U+2C6E..U+3067 and U+FCF6..U+FEFE. Fuzzing (scripts/fuzz.sh calibration_toml)
// reached that test right after a value (72.\u041a), after a backslash in a string, after a
// line-ending backslash and in its scan past a bad token ([ 96"""[c'''\uFEFE). So toml++ is
// given ASCII text only, with the same meaning:
//  - outside strings and comments TOML allows only ASCII: other bytes are refused, naming the line;
//  - in comments they are dropped;
//  - in strings every non-ASCII character becomes its escape \uXXXX (\UXXXXXXXX), and literal
//    strings ('...', '''...''') become basic ones ("...", """...""", with \\ and \" escaped), so
//    that escapes mean what they say; a backslash before a non-ASCII character, never a TOML
//    escape, is refused.
// Lines are kept (only characters within a line change), so toml++'s line numbers stay right.
// The scan follows TOML's four string forms and '#' comments; a string that a newline ends early
// (an error for toml++ too) ends here as well. A quote starts a string only where a key or value
// can start (at the start of a line or after '=', '[', '{', ',' or '.', blanks between);
// elsewhere it is part of a bare token, as toml++ reads it (x = [[+++'''+++ is one bad token).
std::string AsciiForToml(std::string_view text, const std::string& path) {
  enum class State { kOutside, kComment, kBasic, kLiteral, kMultiBasic, kMultiLiteral };
  State state = State::kOutside;
  std::size_t line = 1;
  char previous = '\n';  // the last character outside strings that is not a blank
  std::size_t string_line = 0;  // where the string being scanned started
  std::string out;
  out.reserve(text.size() + text.size() / 8);
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    const bool non_ascii = static_cast<unsigned char>(c) >= 0x80;
    const auto starts = [&](std::string_view token) { return text.substr(i, token.size()) == token; };
    if (c == '\n') {
      ++line;
      if (state != State::kMultiBasic && state != State::kMultiLiteral) state = State::kOutside;
      previous = '\n';
      out.push_back(c);
      continue;
    }
    switch (state) {
      case State::kOutside: {
        if (non_ascii) {
          throw ParseError(path, line,
                           fmt::format("non-ASCII byte 0x{:02x} outside a string or comment (TOML "
                                       "allows non-ASCII text only in \"strings\" and comments)",
                                       static_cast<unsigned char>(c)));
        }
        if (c == ' ' || c == '\t' || c == '\r') {
          out.push_back(c);
          break;
        }
        const bool string_may_start =
            std::string_view("\n=[{,.").find(previous) != std::string_view::npos;
        previous = c;
        if (c == '#') {
          state = State::kComment;
          out.push_back(c);
        } else if (!string_may_start) {
          out.push_back(c);  // a quote here is part of a bare token
        } else if (starts("\"\"\"")) {
          string_line = line;
          state = State::kMultiBasic;
          out += "\"\"\"";
          i += 2;
        } else if (starts("'''")) {
          string_line = line;
          state = State::kMultiLiteral;
          out += "\"\"\"";
          i += 2;
        } else if (c == '"') {
          string_line = line;
          state = State::kBasic;
          out.push_back('"');
        } else if (c == '\'') {
          string_line = line;
          state = State::kLiteral;
          out.push_back('"');
        } else {
          out.push_back(c);
        }
        break;
      }
      case State::kComment:
        if (!non_ascii) out.push_back(c);
        break;
      case State::kBasic:
      case State::kMultiBasic:
        if (c == '\\') {
          if (i + 1 < text.size() && static_cast<unsigned char>(text[i + 1]) >= 0x80)
            throw ParseError(path, line,
                             "a backslash before non-ASCII text (not a TOML escape: \\n, \\t, "
                             "\\\", \\\\, \\uXXXX, ...)");
          out.push_back(c);
          if (i + 1 < text.size() && text[i + 1] != '\n') out.push_back(text[++i]);
        } else if (non_ascii) {
          AppendEscapedCodePoint(text, &i, line, path, &out);
        } else if (state == State::kBasic && c == '"') {
          state = State::kOutside;
          out.push_back(c);
        } else if (state == State::kMultiBasic && starts("\"\"\"")) {
          state = State::kOutside;
          out += "\"\"\"";
          i += 2;
        } else {
          out.push_back(c);
        }
        break;
      case State::kLiteral:
      case State::kMultiLiteral: {
        std::size_t quotes = 0;  // the run of quotes that closes a multi-line literal string
        if (state == State::kMultiLiteral && starts("'''"))
          while (i + quotes < text.size() && text[i + quotes] == '\'') ++quotes;
        if (state == State::kLiteral && c == '\'') {
          state = State::kOutside;
          out.push_back('"');
        } else if (quotes > 0) {
          // Up to two quotes before the closing three are content (TOML 1.0).
          if (quotes > 5)
            throw ParseError(path, line, "more than five quotes in a row in a '''string'''");
          out.append(quotes - 3, '\'');
          out += "\"\"\"";
          state = State::kOutside;
          i += quotes - 1;
        } else if (non_ascii) {
          AppendEscapedCodePoint(text, &i, line, path, &out);
        } else if (c == '\\' || c == '"') {
          out.push_back('\\');
          out.push_back(c);
        } else {
          out.push_back(c);
        }
        break;
      }
    }
  }
  // An unterminated string is an error for toml++ too, but where it reads on from depends on its
  // recovery, not on this scan, so it is refused here.
  if (state != State::kOutside && state != State::kComment)
    throw ParseError(path, string_line, "a string opened here is never closed");
  return out;
}

class Converter {
 public:
  explicit Converter(const std::string& path) : path_(path) {}

  TomlDocument Convert(const toml::table& root) {
    TomlDocument document;
    document.tables.emplace_back();
    AddTable(root, "", &document);
    // The root table stays first; the others in file order (stable for equal positions).
    std::stable_sort(document.tables.begin() + 1, document.tables.end(),
                     [](const TomlTable& a, const TomlTable& b) { return a.line < b.line; });
    return document;
  }

 private:
  // Appends `table`'s plain values to `document`'s table `name` (tables[0] for the root) and
  // its sub-tables as tables "name.key". A table that holds only sub-tables (the implicit `a`
  // of `[a.b]`) is not listed itself.
  void AddTable(const toml::table& table, const std::string& name, TomlDocument* document) {
    std::vector<std::pair<std::string, const toml::node*>> values, tables;
    for (const auto& [key, node] : table) {
      const std::string key_text(key.str());
      if (node.is_table()) {
        tables.emplace_back(key_text, &node);
      } else {
        values.emplace_back(key_text, &node);
      }
    }
    auto by_position = [](const auto& a, const auto& b) { return StartsBefore(*a.second, *b.second); };
    std::sort(values.begin(), values.end(), by_position);
    std::sort(tables.begin(), tables.end(), by_position);
    if (!name.empty() && (!values.empty() || tables.empty())) {
      TomlTable& out = document->tables.emplace_back();
      out.name = name;
      out.line = LineOf(table);
      for (const auto& [key, node] : values) out.entries.emplace_back(key, Value(*node, 0));
    } else if (name.empty()) {
      for (const auto& [key, node] : values)
        document->tables[0].entries.emplace_back(key, Value(*node, 0));
    }
    for (const auto& [key, node] : tables)
      AddTable(*node->as_table(), name.empty() ? key : name + "." + key, document);
  }

  TomlValue Value(const toml::node& node, int depth) const {
    TomlValue value;
    value.line = LineOf(node);
    if (const auto* string = node.as_string()) {
      value.type = TomlValue::Type::kString;
      value.string = string->get();
    } else if (const auto* integer = node.as_integer()) {
      value.type = TomlValue::Type::kInteger;
      value.number = static_cast<double>(integer->get());
    } else if (const auto* floating = node.as_floating_point()) {
      value.type = TomlValue::Type::kFloat;
      value.number = floating->get();
    } else if (const auto* boolean = node.as_boolean()) {
      value.type = TomlValue::Type::kBool;
      value.boolean = boolean->get();
    } else if (const auto* array = node.as_array()) {
      if (depth >= kMaxArrayDepth)
        throw ParseError(path_, value.line, "arrays nested too deeply");
      value.type = TomlValue::Type::kArray;
      for (const toml::node& element : *array) {
        if (element.is_table()) {
          throw ParseError(path_, LineOf(element),
                           "arrays of tables are not used in calibration files");
        }
        value.array.push_back(Value(element, depth + 1));
      }
    } else {
      throw ParseError(path_, value.line,
                       "dates and times are not used in calibration files (expected a string, "
                       "number, boolean or array)");
    }
    return value;
  }

  const std::string& path_;
};

}  // namespace

TomlDocument ParseToml(std::string text, const std::string& path) {
  const std::string ascii = AsciiForToml(text, path);
  toml::table root;
  try {
    root = toml::parse(ascii, path);
  } catch (const toml::parse_error& error) {
    throw ParseError(path, error.source().begin.line, std::string(error.description()));
  }
  return Converter(path).Convert(root);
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
