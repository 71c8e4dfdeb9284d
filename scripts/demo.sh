#!/usr/bin/env bash
# The main job on built-in data: installs dependencies, builds, and runs `markerless demo`.
# The report folder is ./markerless_demo (or the folder given as the first argument).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$root/markerless_demo}"
"$root/scripts/install_dependencies.sh"
"$root/scripts/build.sh"
build_dir="${MARKERLESS_BUILD_DIR:-$root/build}"
"$build_dir/bin/markerless" demo --out "$out" --overwrite
