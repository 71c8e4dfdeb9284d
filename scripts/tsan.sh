#!/usr/bin/env bash
# ThreadSanitizer pass over the multi-threaded code: the worker pool, the tracker, the segmenter,
# the synthesiser and the overlays, each on the tests that run it with several threads (most of
# them compare one thread with two, byte for byte). Built into build-tsan/ (or
# $MARKERLESS_TSAN_BUILD_DIR); .ci/run calls it. Fails on any TSan report.
# Under TSan the worker pool runs on std::thread instead of oneTBB (util/parallel.h says why).
# Suppressions: scripts/tsan_suppressions.txt (each one justified there).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/install_dependencies.sh" --tests
build_dir="${MARKERLESS_TSAN_BUILD_DIR:-$root/build-tsan}"
# test binary : gtest filter (the multi-threaded tests; the whole tracker suite takes ~10 min
# under TSan, its thread-count comparison covers every parallel loop of the tracker).
runs=(
  "util_parallel_test:*"
  "track_tracker_test:*SameResultsForOneAndTwoThreads*"
  "segment_capture_segmenter_test:*ThreadIndependent*"
  "synth_capture_synthesizer_test:*SameSeedIsBitIdenticalForAnyThreadCount*"
  "eval_overlay_test:*ThreadInvariance*"
)
targets=()
for run in "${runs[@]}"; do targets+=("${run%%:*}"); done
cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DMARKERLESS_SANITIZE=thread \
  -DMARKERLESS_BUILD_BENCHMARKS=OFF > /dev/null
cmake --build "$build_dir" --parallel "$(nproc)" --target "${targets[@]}"
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$root/scripts/tsan_suppressions.txt"
export MARKERLESS_DEFAULT_DATA_DIR="$root/../shared/data"
for run in "${runs[@]}"; do
  target="${run%%:*}"
  binary="$(find "$build_dir/src" -type f -name "$target" | head -n 1)"
  echo "tsan: $target --gtest_filter=${run#*:}"
  "$binary" --gtest_filter="${run#*:}" --gtest_brief=1
done
echo "tsan: no reports"
