#!/usr/bin/env bash
# Rebuild viewer.min.js from viewer.js: three.js and esbuild from the npm registry, bundled into
# one script that streetlib.scene.write_viewer inlines into each page (nothing is fetched when a
# page opens). Run from anywhere; needs node and npm.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$work"
echo '{"name": "streetlib-viewer-build", "private": true}' > package.json
npm install --silent --no-audit --no-fund three@0.187.0 esbuild@0.27.2
cp "$here/viewer.js" .
npx esbuild viewer.js --bundle --minify --format=iife --target=es2020 --legal-comments=none --outfile=viewer.min.js
{ echo "/* streetlib scene viewer. Bundles three.js r187 (MIT, (c) 2010-2026 three.js authors; see LICENSE-three.txt). */"; cat viewer.min.js; } > "$here/viewer.min.js"
cp node_modules/three/LICENSE "$here/LICENSE-three.txt"
