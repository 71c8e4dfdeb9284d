#include "markerless/util/error.h"

#include <filesystem>

namespace markerless {

namespace {
std::string FormatParseMessage(const std::string& path, std::size_t line,
                               const std::string& message) {
  if (line == 0) return fmt::format("{}: {}", path, message);
  return fmt::format("{}:{}: {}", path, line, message);
}
}  // namespace

ParseError::ParseError(const std::string& path, std::size_t line, const std::string& message)
    : Error(FormatParseMessage(path, line, message)), path_(path), line_(line) {}

namespace internal {
void ThrowCheckFailure(const char* condition, const char* file, int line,
                       const std::string& message) {
  const std::string where = std::filesystem::path(file).filename().string();
  throw InvalidInputError(
      fmt::format("{} (check '{}' failed at {}:{})", message, condition, where, line));
}
}  // namespace internal

}  // namespace markerless
