#!/usr/bin/env bash
# Issue 13's body targets, reproducible: the subject's body fitted to the silhouettes
# (`track --body auto --no-ground-truth`: fit-body inline, the first pose from the fit, nothing
# of the truth read) on every motion of the accuracy set, 3 seeds, against the same take tracked
# with the tracker body on the subject's true skeleton from the truth of its first frame (issue 7's
# setting). Actor: the MakeHuman base mesh on the subject's skeleton (the captures'); tracker skin:
# the MakeHuman proxy741 (another mesh). The template skeleton is another CMU subject's ASF
# (TEMPLATE=cmu, the default: the same joint conventions as the truth, so bone lengths compare
# like for like; 16.asf for subject 07, 07-walk.asf for every other) or the built-in humanoid
# (TEMPLATE=humanoid: its joints sit elsewhere on the body than CMU's, e.g. its wrist, so its
# forearm is not CMU's forearm). Scored by `markerless eval`: mean joint error, orientation,
# and the bone-length error of the 11 segments it compares; stature from `markerless info` of
# the fitted and the true body (head centre to mid-ankle, body/body_proportions.h).
# Targets: segments within 5 %, stature within 2 %, joint error <= 1.25 x the true-skeleton run.
# 13_29 (a CMU BVH) puts its thorax joint lower than the ASF templates do (body/joint_map.h): eval
# refuses such a result as another joint convention, which this script records as a refusal.
#
# usage: experiments/fit_body.sh CAPTURES [OUT] [SEEDS] [extra track flags...]
#   CAPTURES  a folder of the accuracy set's captures (07_05, 16_24, ..., 05_02), e.g. the
#             captures/ folder of experiments/accuracy_set.sh, or shorter ones made by synth
#             (see docs/results/fit_body.md)
#   OUT       results (default ./fit_body_experiment): OUT/runs.csv, OUT/segments.csv, OUT/table.md
#   SEEDS     e.g. "1 2 3" (the default)
# About 9 motions x 3 seeds x 45 s = 20 minutes on 2 cores for 2-second captures.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
captures="${1:?usage: experiments/fit_body.sh CAPTURES [OUT] [SEEDS] [track flags...]}"
out="${2:-$PWD/fit_body_experiment}"
seeds="${3:-1 2 3}"
shift $(( $# < 3 ? $# : 3 ))
template="${TEMPLATE:-cmu}"
build_dir="${MARKERLESS_BUILD_DIR:-$root/build}"
ml="${MARKERLESS_BIN:-$build_dir/bin/markerless}"
export MARKERLESS_DATA="${MARKERLESS_DATA:-$root/../shared/data}"
[ -x "$ml" ] || { echo "fit_body: build first ($ml is missing; scripts/build.sh)" >&2; exit 1; }
mkdir -p "$out/runs"
runs="$out/runs.csv"
segments="$out/segments.csv"
# Rows are appended (a run over other MOTIONS adds to the same tables).
[ -f "$runs" ] || echo "motion,seed,template,fit_s,auto_mm,auto_orientation_deg,auto_worst_frame_mm,auto_over_100,truth_mm,ratio,stature_error_pct,max_segment_error_pct" > "$runs"
[ -f "$segments" ] || echo "motion,seed,segment,result_mm,truth_mm,error_pct" > "$segments"
field() {  # field NAME FILE: the first number after "NAME": in a JSON file
  python3 -c "import json,sys; d=json.load(open(sys.argv[2])); print(d[sys.argv[1]])" "$1" "$2"
}
stature() {  # stature BODY_FILE [m]
  "$ml" info "$1" --json | python3 -c "import json,sys; print(json.load(sys.stdin)['proportions_m']['stature'])"
}
for motion in ${MOTIONS:-07_05 16_24 16_25 10_05 13_17 02_06 64_01 05_02 13_29}; do
  capture="$captures/$motion"
  [ -f "$capture/capture.json" ] || { echo "fit_body: $capture is not a capture" >&2; exit 1; }
  case "$template" in
    cmu) if [ "$motion" = 07_05 ]; then skeleton="$MARKERLESS_DATA/cmu_asf_amc/16.asf";
         else skeleton="$MARKERLESS_DATA/cmu_asf_amc/07-walk.asf"; fi ;;
    humanoid) skeleton=humanoid ;;
    *) echo "fit_body: TEMPLATE is cmu or humanoid" >&2; exit 1 ;;
  esac
  for seed in $seeds; do
    auto="$out/runs/$motion.s$seed.auto"
    truth="$out/runs/$motion.s$seed.truth"
    "$ml" track "$capture" --no-ground-truth --body auto --skin makehuman:proxy741 \
      --skeleton "$skeleton" --seed "$seed" --out "$auto" --overwrite "$@" > "$auto.log" 2>&1
    if ! "$ml" eval "$capture" "$auto" --no-plots --quiet --overwrite >> "$auto.log" 2>&1; then
      echo "$motion seed $seed: eval refused the fitted body: $(grep -o 'error: .*' "$auto.log" | tail -1)" | tee -a "$out/refused.txt"
      continue
    fi
    if [ ! -f "$truth/eval/summary.json" ]; then
      "$ml" track "$capture" --body makehuman:proxy741 --init truth --seed "$seed" --out "$truth" \
        --overwrite "$@" > "$truth.log" 2>&1
      "$ml" eval "$capture" "$truth" --no-plots --quiet --overwrite >> "$truth.log" 2>&1
    fi
    python3 - "$motion" "$seed" "$template" "$auto" "$truth" "$(stature "$auto/body.glb")" \
      "$(stature "$capture/ground_truth/body.glb")" "$runs" "$segments" <<'PY'
import json, sys
motion, seed, template, auto, truth, fitted_stature, true_stature, runs, segments = sys.argv[1:]
a = json.load(open(f"{auto}/eval/summary.json"))
t = json.load(open(f"{truth}/eval/summary.json"))
result = json.load(open(f"{auto}/result.json"))
fit_s = float(result["provenance"]["body_fit_seconds"])
stature_error = 100 * (float(fitted_stature) - float(true_stature)) / float(true_stature)
with open(runs, "a") as f:
    f.write(f"{motion},{seed},{template},{fit_s:.1f},{a['mpjpe_mm']:.1f},{a['orientation_error_deg']:.1f},"
            f"{a['max_frame_error_mm']:.1f},{a['frames_over_100mm']},{t['mpjpe_mm']:.1f},"
            f"{a['mpjpe_mm'] / t['mpjpe_mm']:.2f},{stature_error:.1f},{a['max_segment_error_percent']:.1f}\n")
with open(segments, "a") as f:
    for s in a["segment_lengths"]:
        f.write(f"{motion},{seed},{s['segment']},{s['result_mm']:.0f},{s['truth_mm']:.0f},{s['error_percent']:.1f}\n")
PY
    tail -1 "$runs"
  done
done
python3 - "$runs" "$segments" "$out/table.md" "$captures" "$out" "$seeds" "$template" <<'PY'
import csv, statistics as st, sys
runs_csv, segments_csv, table, captures, out, seeds, template = sys.argv[1:]
runs = list(csv.DictReader(open(runs_csv)))
segs = list(csv.DictReader(open(segments_csv)))
motions = list(dict.fromkeys(r["motion"] for r in runs))
def ms(values):
    values = [float(v) for v in values]
    return f"{st.mean(values):.1f} ± {st.pstdev(values):.1f}" if values else "-"
def ms2(values):
    values = [float(v) for v in values]
    return f"{st.mean(values):.2f} ± {st.pstdev(values):.2f}" if values else "-"
lines = [f"Body fitted to the silhouettes (`track --body auto --no-ground-truth`, template: {template}), seeds: {seeds}.",
         f"Made by `TEMPLATE={template} experiments/fit_body.sh {captures} {out}`.", "",
         "| motion | joint error, fitted body + auto start [mm] | orientation [deg] | worst frame [mm] | frames > 100 mm | true skeleton + truth start [mm] | ratio (target <= 1.25) | stature error [%] | segments within 5 % | worst segment [%] | fit [s] |",
         "|---|---|---|---|---|---|---|---|---|---|---|"]
for m in motions:
    r = [x for x in runs if x["motion"] == m]
    s = [x for x in segs if x["motion"] == m]
    within = sum(abs(float(x["error_pct"])) <= 5 for x in s)
    lines.append(f"| {m} | {ms(x['auto_mm'] for x in r)} | {ms(x['auto_orientation_deg'] for x in r)} | "
                 f"{max(float(x['auto_worst_frame_mm']) for x in r):.0f} | {sum(int(x['auto_over_100']) for x in r)} | "
                 f"{ms(x['truth_mm'] for x in r)} | {ms2(x['ratio'] for x in r)} | {ms(x['stature_error_pct'] for x in r)} | "
                 f"{within} of {len(s)} | {max(abs(float(x['error_pct'])) for x in s):.1f} | {ms(x['fit_s'] for x in r)} |")
names = list(dict.fromkeys(x["segment"] for x in segs))
lines += ["", "Bone-length error per segment, mean ± std over motions and seeds [%] (signed: + = fitted longer):", "",
          "| segment | error [%] | within 5 % |", "|---|---|---|"]
for n in names:
    e = [float(x["error_pct"]) for x in segs if x["segment"] == n]
    lines.append(f"| {n} | {st.mean(e):+.1f} ± {st.pstdev(e):.1f} | {sum(abs(v) <= 5 for v in e)} of {len(e)} |")
open(table, "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
PY
