// TOML reader for calibration files (Pose2Sim / anipose), on toml++ (TOML 1.0): the document
// as a flat list of tables with their values and 1-based lines, in file order. A nested table
// ([a.b], a dotted key a.b = .., an inline table a = {b = ..}) is listed as the table "a.b"; a
// table holding only sub-tables is not listed itself. Strings, integers, floats (inf / nan too,
// which callers reject where they need finite values), booleans and arrays are kept; arrays of
// tables and dates are refused (ParseError naming the line): calibration files use neither.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace markerless {

struct TomlValue {
  enum class Type { kString, kInteger, kFloat, kBool, kArray };
  Type type = Type::kInteger;
  std::string string;            // kString
  double number = 0.0;           // kInteger (exactly representable) or kFloat
  bool boolean = false;          // kBool
  std::vector<TomlValue> array;  // kArray
  std::size_t line = 0;          // 1-based line where the value starts

  bool IsNumber() const { return type == Type::kInteger || type == Type::kFloat; }
  std::string_view TypeName() const;  // "string", "integer", "float", "boolean", "array"
};

struct TomlTable {
  std::string name;  // "" for the keys before the first [table]
  std::size_t line = 0;
  std::vector<std::pair<std::string, TomlValue>> entries;  // in file order

  const TomlValue* Find(std::string_view key) const;  // nullptr when absent
};

struct TomlDocument {
  std::vector<TomlTable> tables;  // tables[0] is the root table (name ""), then file order

  const TomlTable* Find(std::string_view name) const;
};

// Throws ParseError "path:line: message" for malformed or unsupported input, duplicate keys in
// a table and duplicate table names. `path` is only used in messages.
TomlDocument ParseToml(std::string text, const std::string& path);

// Writes a TOML string literal (basic string with escapes) for `text`.
std::string TomlQuote(std::string_view text);
// Writes a float so that ParseToml reads back exactly the same double (shortest round-trip
// form, always with a '.' or exponent so TOML reads it as a float).
std::string TomlFloat(double value);

}  // namespace markerless
