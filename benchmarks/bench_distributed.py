"""Distributed transfer (issue 12): one Dask worker against two on this machine, the per-task
overhead, and the figures behind an estimate for a 100-worker farm.

    PYTHONPATH=addon python3 benchmarks/bench_distributed.py [--buildings 16] [--threads 1]

The city is bench_pipeline's: distinct towers of about 2,300 triangles (no two congruent, so
every one is solved) lit from one example tower (180 window lights, synthesis).  Everything runs
on loopback (LocalCluster, worker processes with one thread each, dashboard off); each worker's
core gets --threads threads (1: one core per worker, so 1 against 2 workers is a scaling
measurement).  Printed, each beside the load average (the machine is shared):

- one machine: api.transfer in this process (the baseline, same --threads); every figure is
  the median of --repeat runs;
- 1 and 2 workers: wall seconds of distributed.transfer (default shards: 2 per worker), the
  ratio against the baseline, the CPU seconds of each worker process (on a loaded machine the
  wall clock mostly measures the other users; the busiest worker's CPU seconds against the
  one-machine run's is the speed-up an idle machine would see) and that OUT.json is
  byte-identical;
- worker progress (events through the scheduler) on and off: its cost;
- per-task overhead: a no-op task's round trip (one at a time, and 200 at once);
- per-shard fixed cost: what every shard repeats (the example's intake, SDF and preparations,
  rebuilt per shard: there is no shared preparation yet) = T(1 target) - marginal per target,
  in CPU seconds (the wall clock of a short run on a loaded machine is noise);
- client-side sharding (intake + congruence of every target) per target.
"""

import argparse
import os
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from bench_pipeline import city, tower, window_lights  # noqa: E402
from light_transfer import api, lights_json  # noqa: E402
from light_transfer import distributed as ltd  # noqa: E402


def load():
    one, five, fifteen = os.getloadavg()
    return f"load {one:.1f} {five:.1f} {fifteen:.1f}"


def scene(buildings):
    V, F = tower()
    P = window_lights()
    k = len(P)
    lights = api.Lights(P, np.tile([1.0, 0.85, 0.6], (k, 1)), np.full(k, 20.0), np.full(k, 0.05))
    targets = [api.Mesh(v, f, f"tower {i}") for i, (v, f) in enumerate(city(buildings, False))]
    return [api.Mesh(V, F, "example")], lights, targets


def out_bytes(result):
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "out.json")
        lights_json.write_result(path, result)
        with open(path, "rb") as f:
            return f.read()


def timed(fn, repeat=1):
    """Median wall seconds of `repeat` calls, and the last value."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times)), value


def cpu_seconds(fn, repeat):
    """Median CPU seconds of this process (every thread) over `repeat` calls."""
    times = []
    for _ in range(repeat):
        t = time.process_time()
        fn()
        times.append(time.process_time() - t)
    return float(np.median(times))


def worker_cpu(pids):
    """CPU seconds (user + system) used so far by each worker process."""
    import psutil

    out = []
    for pid in pids.values():
        times = psutil.Process(pid).cpu_times()
        out.append(times.user + times.system)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--buildings", type=int, default=16)
    parser.add_argument("--threads", type=int, default=1, help="core threads per worker")
    parser.add_argument("--resolution", type=int, default=48)
    parser.add_argument("--repeat", type=int, default=3, help="runs per figure (median)")
    args = parser.parse_args()
    import distributed

    example, lights, targets = scene(args.buildings)
    options = api.TransferOptions(threads=args.threads, resolution=args.resolution)
    triangles = sum(len(t.faces) for t in targets)
    print(f"city: {len(targets)} distinct towers, {triangles} triangles, {len(lights)} example "
          f"lights, resolution {args.resolution}, {args.threads} core thread(s) per worker; "
          f"{os.cpu_count()} cores; {load()}")

    cpu = time.process_time()
    t_one, one = timed(lambda: api.transfer(example, lights, targets, options), args.repeat)
    cpu_one = (time.process_time() - cpu) / args.repeat
    expected = out_bytes(one)
    print(f"one machine (api.transfer): {t_one:7.2f} s  CPU {cpu_one:.2f} s  {len(one.lights)} "
          f"lights  [{load()}]")

    c_group = cpu_seconds(lambda: ltd.group_targets(targets, options), args.repeat)
    t_group, _ = timed(lambda: ltd.group_targets(targets, options), args.repeat)
    print(f"client-side sharding (intake + congruence): {t_group:.3f} s wall, {c_group:.3f} CPU s "
          f"= {1e3 * c_group / len(targets):.2f} CPU ms per target")

    k = min(8, len(targets))
    t1 = cpu_seconds(lambda: api.transfer(example, lights, targets[:1], options), args.repeat)
    tk = cpu_seconds(lambda: api.transfer(example, lights, targets[:k], options), args.repeat)
    marginal = (tk - t1) / (k - 1)
    print(f"per-shard fixed cost (CPU seconds): T(1 target) {t1:.2f} s, T({k}) {tk:.2f} s -> "
          f"marginal {marginal:.3f} s per target, fixed {t1 - marginal:.3f} s per shard  "
          f"[{load()}]")

    env_path = os.environ.get("PYTHONPATH", "")
    addon = os.path.join(os.path.dirname(HERE), "addon")
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (addon, env_path) if p)
    rows = {}
    for workers in (1, 2):
        with distributed.LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
            dashboard_address=None, silence_logs=40,
        ) as cluster, distributed.Client(cluster, set_as_default=False) as client:
            ltd.transfer(example, lights, targets[:1], options, client=client)  # warm the workers
            pids = client.run(os.getpid)
            before = worker_cpu(pids)
            time.sleep(5)
            idle = [(a - b) / 5 for a, b in zip(worker_cpu(pids), before, strict=True)]
            print(f"{workers} worker(s) idle: {' + '.join(f'{100 * i:.1f}' for i in idle)} % of a "
                  f"core each (heartbeats, the statistical profiler)  [{load()}]")
            for progress in (True, False):
                before = worker_cpu(pids)
                t, result = timed(lambda client=client, progress=progress: ltd.transfer(
                    example, lights, targets, options, client=client, worker_progress=progress),
                    args.repeat)
                used = [(a - b) / args.repeat for a, b in zip(worker_cpu(pids), before,
                                                               strict=True)]
                work = [u - i * t for u, i in zip(used, idle, strict=True)]
                same = out_bytes(result) == expected
                rows[workers, progress] = t
                d = result.report["distributed"]
                print(f"{workers} worker(s), {d['shards']} shards, worker progress "
                      f"{'on ' if progress else 'off'}: {t:7.2f} s  one machine / this = "
                      f"{t_one / t:.2f}; worker CPU {' + '.join(f'{u:.2f}' for u in used)} s, less "
                      f"idle: {' + '.join(f'{w:.2f}' for w in work)} s (one machine's CPU / "
                      f"busiest = {cpu_one / max(work):.2f})  identical "
                      f"OUT.json: {same}  [{load()}]")
                assert same
            if workers == 2:
                serial = []
                for i in range(20):
                    s, _ = timed(lambda client=client, i=i: client.submit(
                        ltd._noop, i, pure=False).result())
                    serial.append(s)
                s_many, _ = timed(lambda client=client: client.gather(
                    [client.submit(ltd._noop, i, pure=False) for i in range(200)]))
                print(f"no-op task: {1e3 * float(np.median(serial)):.1f} ms round trip one at a "
                      f"time (median of 20), {1e3 * s_many / 200:.2f} ms each for 200 at once  "
                      f"[{load()}]")
    print(f"1 -> 2 workers: {rows[1, True] / rows[2, True]:.2f}x faster; worker progress costs "
          f"{100 * (rows[2, True] / rows[2, False] - 1):+.1f}% (2 workers)")


if __name__ == "__main__":
    main()
