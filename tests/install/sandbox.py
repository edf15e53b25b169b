"""Runs a command with the libraries a stock Blender machine lacks hidden from it.

    python3 tests/install/sandbox.py --host EXE_OR_SO [--host ...] -- COMMAND...

A private mount namespace (``unshare -m``) gets an overlay over the system library folder whose
upper layer whites out every library matching HIDDEN (Debian's OpenVDB, Imath, TBB, GMP, MPFR,
log4cplus, blosc, Boost, snappy, lz4, zstd, bz2, lzma, zlib, Embree...). Nothing on the machine
changes: the overlay lives only in that namespace, its layers in a temporary folder.

A library that the host itself links (``ldd`` of each --host file: Debian's Blender links
OpenVDB 10 and TBB; a venv's Python links zlib for its zlib module) stays: it is there on any
machine that runs that host, and hiding it would only break the host. Everything hidden and
everything kept is printed.
"""

import argparse
import fnmatch
import os
import re
import subprocess
import sys
import tempfile

LIBDIR = "/usr/lib/x86_64-linux-gnu"
HIDDEN = (
    "libopenvdb*", "libImath*", "libIex*", "libIlmThread*", "libOpenEXR*", "libtbb*",
    "libgmp*", "libmpfr*", "liblog4cplus*", "libblosc*", "libboost_*", "libsnappy*", "liblz4*",
    "libzstd*", "libbz2*", "liblzma*", "libz.so*", "libembree*", "libCGAL*", "libgomp*",
)  # fmt: skip


def needed_by(paths):
    """Real paths of the shared libraries that ldd resolves for these files."""
    out = set()
    for path in paths:
        text = subprocess.run(["ldd", path], capture_output=True, text=True).stdout
        for match in re.finditer(r"=>\s+(/\S+)", text):
            out.add(os.path.realpath(match.group(1)))
    return out


PYTHON_FILES = """
import glob, importlib.util, os, sys, sysconfig
files = [sys.executable] + glob.glob(os.path.join(sysconfig.get_config_var("DESTSHARED"), "*.so"))
spec = importlib.util.find_spec("bpy")
if spec is not None and spec.submodule_search_locations:
    files += glob.glob(os.path.join(spec.submodule_search_locations[0], "*.so"))
print("\\n".join(files))
"""


def python_host(python):
    """The interpreter, its compiled standard modules and the bpy module it may hold."""
    out = subprocess.run([python, "-c", PYTHON_FILES], check=True, capture_output=True, text=True)
    return out.stdout.split()


def hidden_names(hosts):
    keep_real = needed_by(hosts)
    hidden, kept = [], []
    for name in sorted(os.listdir(LIBDIR)):
        if not any(fnmatch.fnmatch(name, p) for p in HIDDEN):
            continue
        path = os.path.join(LIBDIR, name)
        if os.path.isdir(path):
            continue
        (kept if os.path.realpath(path) in keep_real else hidden).append(name)
    return hidden, kept


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument(
        "--host",
        action="append",
        default=[],
        help="an executable or library of the host whose needs stay visible",
    )
    parser.add_argument(
        "--python",
        action="append",
        default=[],
        help="a host interpreter: it, its compiled modules and its bpy stay served",
    )
    parser.add_argument("command", nargs=argparse.REMAINDER)
    args = parser.parse_args()
    for python in args.python:
        args.host += python_host(python)
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        parser.error("no command")
    hidden, kept = hidden_names(args.host)
    kept_names = sorted({n.split(".so")[0] for n in kept})
    print(
        f"[sandbox] hiding {len(hidden)} files of {LIBDIR} "
        f"({', '.join(sorted({n.split('.so')[0] for n in hidden}))}); "
        f"kept for the host: {', '.join(kept_names) or 'none'}",
        file=sys.stderr,
    )
    with tempfile.TemporaryDirectory(prefix="lt-sandbox-") as tmp:
        upper, work = os.path.join(tmp, "upper"), os.path.join(tmp, "work")
        os.mkdir(upper)
        os.mkdir(work)
        for name in hidden:
            os.mknod(os.path.join(upper, name), 0o600 | 0o020000, os.makedev(0, 0))  # whiteout
        probe = hidden[0] if hidden else ""
        script = (
            'set -e; mount -t overlay lt-sandbox -o "lowerdir=$1,upperdir=$2,workdir=$3" "$1"; '
            'if [ -n "$4" ] && [ -e "$1/$4" ]; then echo "[sandbox] $4 still visible" >&2; '
            'exit 97; fi; shift 4; exec "$@"'
        )
        cmd = [
            "unshare",
            "-m",
            "--propagation",
            "private",
            "sh",
            "-c",
            script,
            "sh",
            LIBDIR,
            upper,
            work,
            probe,
            *command,
        ]
        if os.geteuid() != 0:
            cmd[1:1] = ["-r"]  # a user namespace lets an unprivileged user mount the overlay
        return subprocess.run(cmd).returncode


if __name__ == "__main__":
    sys.exit(main())
