"""Command line: ``python3 -m light_transfer COMMAND ...`` (argparse, one module per command)."""

import argparse
import importlib
import os
import re
import sys

# Each command module defines add_arguments(parser) and run(args) -> exit code.
COMMANDS = {
    "segment": "segment faces into parts by the Shape Diameter Function",
    "voxelize": "voxelize a mesh's surface shell and print voxel counts and seconds",
    "transfer": "transfer an example's lights onto target meshes",
}


_NEGATIVE_NUMBER = re.compile(r"^-\.?\d|^-(inf|infinity|nan)$", re.IGNORECASE)  # as Python 3.13


class UsageError(Exception):
    """A bad argument or unreadable input: one line on stderr and exit code 2."""


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line on stderr and exit code 2 (the usage
    is in --help).  Any word that starts as a negative number does ("-1e-06", "-0x1", "-inf") is
    a value, as "-1" and "-0.5" are to argparse 3.11 (it said "expected one argument")."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {' '.join(str(message).split())}\n")


def ranged(name, stage=None):
    """An argparse type for option `name` that parses a number and checks it against the core's
    table of ranges (api.PARAMETER_RANGES): "--threads 100000" is refused, not clamped."""
    from .api import PARAMETER_RANGES, check_option

    spec = PARAMETER_RANGES[name]
    kind = int if spec["type"] == "int" else float

    def parse(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected {'an integer' if kind is int else 'a number'}, got {text!r}") from None
        try:
            return check_option(name, value, stage or name)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"must be in {spec['text']} (got {text})") from None

    parse.__name__ = kind.__name__  # argparse names the type in its messages
    return parse


def check_output(option, path, inputs=()):
    """Raises UsageError unless `path` can be written as the file of `option`, before any work:
    a file name (not empty, not a folder) in an existing folder, and none of `inputs` ((option,
    path) pairs; "--out" onto the target mesh wrote over the user's file)."""
    if not path or path.endswith(("/", os.sep)) or os.path.isdir(path):
        raise UsageError(f"{option} {path!r}: give a file name, not a folder")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise UsageError(f"{option} {path}: no such folder {folder}")
    if not os.access(path if os.path.exists(path) else folder, os.W_OK):  # failed after the run
        raise UsageError(f"{option} {path}: permission denied")
    for other, given in inputs:
        if given and _same_file(path, given):
            raise UsageError(f"{option} {path} is also {other}: it would be overwritten")


def _same_file(a, b):
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:  # either is missing: not the same existing file
        return False


def build_parser():
    parser = OneLineParser(prog="python3 -m light_transfer", description=__doc__)
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, help_text in COMMANDS.items():
        module = _command_module(name)
        command_parser = sub.add_parser(name, help=help_text, description=help_text)
        if module is not None:
            module.add_arguments(command_parser)
        command_parser.set_defaults(_module=module, _name=name)
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    if args._module is None:
        parser.error(f"command {args._name!r} is not available in this build")
    try:
        return args._module.run(args)
    except (UsageError, ValueError, OSError) as error:
        print(f"light_transfer {args._name}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # Ctrl-C: one line, the shell's code for SIGINT
        print(f"light_transfer {args._name}: cancelled", file=sys.stderr)
        return 130


def _command_module(name):
    try:
        return importlib.import_module(f"{__package__}.commands.{name}")
    except ModuleNotFoundError as error:
        if error.name == f"{__package__}.commands.{name}":
            return None
        raise


def _version():
    from . import __version__

    return f"light_transfer {__version__}"
