#!/usr/bin/env bash
# GUI smoke test: Debian's Blender with a real window on a virtual X screen (Xvfb), driving the
# add-on through its invoke paths (tests/gui/gui_smoke.py).  Artifacts: out/gui/*.png and
# out/gui/result.json.  Exits non-zero when Xvfb, xdotool or Blender is missing, when a check
# fails, when a screenshot is missing or when Blender does not finish within the timeout.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
sample="${1:-street}"
out="$root/out/gui"
for tool in xvfb-run xdotool blender; do
  command -v "$tool" >/dev/null || { echo "run_gui.sh: $tool is not installed" >&2; exit 1; }
done
rm -rf "$out" && mkdir -p "$out"
# 1920x1080 is Blender's usual window; the sidebar opens at its default width.
timeout 900 xvfb-run -a -s "-screen 0 1920x1080x24" \
  blender --factory-startup --window-geometry 0 0 1920 1080 --no-window-focus \
  "blend_samples/$sample.blend" --python tests/gui/gui_smoke.py >"$out/blender.log" 2>&1
code=$?
grep '^gui_smoke:' "$out/blender.log" >&2
if [ $code -ne 0 ]; then
  echo "run_gui.sh: Blender exited with $code (log: $out/blender.log)" >&2
  tail -30 "$out/blender.log" >&2
  exit 1
fi
python3 - "$out" <<'PY' || exit 1
import json, pathlib, sys
out = pathlib.Path(sys.argv[1])
result = json.loads((out / "result.json").read_text())
missing = [n for n in ("panel.png", "after_run.png", "redo_panel.png", "preview.png",
                       "clear_dialog.png") if not (out / n).is_file()]
if not result.get("ok") or missing:
    sys.exit(f"run_gui.sh: failed ({result.get('error')}; missing screenshots: {missing})")
print(f"run_gui.sh: {len(result['checks'])} checks passed in {result['blender']}, "
      f"{result['lights']} lights, sidebar {result['sidebar_width_px']} px", file=sys.stderr)
PY
