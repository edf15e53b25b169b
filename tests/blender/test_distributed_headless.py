"""headless.py --dask-scheduler in real Blender: a `dask scheduler` and two `dask worker`
processes on 127.0.0.1 (this Blender's own Python, the checkout's addon/ on PYTHONPATH) light a
sample scene exactly as the one-machine run does, with the cluster's progress in the log; an
unreachable scheduler exits with the reason before any work and leaves the scene as it was."""

import json
import os
import pathlib
import shutil
import socket
import subprocess
import sys
import time

import bpy
import pytest
from conftest import ROOT
from helpers import generated_lights
from test_headless import _headless

CACHE = pathlib.Path(os.environ.get("LIGHT_TRANSFER_CACHE",
                                    pathlib.Path.home() / ".cache" / "light_transfer"))
# Where run.sh puts distributed for Debian's Blender, whose system Python is externally managed
# (a user puts it in Blender's scripts/addons/modules instead, already on sys.path: README).
SITE = CACHE / f"blender-site-{sys.version_info[0]}.{sys.version_info[1]}"


def _distributed():
    try:
        import distributed
    except ImportError:
        sys.path.insert(0, str(SITE))
        import distributed
    return distributed


def _worker_python():
    """This Blender's Python as a program: the bpy venv's, or Debian Blender's system Python
    (Blender embeds it; sys.executable may name another interpreter)."""
    if sys.prefix != sys.base_prefix:
        return sys.executable
    found = shutil.which(f"python{sys.version_info[0]}.{sys.version_info[1]}", path="/usr/bin")
    assert found, "Debian Blender's Python is not at /usr/bin"
    return found


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    distributed = _distributed()
    folder = tmp_path_factory.mktemp("cluster")
    file = folder / "scheduler.json"
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        p for p in (str(ROOT / "addon"), str(pathlib.Path(distributed.__file__).parents[1]),
                    env.get("PYTHONPATH")) if p)
    dask = [_worker_python(), "-m", "dask"]
    logs = open(folder / "log.txt", "w")  # noqa: SIM115 (kept open for the processes)
    procs = [subprocess.Popen([*dask, "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(file)],
                              env=env, stdout=logs, stderr=subprocess.STDOUT)]
    try:
        deadline = time.monotonic() + 60
        while not file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(0.2)
        address = json.loads(file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for i in range(2):
            procs.append(subprocess.Popen(
                [*dask, "worker", "--scheduler-file", str(file), "--host", "127.0.0.1",
                 "--nthreads", "1", "--no-dashboard", "--local-directory", str(folder / f"w{i}")],
                env=env, stdout=logs, stderr=subprocess.STDOUT))
        with distributed.Client(address, timeout=30, set_as_default=False) as client:
            client.wait_for_workers(2, timeout=120)
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
        logs.close()


def _lights():
    return sorted((o.name, tuple(o.matrix_world.translation), o.data.energy, tuple(o.data.color))
                  for o in generated_lights())


def _run(open_sample, tmp_path, name, *extra):
    open_sample("bridge")
    out, report = tmp_path / f"{name}.blend", tmp_path / f"{name}.json"
    headless = _headless()

    class EveryReport(headless.ProgressPrinter):
        """Prints every report: the printer's 0.5 s between new stages is longer than the whole
        cluster run of the bridge on a fast Blender (bpy 5.0: 0.4 s)."""

        def __call__(self, fraction, stage):
            self.printed = -1e9
            super().__call__(fraction, stage)

    headless.ProgressPrinter = EveryReport
    assert headless.main(["--example", "Example", "--targets", "Targets", "--method", "mst",
                             "--resolution", "48", "--save", str(out), "--report", str(report),
                             *extra]) == 0
    bpy.ops.wm.open_mainfile(filepath=str(out))
    return _lights(), json.loads(report.read_text())


def test_headless_on_a_cluster_lights_the_scene_as_one_machine(scheduler, open_sample, tmp_path,
                                                               capsys):
    one, _ = _run(open_sample, tmp_path, "one")
    capsys.readouterr()
    cluster, report = _run(open_sample, tmp_path, "cluster", "--dask-scheduler", scheduler,
                           "--dask-shards", "2")
    log = capsys.readouterr().out
    assert len(one) > 0 and cluster == one
    shards = report["core"]["distributed"]
    assert shards["scheduler"] == scheduler and shards["shards"] >= 1
    assert "shards done" in log or "shard " in log, log  # the cluster's progress, printed


def test_unreachable_scheduler_exits_before_any_work(open_sample, tmp_path, capsys):
    _distributed()
    scene = open_sample("bridge")
    before = len(scene.objects)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # nothing listens once closed
    with pytest.raises(SystemExit) as exit_info:  # one line on stderr, exit code 2
        _headless().main(["--example", "Example", "--targets", "Targets",
                          "--dask-scheduler", f"tcp://127.0.0.1:{port}", "--dask-timeout", "3"])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and f"127.0.0.1:{port}: not reachable" in err, err
    assert err.count("\n") == 1, err
    assert len(bpy.context.scene.objects) == before and not generated_lights()


def test_cancelling_the_operator_job_cancels_the_cluster(scheduler, open_sample):
    """The operator's Job with operators.TRANSFER bound to a client (what headless.py sets, and
    what the window's Esc cancels): stopping at the first progress from a worker raises
    Cancelled, writes nothing, and leaves both workers free for new tasks."""
    import functools
    import threading

    from light_transfer import api
    from light_transfer import distributed as ltd
    from light_transfer.blender import operators, properties, scene_io
    from test_addon import Reporter, snapshot

    scene = open_sample("street")
    settings = scene.light_transfer
    targets = scene_io.target_candidates(bpy.context, "COLLECTION", settings.target_collection,
                                         settings.example)
    inputs = scene_io.read_inputs(bpy.context, settings.example, targets)
    before = snapshot()
    stages = []

    class CancellingJob(operators.Job):
        def _progress(self, fraction, stage):
            stages.append(stage)
            self.cancel = self.cancel or stage.startswith("shard ")
            return super()._progress(fraction, stage)

    client = ltd.connect(scheduler)
    operators.TRANSFER = functools.partial(ltd.transfer, client=client, progress_interval=0.0)
    try:
        job = CancellingJob(inputs, properties.options_from(settings))
        worker = threading.Thread(target=job.run, name="light_transfer")
        worker.start()
        worker.join(timeout=120)
        assert not worker.is_alive()
        assert isinstance(job.error, api.Cancelled), job.error
        assert any(s.startswith("shard ") for s in stages)
        assert operators._finish(Reporter(), bpy.context, job) == {"CANCELLED"}
        assert snapshot() == before
        workers = list(client.scheduler_info(n_workers=-1)["workers"])
        probes = [client.submit(ltd._noop, w, workers=[w], allow_other_workers=False, pure=False)
                  for w in workers]
        assert client.gather(probes) == workers
    finally:
        operators.TRANSFER = None
        client.close()
