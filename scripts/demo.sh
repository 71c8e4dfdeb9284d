#!/usr/bin/env bash
# The main job on built-in data: installs dependencies, builds the `markerless` tool, and runs
# `markerless demo`. The report folder is ./markerless_demo (or the folder given as the first
# argument). Only the tool is built (no tests, no benchmarks), in its own folder build-demo/ (or
# $MARKERLESS_DEMO_BUILD_DIR), so build/ keeps the configuration scripts/test.sh uses. The
# libraries are unity builds (MARKERLESS_UNITY_BUILD: a library's sources compiled in a few
# combined translation units), which cuts a cold build of the tool from ~13 to ~4 CPU minutes
# (the command-line parser's header alone takes ~7 s per file). .ci/run's AddressSanitizer pass
# builds and tests the same grouping, so a name clash between two sources fails CI, not the demo.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$root/markerless_demo}"
"$root/scripts/install_dependencies.sh"
build_dir="${MARKERLESS_DEMO_BUILD_DIR:-$root/build-demo}"
cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE="${CMAKE_BUILD_TYPE:-Release}" \
  -DMARKERLESS_BUILD_TESTS=OFF -DMARKERLESS_BUILD_BENCHMARKS=OFF -DMARKERLESS_UNITY_BUILD=ON
cmake --build "$build_dir" --parallel "$(nproc)" --target markerless
"$build_dir/bin/markerless" demo --out "$out" --overwrite
