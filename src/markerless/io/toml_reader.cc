#include "markerless/io/toml_reader.h"

#include <algorithm>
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

// The text after a backslash in a basic string (text[i] == '\\', on line `line`). toml++ 3.3.0
// passes it to the same incomplete whitespace test (fuzzing: `"""` and a backslash before U+FEFC),
// so non-ASCII text is refused there: right after the backslash (never a TOML escape) and, in
// multi-line strings, as the first character after a line-ending backslash and the blanks and line
// breaks it trims (valid TOML, which toml++ would misread).
void RefuseEscapedNonAscii(std::string_view text, std::size_t i, std::size_t line, bool multi_line,
                           const std::string& path) {
  const auto non_ascii = [&](std::size_t k) {
    return k < text.size() && static_cast<unsigned char>(text[k]) >= 0x80;
  };
  if (non_ascii(i + 1))
    throw ParseError(path, line,
                     "a backslash before non-ASCII text (not a TOML escape: \\n, \\t, \\\", "
                     "\\\\, \\uXXXX, ...)");
  if (!multi_line) return;
  std::size_t k = i + 1;
  std::size_t k_line = line;
  bool line_break = false;
  while (k < text.size() && std::string_view(" \t\r\n").find(text[k]) != std::string_view::npos) {
    if (text[k] == '\n') {
      ++k_line;
      line_break = true;
    }
    ++k;
  }
  if (k > i + 1 && non_ascii(k))
    throw ParseError(path, k_line,
                     line_break ? "non-ASCII text right after a line-ending backslash: the TOML "
                                  "reader (toml++ 3.3) misreads it; join the lines or start the "
                                  "line with an ASCII character"
                                : "a line-ending backslash must end its line");
}

// TOML 1.0 allows non-ASCII text only inside strings and comments (whitespace is space and tab,
// bare keys are ASCII). toml++ 3.3.0 (Debian 12) reaches __builtin_unreachable — undefined
// behaviour — for some non-ASCII characters right after a value (e.g. "72.\u041a": its
// is_non_ascii_horizontal_whitespace misses most of U+00A1..U+049F), found by fuzzing
// (scripts/fuzz.sh calibration_toml). So such text is refused here, naming the line, before
// toml++ sees it. The scan follows TOML's four string forms and '#' comments; a string that a
// newline ends early (an error for toml++ too) ends here as well. A quote starts a string only
// where a key or value can start (at the start of a line or after '=', '[', '{', ',' or '.',
// blanks between); elsewhere it is part of a bare token, as toml++ reads it (fuzzing found
// "x = [[+++'''+++\u0194": toml++ reads +++'''+++ as one bad token and reaches the check on
// the next character).
void RefuseNonAsciiOutsideStrings(std::string_view text, const std::string& path) {
  enum class State { kOutside, kComment, kBasic, kLiteral, kMultiBasic, kMultiLiteral };
  State state = State::kOutside;
  std::size_t line = 1;
  char previous = '\n';  // the last character outside strings that is not a blank
  std::size_t string_line = 0;  // where the string being scanned started
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    const auto starts = [&](std::string_view token) { return text.substr(i, token.size()) == token; };
    if (c == '\n') {
      ++line;
      if (state != State::kMultiBasic && state != State::kMultiLiteral) state = State::kOutside;
      previous = '\n';
      continue;
    }
    switch (state) {
      case State::kOutside: {
        if (static_cast<unsigned char>(c) >= 0x80) {
          throw ParseError(path, line,
                           fmt::format("non-ASCII byte 0x{:02x} outside a string or comment (TOML "
                                       "allows non-ASCII text only in \"strings\" and comments)",
                                       static_cast<unsigned char>(c)));
        }
        if (c == ' ' || c == '\t' || c == '\r') break;
        const bool string_may_start =
            std::string_view("\n=[{,.").find(previous) != std::string_view::npos;
        previous = c;
        if (c == '#') {
          state = State::kComment;
        } else if (!string_may_start) {
          // a quote here is part of a bare token
        } else if (starts("\"\"\"")) {
          string_line = line;
          state = State::kMultiBasic;
          i += 2;
        } else if (starts("'''")) {
          string_line = line;
          state = State::kMultiLiteral;
          i += 2;
        } else if (c == '"') {
          string_line = line;
          state = State::kBasic;
        } else if (c == '\'') {
          string_line = line;
          state = State::kLiteral;
        }
        break;
      }
      case State::kComment:
        break;
      case State::kBasic:
        if (c == '\\') {
          RefuseEscapedNonAscii(text, i, line, /*multi_line=*/false, path);
          if (i + 1 < text.size() && text[i + 1] != '\n') ++i;  // the escaped character
        } else if (c == '"') {
          state = State::kOutside;
        }
        break;
      case State::kLiteral:
        if (c == '\'') state = State::kOutside;
        break;
      case State::kMultiBasic:
        if (c == '\\') {
          RefuseEscapedNonAscii(text, i, line, /*multi_line=*/true, path);
          if (i + 1 < text.size() && text[i + 1] != '\n') ++i;
        } else if (starts("\"\"\"")) {
          state = State::kOutside;
          i += 2;
        }
        break;
      case State::kMultiLiteral:
        if (starts("'''")) {
          state = State::kOutside;
          i += 2;
        }
        break;
    }
  }
  // An unterminated string is an error for toml++ too, but where it reads on from depends on its
  // recovery, not on this scan (fuzzing: an unclosed """ followed by non-ASCII after a value
  // reached the same undefined behaviour), so it is refused here.
  if (state != State::kOutside && state != State::kComment)
    throw ParseError(path, string_line, "a string opened here is never closed");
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
  RefuseNonAsciiOutsideStrings(text, path);
  toml::table root;
  try {
    root = toml::parse(text, path);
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
