#!/usr/bin/env bash
# Runs the Blender tests in Debian Blender (blender -b) and in the PyPI bpy 4.5, 5.0 and 5.3 venvs,
# then the GUI smoke test in a real window (tests/gui/run_gui.sh).
# bpy 5.3 embeds Python 3.13: it runs the add-on with the cp313 wheel of the core that
# ./run.sh package built (build/package/repaired-cp313), the others with the developer build.
# Exits non-zero when any run fails or an environment is missing (nothing skips).
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
venvs="${LIGHT_TRANSFER_VENVS:-$HOME/.cache/light_transfer/venvs}"
status=0
summary=()
# The suites run side by side, at most $jobs at once (each is mostly one Python thread): their
# output is kept in a log each and printed whole when the suite ends.
jobs="${LIGHT_TRANSFER_BLENDER_JOBS:-$(nproc)}"
logs="$(mktemp -d)"
core_cp313="$(mktemp -d)"
trap 'rm -rf "$core_cp313" "$logs"' EXIT
running=()  # "pid log name" of the suites still running
started=0

finish_one() {  # waits for the first suite of `running` to end and reports it
  local pid log name
  read -r pid log name <<<"${running[0]}"
  running=("${running[@]:1}")
  printf '\033[1m[blender tests]\033[0m %s\n' "$name" >&2
  if wait "$pid"; then summary+=("PASS $name"); else summary+=("FAIL $name"); status=1; fi
  cat "$logs/$log" >&2
}

run() {  # name, command...: starts the suite once fewer than $jobs run
  local name="$1"
  shift
  [ ${#running[@]} -lt "$jobs" ] || finish_one
  started=$((started + 1))
  "$@" >"$logs/$started.log" 2>&1 &
  running+=("$! $started.log $name")
}

if command -v blender >/dev/null; then
  run "Debian $(blender --version 2>/dev/null | head -1)" \
    blender -b --factory-startup --python-exit-code 1 --python tests/blender/run_in_blender.py \
    -- -q "$@"
else
  summary+=("FAIL Debian blender: not installed"); status=1
fi
for v in 4.5 5.0 5.3; do
  py="$venvs/bpy-$v/bin/python"
  extra=()
  if [ "$v" = 5.3 ]; then
    wheel="$(ls "$root"/build/package/repaired-cp313/light_transfer_native-*.whl 2>/dev/null | head -1)"
    if [ -z "$wheel" ]; then
      summary+=("FAIL bpy $v: no cp313 wheel of the core (run ./run.sh package)"); status=1
      continue
    fi
    python3 -m zipfile -e "$wheel" "$core_cp313"
    extra=(env PYTHONPATH="$core_cp313")
  fi
  if [ -x "$py" ]; then
    run "bpy $v venv" "${extra[@]}" "$py" -m pytest -q -p no:cacheprovider tests/blender "$@"
  else
    summary+=("FAIL bpy $v: no venv at $venvs/bpy-$v (run ./run.sh setup)"); status=1
  fi
done
while [ ${#running[@]} -gt 0 ]; do finish_one; done
# The add-on in a real window: Debian Blender under Xvfb (tests/gui), alone.
run "GUI smoke test (Xvfb, Debian Blender)" tests/gui/run_gui.sh
finish_one
printf '%s\n' "${summary[@]}" >&2
exit $status
