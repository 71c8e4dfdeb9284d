#!/usr/bin/env bash
# The paper's experiment, reproducible: skin (MakeHuman proxy741 bound to the CMU subject) vs
# cylinder bodies, flat vs hierarchical annealing, 5 seeds, on synthetic 4-camera captures of the
# shared CMU walks 07_05, 16_24 and 16_25 (segmented by our background model), evaluated against
# the ground truth. Writes the experiment folder (default ./paper_experiment; resumable: finished
# runs are reused) and copies its table, per-run CSV and one overlay contact sheet into
# docs/results/. Takes about 17 minutes on 2 cores.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$root/paper_experiment}"
"$root/scripts/install_dependencies.sh"
"$root/scripts/build.sh"
build_dir="${MARKERLESS_BUILD_DIR:-$root/build}"
export MARKERLESS_DATA="${MARKERLESS_DATA:-$root/../shared/data}"
if [ ! -d "$MARKERLESS_DATA/cmu_asf_amc" ]; then
  echo "paper_comparison: the shared data ($MARKERLESS_DATA) is missing" >&2
  exit 1
fi
"$build_dir/bin/markerless" experiment --out "$out" --seeds 5 \
  --body makehuman:proxy741,cylinders --schedules flat,hierarchical
results="$root/docs/results"
mkdir -p "$results"
sheet="$(sed -n 's/^Overlay contact sheet: //p' "$out/table.md")"
cp "$out/$sheet" "$results/paper_overlay_07_05.png"
sed -e "s|^Overlay contact sheet: .*|Overlay contact sheet (07_05, skin, flat, seed 1): paper_overlay_07_05.png|" \
  -e "s|^Made by:\$|Made by \`experiments/paper_comparison.sh $out\`, which runs:|" \
  "$out/table.md" > "$results/paper_comparison.md"
cp "$out/runs.csv" "$results/paper_comparison_runs.csv"
echo "wrote $results/paper_comparison.md"
