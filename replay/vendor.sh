#!/usr/bin/env bash
# Re-fetches the pinned three.js (replay/package-lock.json) from npm and copies
# its minified ES module into runtime/assets/replay/, where the Rust build
# inlines it into every replay.html (include_str!, so building needs no npm).
# Checks the file against runtime/assets/replay/three.module.min.js.sha256; pass
# --update to rewrite that checksum after a deliberate version change.
set -euo pipefail
cd "$(dirname "$0")"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp package.json package-lock.json "$work/"
(cd "$work" && npm ci --silent --ignore-scripts --no-audit --no-fund)
version=$(node -p "require('$work/node_modules/three/package.json').version")
asset=../runtime/assets/replay/three.module.min.js
cp "$work/node_modules/three/build/three.module.min.js" "$asset"
cp "$work/node_modules/three/LICENSE" ../runtime/assets/replay/three.LICENSE
sum=../runtime/assets/replay/three.module.min.js.sha256
if [ "${1:-}" = "--update" ]; then
  (cd ../runtime/assets/replay && sha256sum three.module.min.js > three.module.min.js.sha256)
fi
(cd ../runtime/assets/replay && sha256sum --check --quiet three.module.min.js.sha256)
echo "three $version: $(cut -d' ' -f1 "$sum") ok"
