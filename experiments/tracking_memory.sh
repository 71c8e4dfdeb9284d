#!/usr/bin/env bash
# Issue 15's memory target, reproducible: peak memory of `markerless track` flat in the number of
# frames. Two captures of the built-in walk (5 s and 50 s at 60 Hz: 300 and 3,000 frames; CMU
# skeleton 07-walk.asf, actor = the MakeHuman base mesh, 4-camera ring at 640x480), segmented
# (`markerless segment`, masks written into the capture), then tracked at the defaults with the
# MakeHuman proxy741 from the truth of the first frame, under GNU time (`/usr/bin/time -v`: the
# maximum resident set size). Prints one line per capture and writes OUT/memory.md.
#
# usage: experiments/tracking_memory.sh [OUT]   (default ./tracking_memory; ~10 minutes on 2 cores,
#                                                ~3 GB of capture files)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$PWD/tracking_memory}"
build_dir="${MARKERLESS_BUILD_DIR:-$root/build}"
markerless="$build_dir/bin/markerless"
export MARKERLESS_DATA="${MARKERLESS_DATA:-$root/../shared/data}"
if [ ! -x /usr/bin/time ]; then
  echo "tracking_memory: needs GNU time (/usr/bin/time; Debian package 'time')" >&2
  exit 1
fi
if [ ! -x "$markerless" ]; then
  echo "tracking_memory: $markerless is missing (run scripts/build.sh)" >&2
  exit 1
fi
skeleton="$MARKERLESS_DATA/cmu_asf_amc/07-walk.asf"
[ -f "$skeleton" ] || { echo "tracking_memory: the shared data ($skeleton) is missing" >&2; exit 1; }
mkdir -p "$out"
table="$out/memory.md"
{
  echo "| frames | tracking [s] | frames/s | peak resident memory [MiB] |"
  echo "|---|---|---|---|"
} > "$table"
for seconds in 5 50; do
  capture="$out/walk_${seconds}s"
  if [ ! -f "$capture/capture.json" ]; then
    "$markerless" synth --skeleton "$skeleton" --walk-seconds "$seconds" --rate 60 \
      --body makehuman --out "$capture" --overwrite --quiet
    "$markerless" segment "$capture" --quiet
  fi
  /usr/bin/time -v "$markerless" track "$capture" --body makehuman:proxy741 --masks capture --init truth \
    --out "$out/track_${seconds}s" --overwrite --quiet 2> "$out/time_${seconds}s.txt" \
    | tee "$out/track_${seconds}s.txt"
  peak_kb=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$out/time_${seconds}s.txt")
  line=$(cat "$out/track_${seconds}s.txt")
  frames=$(sed -n 's/^tracked \([0-9]*\) frames.*/\1/p' <<< "$line")
  wall=$(sed -n 's/.* in \([0-9.]*\) s (\([0-9.]*\) fps.*/\1/p' <<< "$line")
  fps=$(sed -n 's/.* in \([0-9.]*\) s (\([0-9.]*\) fps.*/\2/p' <<< "$line")
  echo "| $frames | $wall | $fps | $(( peak_kb / 1024 )) |" >> "$table"
done
cat "$table"
