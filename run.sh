#!/usr/bin/env bash
# Light Transfer developer entry point.
#   ./run.sh setup   install what is missing (Debian + PyPI packages, bpy venvs) and build
#   ./run.sh demo    setup, then the demo
#   ./run.sh test    setup, then every test (C++, Python, Blender 3.4 / bpy 4.5 / bpy 5.0, lint)
#   ./run.sh build   rebuild only
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$root"
cache="${LIGHT_TRANSFER_CACHE:-$HOME/.cache/light_transfer}"
build="${LIGHT_TRANSFER_BUILD:-$root/build}"
export LIGHT_TRANSFER_VENVS="$cache/venvs"
# Worktrees and clones share ccache hits: paths are hashed relative to the checkout.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$root}"
BPY_VERSIONS=(4.5 5.0)

APT_PACKAGES=(build-essential cmake ccache clang-format libcgal-dev libopenvdb-dev libeigen3-dev
  libtbb-dev libboost-iostreams-dev libboost-graph-dev libgmp-dev libmpfr-dev libgtest-dev
  blender python3-pytest python3-numpy xvfb xdotool libembree-dev libnanoflann-dev)

log() { printf '\033[1m[run.sh]\033[0m %s\n' "$*" >&2; }

install_debian_packages() {
  local missing=()
  for p in "${APT_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return
  log "installing Debian packages: ${missing[*]}"
  local sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q "${missing[@]}"
}

install_python_packages() {
  if ! python3 -c "import numpy, pytest, pybind11, ruff" 2>/dev/null; then
    log "installing PyPI packages for $(python3 --version)"
    python3 -m pip install -q -r requirements-dev.txt
  fi
  for v in "${BPY_VERSIONS[@]}"; do
    local venv="$LIGHT_TRANSFER_VENVS/bpy-$v"
    if ! "$venv/bin/python" -c "import bpy, pytest" 2>/dev/null; then
      log "creating $venv with bpy $v (a few hundred MB)"
      python3 -m venv "$venv"
      "$venv/bin/pip" install -q "bpy==$v.*" "numpy<2" pytest
    fi
  done
}

build_native() {
  local launcher=()
  command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release \
    -Dpybind11_DIR="$(python3 -m pybind11 --cmakedir)" -DPython_EXECUTABLE="$(command -v python3)" \
    "${launcher[@]}" >/dev/null
  cmake --build "$build" -j"$(nproc)"
}

setup() {
  install_debian_packages
  install_python_packages
  build_native
}

run_tests() {
  local status=0
  log "C++ tests (GoogleTest via CTest)"
  ctest --test-dir "$build" --output-on-failure || status=1
  log "Python tests (pytest)"
  PYTHONPATH="$root/addon" python3 -m pytest -q tests/python || status=1
  log "Blender tests"
  tests/blender/run_all.sh || status=1
  log "lint (ruff, clang-format)"
  python3 -m ruff check addon tests benchmarks blend_samples || status=1
  clang-format --dry-run --Werror native/*.h native/*.cpp native/*/*.h native/*/*.cpp \
    tests/cpp/*.cpp 2>/dev/null || { log "clang-format: files need formatting"; status=1; }
  [ $status -eq 0 ] && log "all tests passed" || log "SOME TESTS FAILED"
  return $status
}

case "${1:-}" in
  setup) setup ;;
  build) build_native ;;
  test) setup; run_tests ;;
  demo) setup; scripts/demo.sh ;;
  *) sed -n '2,7p' "$0"; exit 2 ;;
esac
