#!/usr/bin/env bash
# Issue 13's start targets, reproducible: the automatic first pose (`track --init auto`) on every
# motion of the accuracy set, started at three frames of each take (its first frame, one third
# and two thirds in), 3 seeds. Nothing of the truth is used to start: the masks are the
# capture's segmented ones and the pose is searched from them alone (the tracker body is still
# built on the subject's true skeleton: fitting it is issue 13's item 2). One frame is tracked
# from the found pose and scored with `markerless eval` (mean joint error of the start frame,
# body orientation error). Targets: <= 60 mm and <= 20 degrees at every start.
#
# usage: experiments/cold_start.sh CAPTURES [OUT] [SEEDS] [extra track flags...]
#   CAPTURES  a folder of the accuracy set's captures (e.g. the captures/ folder that
#             experiments/accuracy_set.sh writes: 07_05, 16_24, ..., 13_29)
#   OUT       results (default ./cold_start_experiment); writes OUT/starts.csv and OUT/table.md
#   SEEDS     e.g. "1 2 3" (the default)
# About 9 motions x 3 frames x 3 seeds x ~10 s = 15 minutes on 2 cores.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
captures="${1:?usage: experiments/cold_start.sh CAPTURES [OUT] [SEEDS] [track flags...]}"
out="${2:-$PWD/cold_start_experiment}"
seeds="${3:-1 2 3}"
shift $(( $# < 3 ? $# : 3 ))
build_dir="${MARKERLESS_BUILD_DIR:-$root/build}"
ml="${MARKERLESS_BIN:-$build_dir/bin/markerless}"
export MARKERLESS_DATA="${MARKERLESS_DATA:-$root/../shared/data}"
[ -x "$ml" ] || { echo "cold_start: build first ($ml is missing; scripts/build.sh)" >&2; exit 1; }
mkdir -p "$out/runs"
csv="$out/starts.csv"
echo "motion,frame,seed,mpjpe_mm,orientation_deg,search_s,evaluations" > "$csv"
field() {  # field NAME FILE: a number from a flat JSON file
  sed -n "s/.*\"$1\": *\([-0-9.eE+]*\).*/\1/p" "$2" | head -1
}
for motion in 07_05 16_24 16_25 13_29 10_05 13_17 02_06 64_01 05_02; do
  capture="$captures/$motion"
  [ -f "$capture/capture.json" ] || { echo "cold_start: $capture is not a capture" >&2; exit 1; }
  # The top-level frame_count (capture.json is written with 2-space indentation; the sequences'
  # own frame_count keys are nested deeper).
  frames=$(sed -n 's/^  "frame_count": *\([0-9]*\).*/\1/p' "$capture/capture.json")
  for frame in 0 $((frames / 3)) $((2 * frames / 3)); do
    for seed in $seeds; do
      run="$out/runs/$motion.f$frame.s$seed"
      "$ml" track "$capture" --body makehuman:proxy741 --init auto --frames "$frame:$frame" \
        --seed "$seed" --out "$run" --overwrite "$@" > "$run.log" 2>&1
      "$ml" eval "$capture" "$run" --no-plots --quiet --overwrite >> "$run.log" 2>&1
      line=$(grep -o "first pose searched.*" "$run.log")
      seconds=$(echo "$line" | sed -n 's/.* evaluations, \([0-9.]*\) s).*/\1/p')
      evaluations=$(echo "$line" | sed -n 's/.*, \([0-9]*\) evaluations.*/\1/p')
      echo "$motion,$frame,$seed,$(field mpjpe_mm "$run/eval/summary.json"),$(field orientation_error_deg "$run/eval/summary.json"),$seconds,$evaluations" >> "$csv"
      tail -1 "$csv"
    done
  done
done
{
  echo "Automatic first pose (\`track --init auto\`), start frames 0, n/3, 2n/3, seeds: $seeds."
  echo "Made by \`experiments/cold_start.sh $captures $out\`."
  echo
  echo "| motion | start error [mm], mean (worst) | orientation [deg], mean (worst) | starts <= 60 mm and <= 20 deg | search [s] |"
  echo "|---|---|---|---|---|"
  awk -F, 'NR > 1 {
      m = $1; n[m]++; e[m] += $4; o[m] += $5; s[m] += $6
      if ($4 > we[m]) we[m] = $4
      if ($5 > wo[m]) wo[m] = $5
      if ($4 <= 60 && $5 <= 20) ok[m]++
      if (!(m in seen)) { seen[m] = 1; order[++k] = m }
    } END {
      for (i = 1; i <= k; i++) { m = order[i]
        printf "| %s | %.1f (%.1f) | %.1f (%.1f) | %d of %d | %.1f |\n", m, e[m] / n[m], we[m], o[m] / n[m], wo[m], ok[m], n[m], s[m] / n[m] }
    }' "$csv"
} > "$out/table.md"
cat "$out/table.md"
