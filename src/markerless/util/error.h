// Errors and check macros.
//
// Library code reports bad input by throwing one of the typed exceptions below; it never aborts.
// `main` catches markerless::Error, prints its message on one line and exits non-zero.
//   InvalidInputError  a bad argument or value (NaN, out of range, inconsistent sizes)
//   IoError            a file that cannot be opened, read or written
//   ParseError         a malformed file; the message starts with "path:line: "
// Hot-loop invariants use assert() only.
#pragma once

#include <fmt/format.h>

#include <cstddef>
#include <stdexcept>
#include <string>

namespace markerless {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

class InvalidInputError : public Error {
 public:
  using Error::Error;
};

class IoError : public Error {
 public:
  using Error::Error;
};

class ParseError : public Error {
 public:
  // line is 1-based; 0 means "no particular line" and is left out of the message.
  ParseError(const std::string& path, std::size_t line, const std::string& message);
  const std::string& path() const { return path_; }
  std::size_t line() const { return line_; }

 private:
  std::string path_;
  std::size_t line_;
};

namespace internal {
[[noreturn]] void ThrowCheckFailure(const char* condition, const char* file, int line,
                                    const std::string& message);
}  // namespace internal

}  // namespace markerless

// MARKERLESS_CHECK(condition, "format {}", args...): throws InvalidInputError naming the
// condition, the message and the source location when condition is false.
#define MARKERLESS_CHECK(condition, ...)                                                     \
  do {                                                                                       \
    if (!(condition)) {                                                                      \
      ::markerless::internal::ThrowCheckFailure(#condition, __FILE__, __LINE__,              \
                                                ::fmt::format(__VA_ARGS__));                 \
    }                                                                                        \
  } while (false)

// MARKERLESS_THROW(ErrorType, "format {}", args...): throws ErrorType with a formatted message.
#define MARKERLESS_THROW(ErrorType, ...) throw ErrorType(::fmt::format(__VA_ARGS__))
