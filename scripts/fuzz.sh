#!/usr/bin/env bash
# Coverage-guided fuzzing of every parser of user files (src/markerless/fuzz/fuzz_targets.h) with
# libFuzzer, AddressSanitizer and UndefinedBehaviorSanitizer (Debian's clang).
#
#   scripts/fuzz.sh [SECONDS] [TARGET...]    default: 60 s each, every target
#   MARKERLESS_FUZZ_RUNS=N scripts/fuzz.sh ...  also stop a target after N executions
#                                               (the README's goal: 1 M executions or 600 s)
#
# Each target starts from its seed corpus (src/markerless/fuzz/corpus/<target>/, read only) and
# grows a working corpus in build-fuzz/corpus/<target>/. A crash, a sanitizer report, an
# uncaught exception other than markerless::Error, a timeout (> 10 s per input) or an input
# using > 2 GB is written to build-fuzz/artifacts/<target>/ (replay it with
# `build/src/markerless/fuzz/fuzz_replay <target> FILE`; keep it in the seed folder once fixed, so
# that CI replays it). The table of executions and findings goes to build-fuzz/fuzz_report.md.
# Runs one target at a time on one core (-jobs is not used), so the machine stays usable.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${1:-60}"
shift || true
"$root/scripts/install_dependencies.sh"
build_dir="${MARKERLESS_FUZZ_BUILD_DIR:-$root/build-fuzz}"
CC=clang CXX=clang++ cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DMARKERLESS_FUZZ=ON -DMARKERLESS_SANITIZE=address -DMARKERLESS_BUILD_TESTS=OFF \
  -DMARKERLESS_BUILD_BENCHMARKS=OFF > /dev/null
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  mapfile -t targets < <(sed -n '/^set(MARKERLESS_FUZZ_TARGETS/,/)/p' \
    "$root/src/markerless/fuzz/CMakeLists.txt" | tr ' ()' '\n\n\n' | grep -v -e '^$' -e '^set$' \
    -e '^MARKERLESS_FUZZ_TARGETS$')
fi
cmake --build "$build_dir" --parallel "$(nproc)" --target "${targets[@]/#/fuzz_}"

report="$build_dir/fuzz_report.md"
{
  echo "| target | seconds | executions | exec/s | corpus | findings |"
  echo "|---|---|---|---|---|---|"
} > "$report"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:symbolize=1"
export LSAN_OPTIONS="suppressions=$root/src/markerless/fuzz/lsan_suppressions.txt"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
failed=0
for target in "${targets[@]}"; do
  corpus="$build_dir/corpus/$target"
  artifacts="$build_dir/artifacts/$target"
  mkdir -p "$corpus" "$artifacts"
  log="$build_dir/fuzz_$target.log"
  status=0
  runs_flag=()
  if [ -n "${MARKERLESS_FUZZ_RUNS:-}" ]; then runs_flag=(-runs="$MARKERLESS_FUZZ_RUNS"); fi
  start=$(date +%s)
  (cd "$build_dir" && "$build_dir/fuzz/fuzz_$target" "$corpus" \
    "$root/src/markerless/fuzz/corpus/$target" -max_total_time="$seconds" -timeout=10 \
    -rss_limit_mb=2048 -malloc_limit_mb=2048 -max_len=131072 -print_final_stats=1 \
    -artifact_prefix="$artifacts/" "${runs_flag[@]}") > "$log" 2>&1 || status=$?
  elapsed=$(( $(date +%s) - start ))
  executions=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | tail -n 1 | grep -o '[0-9]*$' || true)
  executions="${executions:-0}"
  findings=$(find "$artifacts" -type f | wc -l)
  corpus_size=$(find "$corpus" -type f | wc -l)
  rate=$(( executions / (elapsed > 0 ? elapsed : 1) ))
  echo "| $target | $elapsed | $executions | $rate | $corpus_size | $findings |" >> "$report"
  echo "fuzz $target: $executions executions, $findings findings (exit $status; log $log)"
  if [ "$status" -ne 0 ] || [ "$findings" -ne 0 ]; then failed=1; fi
done
cat "$report"
exit "$failed"
