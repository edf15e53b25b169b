"""``segment MESH --out LABELS.txt``: one part label per input face, one per line (.seg)."""

import pathlib

from ..cli import UsageError, check_output, ranged


def add_arguments(parser):
    from ..segmentation import DEFAULTS

    parser.add_argument("mesh", help="mesh file (OBJ, OFF, PLY, STL, ...)")
    parser.add_argument("--out", required=True, help="labels file to write (one int per face)")
    parser.add_argument(
        "--clusters", type=ranged("clusters", "segmentation"), default=DEFAULTS["clusters"],
        help="SDF soft clusters k [1, 20] (default %(default)s)"
    )
    parser.add_argument(
        "--smoothing",
        type=ranged("smoothing", "segmentation"),
        default=DEFAULTS["smoothing"],
        help="graph-cut smoothing lambda [0, 1] (default %(default)s)",
    )
    parser.add_argument(
        "--min-part-area",
        type=ranged("min_part_area", "segmentation"),
        default=DEFAULTS["min_part_area"],
        help="parts below this share of the area merge into a neighbour [0, 0.5)",
    )


def run(args) -> int:
    from ..segmentation import segment_mesh_file

    path = pathlib.Path(args.mesh)
    if not path.is_file():
        raise UsageError(f"no such mesh file: '{path}'")
    check_output("--out", args.out, [("the mesh", args.mesh)])  # labels over the mesh
    labels = segment_mesh_file(
        path,
        clusters=args.clusters,
        smoothing=args.smoothing,
        min_part_area=args.min_part_area,
    )
    out = pathlib.Path(args.out)
    out.write_text("".join(f"{int(label)}\n" for label in labels))
    print(f"{len(labels)} faces, {int(labels.max()) + 1 if len(labels) else 0} parts -> {out}")
    return 0
