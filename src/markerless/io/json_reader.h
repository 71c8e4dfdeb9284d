// Reading a JSON file with errors that name the file, the key and its line.
//
// Error convention: every failure is a ParseError "path:line: key 'K': message", where K is the
// dotted key path of the offending value ("frames.kind", "cameras[2]", "provenance.seed", or
// "(top level)" for the root) and line is the 1-based line where that key is written in the
// file; when the key itself is not in the file (a missing key), the line of its deepest enclosing
// key that is, and 0 (no line in the message) when none is. Malformed JSON gives
// "path:line: malformed JSON: <nlohmann's message>".
//
// Users include <nlohmann/json.hpp> themselves (and link nlohmann_json); this header only needs
// the forward declarations.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include <cstddef>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <string_view>

namespace markerless {

class JsonReader {
 public:
  // `path` is only used in messages; `text` is the file's content.
  JsonReader(const std::filesystem::path& path, std::string text);

  // The parsed document; ParseError on malformed JSON.
  nlohmann::json Parse() const;

  // Throws ParseError(path, KeyLine(key), "key 'key': message").
  [[noreturn]] void Fail(const std::string& key, const std::string& message) const;

  // Line where the dotted key is written (see the file comment); 0 when nothing is found.
  std::size_t KeyLine(std::string_view dotted_key) const;

  // Fails on any key of `object` not in `allowed` (named prefix + key, e.g. prefix "frames.").
  void CheckKeys(const nlohmann::json& object, const std::string& prefix,
                 std::initializer_list<std::string_view> allowed) const;
  // object[key]; fails "is missing" (named prefix + key) when absent. `object` must be an object.
  const nlohmann::json& Required(const nlohmann::json& object, const std::string& prefix,
                                 const std::string& key) const;

  // Typed values; each fails "expected ..., got <type> <value>" naming `key`.
  const nlohmann::json& Object(const nlohmann::json& value, const std::string& key) const;
  const nlohmann::json& Array(const nlohmann::json& value, const std::string& key) const;
  std::string String(const nlohmann::json& value, const std::string& key) const;
  bool Bool(const nlohmann::json& value, const std::string& key) const;
  double Number(const nlohmann::json& value, const std::string& key) const;  // finite
  int Integer(const nlohmann::json& value, const std::string& key) const;    // fits in int
  Eigen::Vector3d Vector3(const nlohmann::json& value, const std::string& key) const;  // [x,y,z]

  // "<type> <value>" with the value cut to 40 characters, for messages.
  static std::string Describe(const nlohmann::json& value);

  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::string text_;
};

}  // namespace markerless
