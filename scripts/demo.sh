#!/usr/bin/env bash
# The demo: blend_samples/night_town.blend (Kenney CC0 kits at night; one house, one lamp post,
# one fence and one castle tower lit by hand) is lit by transfer through the add-on's headless
# path (the same operator as the Transfer Lights button), once per kind, into out/demo.blend;
# then rendered with Cycles on the CPU, denoised with OpenImageDenoise (a PyPI bpy venv: Debian's
# Blender has no denoiser), before (hand-lit examples only) and after the transfer:
#   out/demo_before.png, out/demo.png
# Options go to the renderer: scripts/demo.sh --width 1280 --height 720 --samples 64
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
blender_bin="${BLENDER:-blender}"
venvs="${LIGHT_TRANSFER_VENVS:-$HOME/.cache/light_transfer/venvs}"
render_py="${LIGHT_TRANSFER_RENDER_PYTHON:-$venvs/bpy-5.0/bin/python}"
[ -x "$render_py" ] || { echo "demo: no bpy venv at $render_py (run ./run.sh setup)" >&2; exit 1; }
mkdir -p out
scene=blend_samples/night_town.blend
light() {  # example collection, target collection, options...
  local example="$1" targets="$2" slug
  shift 2
  slug="$(echo "$targets" | tr 'A-Z ' 'a-z_')"
  if ! "$blender_bin" -b "$scene" --python-exit-code 1 --python addon/light_transfer/headless.py \
    -- --example "$example" --targets "$targets" "$@" \
    --save out/demo.blend --report "out/demo_report_$slug.json" >"out/demo_$slug.log" 2>&1; then
    tail -n 20 "out/demo_$slug.log" >&2
    echo "demo: lighting $targets failed (out/demo_$slug.log)" >&2
    exit 1
  fi
  echo "demo: $targets: $(grep '^light_transfer:' "out/demo_$slug.log")"
  scene=out/demo.blend
}
start=$SECONDS
light "Example Buildings" Buildings --method synthesis --no-segment-targets --resolution 48 \
  --max-match-distance 2.0
light "Example Lamp Posts" "Lamp Posts" --method auto --no-segment-targets
light "Example Fences" Fences --method mst --no-segment-targets --max-match-distance 2.0
light "Example Towers" Towers --method mst --no-segment-targets --resolution 48 \
  --max-match-distance 2.0
echo "demo: lit in $((SECONDS - start)) s"
start=$SECONDS
"$render_py" scripts/render_demo.py --scene out/demo.blend --out out/demo_before.png --before "$@"
"$render_py" scripts/render_demo.py --scene out/demo.blend --out out/demo.png "$@"
echo "demo: rendered in $((SECONDS - start)) s: out/demo_before.png, out/demo.png (scene:" \
  "out/demo.blend, reports: out/demo_report_*.json)"
