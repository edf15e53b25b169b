#!/usr/bin/env bash
# Build CPython 3.13 from Debian trixie's source package into the cache (idempotent).
#   scripts/build_python313.sh        prints the prefix, e.g. ~/.cache/light_transfer/python3.13
# Debian 12 has no Python 3.13; Blender 5.1-5.3 embed 3.13, so the cp313 wheel and the bpy 5.3
# tests need one. Plain ./configure && make (no PGO): 25 min at load average 15 on 2 cores.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cache="${LIGHT_TRANSFER_CACHE:-$HOME/.cache/light_transfer}"
prefix="$cache/python3.13"
# The standard modules the venvs and the wheel build need (a build without their -dev headers
# silently leaves them out).
complete() { "$prefix/bin/python3.13" -c "import ssl, ctypes, sqlite3, lzma, bz2, zlib, readline, venv"; }
if [ -x "$prefix/bin/python3.13" ] && complete 2>/dev/null; then
  echo "$prefix"; exit 0
fi
. "$here/apt_source.sh"
work="$cache/src/python3.13"
rm -rf "$work"; mkdir -p "$work"; cd "$work"
apt_private_source "$cache/apt-trixie" \
  "deb-src [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] http://deb.debian.org/debian trixie main" \
  python3.13
# The upstream tarball's folder: Python-3.13.N (older .orig tarballs: python3.13-3.13.N).
src="$(find . -mindepth 2 -maxdepth 2 -name configure -printf '%h\n' | head -1)"
[ -n "$src" ] || { echo "build_python313.sh: no configure script in the python3.13 source" >&2; exit 1; }
cd "$src"
start=$(date +%s)
mkdir -p build && cd build
../configure --prefix="$prefix" >configure.log 2>&1 || { tail -30 configure.log >&2; exit 1; }
nice -n 10 make -j2 >make.log 2>&1 || { tail -30 make.log >&2; exit 1; }
make install >install.log 2>&1 || { tail -30 install.log >&2; exit 1; }
echo "python3.13 built in $(( $(date +%s) - start )) s" >&2
complete
echo "$prefix"
