#!/usr/bin/env bash
# Installs every build and run dependency of Markerless from Debian 12's packages (the viewer's
# three.js and esbuild come from the npm registry at build time: src/markerless/viewer/).
# Safe to run again: apt skips what is installed. Needs root (or sudo).
#   scripts/install_dependencies.sh           what the tool needs (scripts/demo.sh)
#   scripts/install_dependencies.sh --tests   also what only the tests need: Chromium, for the
#                                             viewer's headless test (scripts/test.sh, tsan.sh)
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config git
  libeigen3-dev libassimp-dev libcli11-dev nlohmann-json3-dev libspdlog-dev libfmt-dev
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev libopencv-videoio-dev
  libopencv-calib3d-dev libopencv-video-dev
  libtomlplusplus-dev libyaml-cpp-dev libtbb-dev libgtest-dev libgmock-dev libbenchmark-dev
  gnuplot-nox
)
if [ "${1:-}" = "--tests" ]; then
  packages+=(chromium)
elif [ $# -gt 0 ]; then
  echo "install_dependencies: unknown argument '$1' (only --tests)" >&2
  exit 2
fi
# The viewer's script is bundled with npm (src/markerless/viewer/). A machine that already has node
# and npm (e.g. from NodeSource) keeps them: Debian's npm would pull Debian's nodejs over them.
if ! command -v npm >/dev/null || ! command -v node >/dev/null; then
  packages+=(nodejs npm)
fi

missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" ||
    missing+=("$package")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_dependencies: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install_dependencies: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
