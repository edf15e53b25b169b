#!/usr/bin/env bash
# The demo: light blend_samples/street.blend headless (the same operator as the Transfer Lights
# button), save out/demo.blend, render it with Cycles on the CPU to out/demo.png.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
blender_bin="${BLENDER:-blender}"
mkdir -p out
"$blender_bin" -b blend_samples/street.blend --python-exit-code 1 \
  --python addon/light_transfer/headless.py -- --save out/demo.blend --report out/demo_report.json
"$blender_bin" -b out/demo.blend --python-exit-code 1 --python scripts/render_demo.py -- \
  --out out/demo.png "$@"
echo "demo: out/demo.png and out/demo.blend (report: out/demo_report.json)"
