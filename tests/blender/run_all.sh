#!/usr/bin/env bash
# Runs the Blender tests in Debian Blender (blender -b) and in the PyPI bpy 4.5 and 5.0 venvs,
# then the GUI smoke test in a real window (tests/gui/run_gui.sh).
# Exits non-zero when any run fails or an environment is missing (nothing skips).
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
venvs="${LIGHT_TRANSFER_VENVS:-$HOME/.cache/light_transfer/venvs}"
status=0
summary=()

run() {  # name, command...
  local name="$1"
  shift
  printf '\033[1m[blender tests]\033[0m %s\n' "$name" >&2
  if "$@"; then summary+=("PASS $name"); else summary+=("FAIL $name"); status=1; fi
}

if command -v blender >/dev/null; then
  run "Debian $(blender --version 2>/dev/null | head -1)" \
    blender -b --factory-startup --python-exit-code 1 --python tests/blender/run_in_blender.py \
    -- -q "$@"
else
  summary+=("FAIL Debian blender: not installed"); status=1
fi
for v in 4.5 5.0; do
  py="$venvs/bpy-$v/bin/python"
  if [ -x "$py" ]; then
    run "bpy $v venv" "$py" -m pytest -q -p no:cacheprovider tests/blender "$@"
  else
    summary+=("FAIL bpy $v: no venv at $venvs/bpy-$v (run ./run.sh setup)"); status=1
  fi
done
# The add-on in a real window: Debian Blender under Xvfb (tests/gui).
run "GUI smoke test (Xvfb, Debian Blender)" tests/gui/run_gui.sh
printf '%s\n' "${summary[@]}" >&2
exit $status
