#!/usr/bin/env bash
# Configures and builds Markerless into build/ (or $MARKERLESS_BUILD_DIR).
# Extra arguments are passed to CMake, e.g. scripts/build.sh -DMARKERLESS_SANITIZE=address
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${MARKERLESS_BUILD_DIR:-$root/build}"
cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE="${CMAKE_BUILD_TYPE:-Release}" "$@"
cmake --build "$build_dir" --parallel "$(nproc)"
