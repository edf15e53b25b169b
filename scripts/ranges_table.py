"""Renders the table of parameter ranges (native/parameter_ranges.h, exported as
light_transfer.api.PARAMETER_RANGES) as the Markdown table of README "Limits".

    PYTHONPATH=addon python3 scripts/ranges_table.py            # prints the table
    PYTHONPATH=addon python3 scripts/ranges_table.py --write    # replaces it in README.md

tests/python/test_hostile_inputs.py checks that README.md holds exactly this table.
"""

import argparse
import pathlib
import sys

BEGIN = "<!-- ranges table: scripts/ranges_table.py -->"
END = "<!-- end of ranges table -->"
README = pathlib.Path(__file__).resolve().parents[1] / "README.md"


def table():
    from light_transfer.api import PARAMETER_RANGES

    rows = ["| parameter | of | accepted | type | why |", "| --- | --- | --- | --- | --- |"]
    for name, spec in PARAMETER_RANGES.items():
        rows.append(f"| `{name}` | {spec['stage']} | {spec['text']} | {spec['type']} "
                    f"| {spec['why']} |")
    return "\n".join(rows)


def block():
    return f"{BEGIN}\n{table()}\n{END}"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="replace the table in README.md")
    args = parser.parse_args(argv)
    if not args.write:
        print(table())
        return 0
    text = README.read_text()
    start, end = text.index(BEGIN), text.index(END) + len(END)
    README.write_text(text[:start] + block() + text[end:])
    return 0


if __name__ == "__main__":
    sys.exit(main())
