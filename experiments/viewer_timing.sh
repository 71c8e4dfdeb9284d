#!/usr/bin/env bash
# Issue 14's viewer target: a 600-frame result shown within 2 s of opening the page in headless
# Chromium. Makes a 600-frame result by repeating the tracked frames of RESULT (state.csv,
# joints, log; the body as it is), writes its page with `markerless view`, opens it RUNS times
# in headless Chromium and prints the time the page reports from its start to the first frame
# drawn ("markerless-viewer: ready N frames in T ms"), plus the wall time of each Chromium run.
#   experiments/viewer_timing.sh RESULT [RUNS]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
result="$1"; runs="${2:-3}"
markerless="${MARKERLESS_BIN:-$root/build/bin/markerless}"
work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT
python3 - "$result" "$work/r600" <<'PY'
import json, os, shutil, sys
src, dst = sys.argv[1], sys.argv[2]
os.makedirs(dst)
info = json.load(open(os.path.join(src, "result.json")))
n, first = info["frame_count"], info["first_frame"]
header, *rows = open(os.path.join(src, info["state"])).read().splitlines()
out = [header] + [f"{first + k}," + rows[k % n].split(",", 1)[1] for k in range(600)]
open(os.path.join(dst, info["state"]), "w").write("\n".join(out) + "\n")
joints = json.load(open(os.path.join(src, info["joints"])))
joints["frames"] = [joints["frames"][k % n] for k in range(600)]
json.dump(joints, open(os.path.join(dst, info["joints"]), "w"))
if info.get("log"):
    lheader, *lrows = open(os.path.join(src, info["log"])).read().splitlines()
    lout = [lheader] + [f"{first + k}," + lrows[k % n].split(",", 1)[1] for k in range(600)]
    open(os.path.join(dst, info["log"]), "w").write("\n".join(lout) + "\n")
shutil.copy(os.path.join(src, info["body"]), os.path.join(dst, info["body"]))
for key in ("joints_csv", "motion_bvh", "motion_asf", "motion_amc", "motion_gltf", "joints_trc", "joints_c3d"):
    info[key] = ""
info["frame_count"] = 600
info["capture"] = os.path.abspath(os.path.join(src, info["capture"])) if not os.path.isabs(info["capture"]) else info["capture"]
json.dump(info, open(os.path.join(dst, "result.json"), "w"), indent=2)
PY
"$markerless" view "$work/r600" --out "$work/view.html" --quiet
chromium="$(command -v chromium || command -v chromium-browser)"
for run in $(seq "$runs"); do
  start=$(date +%s.%N)
  "$chromium" --headless --no-sandbox --use-angle=swiftshader --enable-unsafe-swiftshader \
    --enable-logging=stderr --v=0 --user-data-dir="$work/profile$run" --window-size=1280,720 \
    --timeout=8000 --screenshot="$work/shot.png" "file://$work/view.html" 2> "$work/log" || true
  end=$(date +%s.%N)
  ready=$(grep -o 'markerless-viewer: [a-z]* [^"]*' "$work/log" | head -1)
  printf 'run %d: %s (the Chromium process, start to exit: %.1f s)\n' "$run" "${ready:-no ready line}" "$(echo "$end - $start" | bc)"
done
