#!/usr/bin/env bash
# Checks glTF files (markerless body.glb, motion.glb, ...) with the Khronos glTF-Validator, the
# reference implementation of the glTF 2.0 specification's rules, installed from the npm registry
# into build/tools/ on first use (needs node and npm: scripts/install_dependencies.sh). Exits 1
# when any file has errors or warnings; prints every message.
#   scripts/validate_gltf.sh track07/motion.glb track07/body.glb
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
tools="${MARKERLESS_BUILD_DIR:-$root/build}/tools/gltf-validator"
version="2.0.0-dev.3.10"
[[ $# -ge 1 ]] || { echo "usage: $0 FILE.glb|FILE.gltf..." >&2; exit 2; }
command -v node >/dev/null && command -v npm >/dev/null ||
  { echo "validate_gltf: node and npm are needed (apt install nodejs npm)" >&2; exit 2; }
if [[ ! -d "$tools/node_modules/gltf-validator" ]]; then
  mkdir -p "$tools"
  npm install --silent --no-audit --no-fund --prefix "$tools" "gltf-validator@$version" >&2
fi
NODE_PATH="$tools/node_modules" node - "$@" <<'JS'
const validator = require('gltf-validator');
const fs = require('fs');
(async () => {
  let bad = 0;
  for (const file of process.argv.slice(2)) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)));
    const issues = report.issues;
    console.log(`${file}: ${issues.numErrors} errors, ${issues.numWarnings} warnings, ` +
                `${issues.numInfos} infos, ${issues.numHints} hints; ` +
                `${report.info.animationCount} animations`);
    for (const m of issues.messages)
      if (m.severity <= 1) console.log(`  ${m.severity === 0 ? 'error' : 'warning'} ${m.code} ` +
                                       `${m.pointer || ''}: ${m.message}`);
    if (issues.numErrors + issues.numWarnings > 0) bad = 1;
  }
  process.exit(bad);
})();
JS
