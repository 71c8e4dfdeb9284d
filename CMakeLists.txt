cmake_minimum_required(VERSION 3.25)
project(Markerless VERSION 0.1.0 LANGUAGES CXX)

# Markerless: markerless multi-view human motion capture.
# Modules live under src/markerless/<module>/, one static library each; see docs/MODULES.md.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MARKERLESS_BUILD_TESTS "Build the unit tests" ON)
option(MARKERLESS_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(MARKERLESS_FUZZ "Build the libFuzzer programs (clang; scripts/fuzz.sh)" OFF)
# Unity builds of the libraries (not of tests or benchmarks): each library's sources compiled in
# batches of 8 combined translation units (CMake's UNITY_BUILD). A cold build of the tool takes
# about a third of the CPU time (scripts/demo.sh uses it; .ci/run's AddressSanitizer pass builds
# and tests it); incremental builds recompile a whole batch, so it is off by default.
option(MARKERLESS_UNITY_BUILD "Compile the libraries as unity builds" OFF)
set(MARKERLESS_SANITIZE "" CACHE STRING "Sanitizers: empty, 'address' (ASan+UBSan) or 'thread' (TSan)")

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

add_compile_options(-Wall -Wextra -Wno-sign-compare)
# The sanitizer options (also given to consumers of the installed package: MarkerlessConfig.cmake
# adds the link options, the install test compiles its consumer with both).
set(MARKERLESS_SANITIZE_COMPILE_OPTIONS)
set(MARKERLESS_SANITIZE_LINK_OPTIONS)
if(MARKERLESS_SANITIZE STREQUAL "address")
  set(MARKERLESS_SANITIZE_COMPILE_OPTIONS -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  set(MARKERLESS_SANITIZE_LINK_OPTIONS -fsanitize=address,undefined)
elseif(MARKERLESS_SANITIZE STREQUAL "thread")
  set(MARKERLESS_SANITIZE_COMPILE_OPTIONS -fsanitize=thread -fno-omit-frame-pointer)
  set(MARKERLESS_SANITIZE_LINK_OPTIONS -fsanitize=thread)
elseif(NOT MARKERLESS_SANITIZE STREQUAL "")
  message(FATAL_ERROR "MARKERLESS_SANITIZE must be empty, 'address' or 'thread'")
endif()
if(MARKERLESS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MARKERLESS_FUZZ needs clang (libFuzzer): CXX=clang++, see scripts/fuzz.sh")
  endif()
  # Coverage instrumentation everywhere; only the fuzz_<name> programs link libFuzzer's main.
  list(APPEND MARKERLESS_SANITIZE_COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
endif()
add_compile_options(${MARKERLESS_SANITIZE_COMPILE_OPTIONS})
add_link_options(${MARKERLESS_SANITIZE_LINK_OPTIONS})

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(MarkerlessHelpers)
include(MarkerlessDependencies)

# Where tests and benchmarks find the real data: $MARKERLESS_DATA, else this default.
set(MARKERLESS_DEFAULT_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data")

if(MARKERLESS_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(src/markerless)
if(MARKERLESS_BUILD_TESTS OR MARKERLESS_FUZZ)
  add_subdirectory(src/markerless/fuzz)
endif()

# `cmake --install build --prefix P`: the libraries and headers, the CMake package
# (find_package(Markerless) with P in CMAKE_PREFIX_PATH) and bin/markerless.
markerless_install_package()
install(TARGETS markerless RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
if(MARKERLESS_BUILD_TESTS)
  add_subdirectory(tests/consumer)
endif()
