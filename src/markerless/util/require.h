// MARKERLESS_REQUIRE(condition, "format {}", args...): validation of a person's input (a flag
// value, a file they named). When condition is false it throws InvalidInputError with the message
// alone — no condition text, no source location (MARKERLESS_CHECK, util/error.h, adds both, which
// suits programming errors but not what a user typed). The message says what was wrong and what
// is accepted.
#pragma once

#include <fmt/format.h>

#include "markerless/util/error.h"

#define MARKERLESS_REQUIRE(condition, ...)                                          \
  do {                                                                              \
    if (!(condition)) throw ::markerless::InvalidInputError(::fmt::format(__VA_ARGS__)); \
  } while (false)
