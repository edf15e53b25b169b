"""Light Transfer on a Dask cluster (the ``distributed`` package): the one-machine result, byte
for byte, from many machines.  Orchestration only; every shard is one
:func:`light_transfer.api.transfer` call on a worker.

    from light_transfer import distributed
    client = distributed.connect("tcp://farm-scheduler:8786")      # clear error if unreachable
    result = distributed.transfer(example_parts, lights, targets, options, client=client)

Why the lights are those of one machine: a target's lights depend only on the example, the
options (the seed included: every stage is seeded with the run's seed, never with a target's
index) and that target, with one exception: with ``reuse_copies`` a target that is a rigid copy
of an earlier one gets that one's lights moved.  So the targets are grouped by congruence class
(the same intake and ``find_congruent_meshes`` the core runs), a class is never split, every
shard keeps its targets in input order, and the shards' lights are put back in target order.

What runs where: the example (meshes and lights) is one task in the graph, computed once and
fetched by the other workers from a peer (so it survives a lost worker: the scheduler can
recompute it); each shard's targets travel with its task.  The example's preparations (its
intake, SDF and voxel shells) are rebuilt by every shard: see the README's "Distributed (Dask)"
for what that costs.  A worker that dies mid-run loses nothing: the scheduler reruns its shards
elsewhere (up to ``distributed.scheduler.allowed-failures`` times, default 3).  Cancelling
(progress returns False) sets a cluster-wide ``Event`` that the running shards check between
chunks of work, and cancels the shards not yet started.

Workers need this package and its compiled core importable (``pip install`` the wheel, or
``PYTHONPATH`` at a checkout's ``addon/``) and ``distributed`` at the client's version.
"""

from __future__ import annotations

import asyncio
import dataclasses
import os
import re
import socket
import sys
import threading
import time
import uuid
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from . import api
from .api import Lights, Mesh, TransferOptions, TransferResult

__all__ = [
    "REQUIREMENT",
    "DEFAULT_CONNECT_TIMEOUT",
    "connect",
    "group_targets",
    "make_shards",
    "transfer",
    "add_arguments",
    "client_from_args",
]

#: The tested version of Dask's distributed scheduler (client, scheduler and workers alike).
REQUIREMENT = "distributed==2026.11.0"

#: Seconds connect() waits for a scheduler before the clear error.
DEFAULT_CONNECT_TIMEOUT = 10.0

#: Seconds transfer() waits for the first worker to join the scheduler.
DEFAULT_WORKER_TIMEOUT = 60.0


def _dask():
    """The ``distributed`` package, or an ImportError saying how to install it here."""
    try:
        import distributed
    except ImportError as error:
        version = f"{sys.version_info[0]}.{sys.version_info[1]}"
        if "bpy" in sys.modules:  # Blender's sys.executable may name another interpreter
            how = (f"install it into Blender's Python {sys.version.split()[0]}: python{version} "
                   f"-m pip install --target BLENDER_USER_SCRIPTS/addons/modules '{REQUIREMENT}'")
        else:
            how = f"{sys.executable} -m pip install '{REQUIREMENT}'"
        raise ImportError(
            f"light_transfer.distributed needs Dask's distributed package: {how} (see the "
            f"README, Distributed (Dask))"
        ) from error
    return distributed


def connect(address: str, timeout: float = DEFAULT_CONNECT_TIMEOUT):
    """A Client of the scheduler at `address` (``tcp://host:8786``).  Raises ConnectionError
    naming the address when no scheduler answers within `timeout` seconds, before any work."""
    dd = _dask()
    try:
        _probe(dd, address, timeout)
        return dd.Client(address, timeout=timeout, set_as_default=False)
    except Exception as error:  # refused, timed out, a bad address, not a Dask scheduler
        text = " ".join(str(error).split()) or type(error).__name__
        raise ConnectionError(
            f"dask scheduler {address}: not reachable within {timeout:g} s ({text})"
        ) from None


def _probe(dd, address, timeout):
    """Fails fast on a TCP address where nothing listens (a refused connection is immediate; a
    Client would retry until its timeout) or where something that is not a Dask server does (a
    Client would fail, then time out again in its destructor)."""
    from distributed.comm.addressing import parse_address, parse_host_port

    scheme, location = parse_address(str(address))
    if scheme in ("tcp", "tls"):
        host, port = parse_host_port(location)
        socket.create_connection((host.strip("[]"), port), timeout=timeout).close()
    try:
        asyncio.get_running_loop()
        return  # inside an event loop (a notebook): the Client's own checks only
    except RuntimeError:
        pass

    async def handshake():  # something listens: is it a Dask server?  (Dask's own connect
        # waits for the server's half of the handshake without a timeout.)
        comm = await asyncio.wait_for(dd.comm.connect(address, timeout=timeout), timeout)
        await comm.close()

    try:
        asyncio.run(handshake())
    except TimeoutError:
        raise OSError("it accepted the connection but did not answer as a Dask scheduler") from None
    except OSError:
        raise
    except Exception as error:
        raise OSError(f"it answered, but not as a Dask scheduler: {error}") from None


def group_targets(targets: Sequence[Mesh], options: TransferOptions | None = None):
    """The targets that must share a shard: lists of target indices, in order of their first
    member.  With reuse_copies every congruence class the core would find (intake, then
    find_congruent_meshes) is one group; without it every target is its own group.  Returns
    (groups, costs) with costs[g] the group's estimated work (faces of the members the core
    solves itself).  Raises ValueError naming the target for a mesh the intake rejects."""
    from ._native_loader import native

    options = TransferOptions() if options is None else options
    arrays = [api._mesh_arrays(m, f"target {i}") for i, m in enumerate(targets)]

    def intake(i):
        try:
            out = native().intake_mesh(*arrays[i])  # releases the GIL: threads run in parallel
        except ValueError as error:
            raise ValueError(f"transfer: target {i}: {error}") from None
        return out["V"], out["F"]

    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        meshes = list(pool.map(intake, range(len(arrays))))  # the first failure in index order
    faces = [len(F) for _, F in meshes]
    if not options.reuse_copies or len(meshes) < 2:
        return [[i] for i in range(len(meshes))], [float(f) for f in faces]
    found = native().find_congruent_meshes(meshes)
    members: dict[int, list[int]] = {}
    for i, c in enumerate(found):
        members.setdefault(int(c["representative"]), []).append(i)
    groups, costs = [], []
    for rep, group in members.items():
        scales: list[float] = []
        for i in group:  # the core solves one member per distinct scale, moves the others
            s = float(found[i]["scale"])
            if not any(abs(s / t - 1.0) <= 1e-6 for t in scales):
                scales.append(s)
        groups.append(group)
        costs.append(faces[rep] * (len(scales) + 0.01 * (len(group) - len(scales))))
    return groups, costs


def make_shards(groups, costs, shards: int):
    """Splits groups into at most `shards` lists of target indices (each sorted), balancing the
    estimated costs (longest first onto the least loaded shard; deterministic)."""
    shards = max(1, min(int(shards), len(groups)))
    load = [0.0] * shards
    out: list[list[int]] = [[] for _ in range(shards)]
    for g in sorted(range(len(groups)), key=lambda g: (-costs[g], groups[g][0])):
        s = min(range(shards), key=lambda s: (load[s], s))
        load[s] += costs[g]
        out[s].extend(groups[g])
    return [sorted(s) for s in out if s]


def _example_bundle(parts, lights):
    """The example as one task's result: computed once, then fetched by workers from a peer."""
    return parts, lights


def _run_shard(example, targets, options, run_id, shard, interval, indices=None):
    """On a worker: one api.transfer on the shard's targets.  Reports (fraction, stage) to the
    run's event topic at most every `interval` seconds (not at all for interval None; "target k"
    in a stage is renamed to the run's index, indices[k]) and stops when the run's cancel Event
    is set.  Returns the TransferResult, or None when cancelled."""
    dd = _dask()

    def rename(stage):
        if indices is None:
            return stage
        return re.sub(r"\btarget (\d+)", lambda m: f"target {indices[int(m.group(1))]}", stage)

    parts, lights = example
    callback = None
    if interval is not None:
        worker = dd.get_worker()
        cancel = dd.Event(run_id + "-cancel")
        last = [-1e9]

        def callback(fraction, stage):
            now = time.monotonic()
            if now - last[0] < interval:
                return True
            last[0] = now
            if cancel.is_set():
                return False
            worker.log_event(run_id, {"shard": shard, "fraction": float(fraction),
                                      "stage": rename(str(stage))})
            return True

    try:
        return api.transfer(parts, lights, targets, options, callback)
    except api.Cancelled:
        return None


def _noop(x):
    return x


def transfer(
    example_parts: Sequence[Mesh],
    lights: Lights,
    targets: Sequence[Mesh],
    options: TransferOptions | None = None,
    progress: Callable[[float, str], bool | None] | None = None,
    *,
    client,
    shards: int | None = None,
    worker_progress: bool = True,
    progress_interval: float = 0.5,
    worker_timeout: float = DEFAULT_WORKER_TIMEOUT,
) -> TransferResult:
    """api.transfer on a Dask cluster: the same TransferResult (the same lights in the same
    order; OUT.json byte-identical) whatever the number of workers or shards.

    client: a ``distributed.Client``.  shards: how many tasks (default twice the workers; never
    more than the groups of group_targets).  progress(fraction, stage) is called from this
    thread: with the workers' own progress (worker_progress, at most every progress_interval
    seconds per shard, through the scheduler's event log) and on every finished shard; returning
    False cancels the cluster's tasks and raises light_transfer.Cancelled.  The report is the
    shards' reports joined (per-stage timings summed over shards, target rows in target order)
    with report["distributed"]: shards, their targets, workers and seconds.
    Raises ValueError for bad input (before any work), ConnectionError when the client is not
    connected or no worker joins within worker_timeout, RuntimeError when the cluster lost a
    shard for good (e.g. it killed every worker it ran on, KilledWorker).
    """
    dd = _dask()
    start = time.perf_counter()
    options = TransferOptions() if options is None else options
    if not isinstance(options, TransferOptions):
        raise ValueError("transfer: options must be a TransferOptions")
    api._parameters(options)  # validates every option
    if not example_parts:
        raise ValueError("transfer: no example parts")
    if not targets:
        raise ValueError("transfer: no targets")
    example = [
        Mesh(*api._mesh_arrays(m, f"example part {i}"), name=getattr(m, "name", ""))
        for i, m in enumerate(example_parts)
    ]
    lights = Lights(*api._light_arrays(lights))
    targets = [
        Mesh(*api._mesh_arrays(m, f"target {i}"), name=getattr(m, "name", ""))
        for i, m in enumerate(targets)
    ]
    if progress_interval is not None and not progress_interval >= 0.0:
        raise ValueError("transfer: progress_interval must be >= 0")
    if getattr(client, "status", None) != "running":
        raise ConnectionError(
            f"transfer: the dask client is not connected (status {getattr(client, 'status', None)})"
        )
    _tell(progress, 0.0, "sharding targets")
    groups, costs = group_targets(targets, options)
    try:
        client.wait_for_workers(1, timeout=worker_timeout)
    except (TimeoutError, OSError) as error:
        raise ConnectionError(
            f"transfer: no dask worker joined {client.scheduler.address} within "
            f"{worker_timeout:g} s ({type(error).__name__})"
        ) from None
    workers = len(client.scheduler_info(n_workers=-1)["workers"]) or 1
    plan = make_shards(groups, costs, shards if shards else 2 * workers)
    t_sharding = time.perf_counter() - start

    run_id = f"light-transfer-{uuid.uuid4().hex}"
    state = _RunState(plan, costs_of=_shard_costs(plan, groups, costs))
    interval = progress_interval if worker_progress else None
    if interval is not None:
        client.subscribe_topic(run_id, state.on_event)
    example_future = client.submit(_example_bundle, example, lights, key=run_id + "-example")
    futures = [
        client.submit(
            _run_shard, example_future, [targets[i] for i in shard], options, run_id, s,
            interval, shard, key=f"{run_id}-shard-{s}",
        )
        for s, shard in enumerate(plan)
    ]
    results: dict[int, TransferResult] = {}
    try:
        while len(results) < len(futures):
            for s, future in enumerate(futures):
                if s in results or not future.done():
                    continue
                results[s] = _shard_result(future, s, plan[s])
                state.finished(s)
            fraction, stage = state.overall()
            if _tell(progress, fraction, stage) is False:
                _cancel(dd, client, run_id, futures)
                raise api.Cancelled("cancelled")
            if len(results) < len(futures):
                time.sleep(0.05)
    except BaseException:
        client.cancel(futures + [example_future], force=True)
        raise
    finally:
        if interval is not None:
            client.unsubscribe_topic(run_id)
    shard_workers = _who_ran(client, futures)
    client.cancel(futures + [example_future])
    merged = _merge(plan, [results[s] for s in range(len(plan))], targets, options)
    merged.report["seconds"] = time.perf_counter() - start
    merged.report["distributed"] = {
        "scheduler": client.scheduler.address,
        "workers": workers,
        "shards": len(plan),
        "shard_targets": plan,
        "shard_seconds": [results[s].report["seconds"] for s in range(len(plan))],
        "shard_workers": shard_workers,
        "sharding_seconds": t_sharding,
    }
    _tell(progress, 1.0, "done")
    return merged


def _tell(progress, fraction, stage):
    return None if progress is None else progress(float(fraction), str(stage))


def _shard_costs(plan, groups, costs):
    cost_of = {}
    for group, cost in zip(groups, costs, strict=True):
        for i in group:
            cost_of[i] = cost / len(group)
    return [sum(cost_of[i] for i in shard) for shard in plan]


class _RunState:
    """Per-shard progress, from the workers' events (event-loop thread) and finished shards."""

    def __init__(self, plan, costs_of):
        total = sum(costs_of) or 1.0
        self.weights = [c / total for c in costs_of]
        self.fraction = [0.0] * len(plan)
        self.stage = "waiting for workers"
        self.lock = threading.Lock()

    def on_event(self, event):
        _, msg = event
        with self.lock:
            s = int(msg["shard"])
            self.fraction[s] = max(self.fraction[s], min(1.0, float(msg["fraction"])))
            self.stage = f"shard {s}: {msg['stage']}"

    def finished(self, s):
        with self.lock:
            self.fraction[s] = 1.0
            done = sum(f == 1.0 for f in self.fraction)
            self.stage = f"{done} of {len(self.fraction)} shards done"

    def overall(self):
        with self.lock:
            f = sum(w * x for w, x in zip(self.weights, self.fraction, strict=True))
            return min(f, 0.999), self.stage


def _shard_result(future, s, shard):
    """A finished shard's TransferResult, or its error naming the shard."""
    if future.status == "error":
        error = future.exception()
        where = f"dask shard {s} (targets {_span(shard)})"
        if type(error).__name__ == "KilledWorker":
            raise RuntimeError(f"transfer: {where} killed every worker it ran on: {error}")
        if isinstance(error, (ValueError, RuntimeError, MemoryError)):
            raise type(error)(f"{error} [{where}]") from error
        raise error
    if future.status == "cancelled":
        raise RuntimeError(f"transfer: the cluster dropped dask shard {s} (scheduler lost?)")
    result = future.result()
    if result is None:
        raise api.Cancelled("cancelled")
    return result


def _span(shard):
    return ", ".join(map(str, shard)) if len(shard) <= 6 else f"{shard[0]}..{shard[-1]}"


def _cancel(dd, client, run_id, futures):
    """Stops the running shards (they poll the Event) and drops the queued ones."""
    try:
        dd.Event(run_id + "-cancel", client=client).set()
    finally:
        client.cancel(futures, force=True)


def _who_ran(client, futures):
    try:
        where = client.who_has(futures)
        return [sorted(where.get(f.key, ())) for f in futures]
    except Exception:  # only a report detail
        return []


def _merge(plan, results, targets, options) -> TransferResult:
    """The shards' results as one run's: lights and target rows in global target order."""
    global_target = np.concatenate(
        [np.asarray(shard, dtype=np.int64)[np.asarray(r.target, dtype=np.int64)]
         for shard, r in zip(plan, results, strict=True)]
    )
    order = np.argsort(global_target, kind="stable")

    def cat(get, dtype=None):
        arrays = [np.asarray(get(r)) for r in results]
        if dtype is not None:
            arrays = [a.astype(dtype, copy=False) for a in arrays]
        return np.concatenate(arrays)[order]

    methods = [m for r in results for m in r.method]
    rows = []
    for shard, r in zip(plan, results, strict=True):
        for row in r.report["target_parts"]:
            row = dict(row)
            row["target"] = shard[row["target"]]
            if row.get("copy_of") is not None:
                row["copy_of"] = shard[row["copy_of"]]
            rows.append(row)
    rows.sort(key=lambda row: row["target"])  # stable: a target's parts keep their order
    timings: dict[str, float] = {}
    for r in results:
        for stage, seconds in r.report["timings"].items():
            timings[stage] = timings.get(stage, 0.0) + seconds
    first = results[0].report
    report = {
        "example_parts": first["example_parts"],
        "target_parts": rows,
        "timings": timings,
        "threads": max(r.report["threads"] for r in results),
        "solved_targets": sum(r.report["solved_targets"] for r in results),
        "preparations": sum(r.report["preparations"] for r in results),
        "peak_voxels": max(r.report["peak_voxels"] for r in results),
        "options": dataclasses.asdict(options),
    }
    first_dtype = results[0].target.dtype
    return TransferResult(
        lights=Lights(
            cat(lambda r: r.lights.positions), cat(lambda r: r.lights.colors),
            cat(lambda r: r.lights.energies), cat(lambda r: r.lights.radii),
        ),
        target=global_target[order].astype(first_dtype),
        example_part=cat(lambda r: r.example_part),
        method=[methods[i] for i in order],
        report=report,
        source_a=cat(lambda r: r.source_a),
        source_b=cat(lambda r: r.source_b),
        blend=cat(lambda r: r.blend),
    )


# Front ends (the transfer command and headless.py) share these.


def add_arguments(parser):
    """--dask-scheduler ADDRESS, --dask-shards N and --dask-timeout SECONDS."""
    parser.add_argument(
        "--dask-scheduler", metavar="ADDRESS",
        help="run on the Dask cluster of this scheduler (tcp://host:8786); the workers need "
        "light_transfer installed (same OUT.json as one machine)")
    parser.add_argument(
        "--dask-shards", type=int, metavar="N",
        help="tasks to split the targets into (default: twice the workers)")
    parser.add_argument(
        "--dask-timeout", type=float, default=DEFAULT_CONNECT_TIMEOUT, metavar="SECONDS",
        help="give up on an unreachable scheduler after this long (default: %(default)s)")


def client_from_args(args):
    """The connected Client of --dask-scheduler, or None without it (ConnectionError when the
    scheduler does not answer; ValueError for a bad --dask-shards)."""
    # Checked with or without a scheduler (--dask-shards 0 alone was silently ignored).
    if getattr(args, "dask_shards", None) is not None and args.dask_shards < 1:
        raise ValueError(f"--dask-shards must be >= 1 (got {args.dask_shards})")
    if not getattr(args, "dask_timeout", 1.0) > 0:
        raise ValueError(f"--dask-timeout must be > 0 (got {args.dask_timeout})")
    if not getattr(args, "dask_scheduler", None):
        return None
    try:
        return connect(args.dask_scheduler, timeout=args.dask_timeout)
    except ImportError as error:  # a front end's one-line error, not a traceback
        raise OSError(f"--dask-scheduler: {error}") from None
