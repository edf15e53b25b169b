"""The pipeline stage by stage (issue 8): the same work as `api.transfer`, one call per stage, so a
caller can keep, ship or replace what a stage produced.  Plain data only: every algorithm is in
the native core; this module passes arrays through.

    from light_transfer import api, stages
    copies = stages.find_copies(targets, options)           # similar targets: solved once
    meshes = stages.intake(example_parts, targets, copies)  # welded, repaired (copies skipped)
    plan = stages.plan(meshes, lights, copies, options)     # parts, matches, methods
    cache = stages.PreparationCache()                       # example work, kept across calls
    solved = stages.execute(plan, options, cache=cache)     # the solved targets' lights
    result = stages.finish(solved, copies, example_parts, targets, options)
    # == api.transfer(example_parts, lights, targets, options), bit for bit (lights, sources)

Sharding (what a Dask or process pool does): `stages.select(plan, [target indices])` gives the
plan of some targets; `execute` each shard anywhere, `stages.merge([...])` the results in target
order, then `finish`.  The merged lights equal those of one `execute` on the whole plan.

What pickles (for shipping to another process): `Intake`, `TargetCopies`, `TransferPlan` (also
through `plan.state()` / `TransferPlan.from_state`, a dict of numpy arrays, lists and numbers),
`TransferOptions` and the dicts `execute` and `merge` return.  A `PreparationCache` does not: it
holds native example preparations of one process (keyed by example part and voxel step, so keep
one only for one example, one set of options); `report["preparations"]` counts what a call built.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

from . import api
from ._native_loader import native

__all__ = [
    "Intake",
    "TargetCopies",
    "TransferPlan",
    "PreparationCache",
    "intake",
    "find_copies",
    "plan",
    "select",
    "execute",
    "merge",
    "finish",
]

TargetCopies = native().TargetCopies
TransferPlan = native().TransferPlan
PreparationCache = native().PreparationCache

@dataclasses.dataclass
class Intake:
    """Example meshes and targets after intake: lists of (vertices (n, 3), faces (m, 3))."""

    examples: list
    targets: list


def _options(options):
    return api._parameters(api.TransferOptions() if options is None else options)


def find_copies(
    targets: Sequence[api.Mesh], options: api.TransferOptions | None = None, progress=None
) -> TargetCopies:
    """Which targets are copies of an earlier one up to a similarity, on the meshes as given
    (solved once, lights mapped; none when options.reuse_copies is False).  progress(fraction,
    stage) as in api.transfer (stage "finding copies"); False cancels with Cancelled."""
    targets = api._mesh_list(targets, "targets")
    arrays = [api._mesh_arrays(m, f"target {i}") for i, m in enumerate(targets)]
    return native().find_target_copies(arrays, _options(options), progress)


def intake(
    example_parts: Sequence[api.Mesh],
    targets: Sequence[api.Mesh],
    copies: TargetCopies | None = None,
    progress: Callable[[float, str], bool | None] | None = None,
) -> Intake:
    """Stage 0: every example mesh and every solved target welded and repaired (ValueError
    naming a bad mesh); copies are left empty, nothing reads them.  progress as in plan()."""
    example_parts = api._mesh_list(example_parts, "example_parts")
    targets = api._mesh_list(targets, "targets")
    examples = [api._mesh_arrays(m, f"example part {i}") for i, m in enumerate(example_parts)]
    arrays = [api._mesh_arrays(m, f"target {i}") for i, m in enumerate(targets)]
    e, t = native().intake_transfer_meshes(examples, arrays, copies, progress)
    return Intake(list(e), list(t))


def plan(
    meshes: Intake,
    lights: api.Lights,
    copies: TargetCopies,
    options: api.TransferOptions | None = None,
    progress: Callable[[float, str], bool | None] | None = None,
) -> TransferPlan:
    """Stages 1-4: parts of the example and of the targets to solve, the example's lights per
    part, descriptors and matches, the layout method of every example part."""
    positions, colors, energies, radii = api._light_arrays(lights)
    return native().plan_transfer(
        meshes.examples, positions, colors, energies, radii, meshes.targets, copies,
        _options(options), progress
    )


def select(whole: TransferPlan, targets: Sequence[int]) -> TransferPlan:
    """The plan of some targets only (a shard): their parts and matches, the example side whole."""
    return native().select_targets(whole, [int(t) for t in targets])


def execute(
    shard: TransferPlan,
    options: api.TransferOptions | None = None,
    cache: PreparationCache | None = None,
    progress: Callable[[float, str], bool | None] | None = None,
) -> dict:
    """Stages 5-7: example preparations (from `cache` where it holds them, stored there), every
    pair placed and refined, cross-part merge.  A dict of numpy arrays (positions, colors,
    energies, radii, target, example_part, method, source_a, source_b, blend) and `report`."""
    return native().execute_plan(shard, _options(options), cache, progress)


def merge(results: Sequence[dict]) -> dict:
    """execute results of disjoint shards, concatenated in the order given."""
    return native().merge_results(list(results))


def finish(
    solved: dict,
    copies: TargetCopies,
    example_parts: Sequence[api.Mesh],
    targets: Sequence[api.Mesh],
    options: api.TransferOptions | None = None,
) -> api.TransferResult:
    """Every target's lights (copies mapped from their source) as api.transfer returns them."""
    out = native().expand_copies(solved, copies)
    out["report"]["solved_targets"] = sum(1 for s in copies.solve if s)
    return api._result(out, example_parts, targets,
                       api.TransferOptions() if options is None else options)
