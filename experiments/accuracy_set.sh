#!/usr/bin/env bash
# Issue 12's accuracy set, reproducible: the shared CMU walks (07_05, 16_24, 16_25) and the varied
# motions of cmu_varied (05_02 dance, 10_05 kick, 13_17 boxing, 02_06 bend and pick up, 64_01
# golf swing, 13_29 jumping jacks from its second frame), each centred in a 4-camera 640x480 ring
# at 60 Hz. The actor is the MakeHuman base mesh (13,380 vertices) bound to the subject; the
# tracker is the MakeHuman proxy741 on the same skeleton (a different mesh: a result on renderings
# of the tracker's own mesh flatters it), started from the truth of the first frame (the paper's
# setting), 3 seeds, the tracker's defaults (extra tracker flags are passed on, e.g. --recovery).
# Writes the experiment folder (default ./accuracy_experiment; resumable) and copies its table and
# per-run CSV into docs/results/accuracy_set.md / accuracy_set_runs.csv. About an hour on 2 cores
# (synthesis and segmentation ~25 min, tracking ~35 min).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$root/accuracy_experiment}"
shift || true
"$root/scripts/install_dependencies.sh"
"$root/scripts/build.sh"
build_dir="${MARKERLESS_BUILD_DIR:-$root/build}"
export MARKERLESS_DATA="${MARKERLESS_DATA:-$root/../shared/data}"
if [ ! -d "$MARKERLESS_DATA/cmu_varied" ]; then
  echo "accuracy_set: the shared data ($MARKERLESS_DATA/cmu_varied) is missing" >&2
  exit 1
fi
"$build_dir/bin/markerless" experiment --out "$out" --preset accuracy --seeds 3 \
  --actor makehuman --body makehuman:proxy741 --no-overlay "$@"
results="$root/docs/results"
mkdir -p "$results"
sed -e "s|^Made by:\$|Made by \`experiments/accuracy_set.sh $out\`, which runs:|" \
  "$out/table.md" > "$results/accuracy_set.md"
cp "$out/runs.csv" "$results/accuracy_set_runs.csv"
echo "wrote $results/accuracy_set.md"
