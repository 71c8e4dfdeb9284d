#!/usr/bin/env bash
# The test command: installs dependencies, builds, and runs every test with CTest.
# Extra arguments are passed to CMake (e.g. -DMARKERLESS_SANITIZE=address).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/install_dependencies.sh" --tests
"$root/scripts/build.sh" "$@"
build_dir="${MARKERLESS_BUILD_DIR:-$root/build}"
ctest --test-dir "$build_dir" --output-on-failure --parallel "$(nproc)"
