"""light_transfer.distributed on real Dask clusters, loopback only: a LocalCluster (2 worker
processes) and a scheduler plus workers started as separate processes (`dask scheduler`, `dask
worker`).  OUT.json must be byte-identical to the one-machine run for any sharding; a worker
killed mid-run loses nothing; a wrong address fails fast; cancelling stops the cluster's tasks."""

import json
import os
import pathlib
import re
import signal
import socket
import subprocess
import sys
import threading
import time

import distributed  # requirements-dev.txt: a missing package fails, never skips
import numpy as np
import pytest
import shapes
from light_transfer import api, lights_json
from light_transfer import distributed as ltd
from light_transfer.api import Lights, Mesh, TransferOptions
from test_cli_transfer import cli, write_lights, write_obj

ADDON = pathlib.Path(__file__).resolve().parents[2] / "addon"
OPTIONS = TransferOptions(resolution=24)


def city():
    """One lit example tower; nine targets: distinct towers, a turned, a mirrored, a moved and a
    1.5x scaled copy (congruent to others: they must share a shard), a tower with a mast (two
    parts after segmentation: the cross-part merge)."""
    w, d, h = 6.0, 4.0, 12.0
    example = [Mesh(*shapes.box((0, 0, 0), (w, d, h)), "example tower")]
    light_set = shapes.light_set(shapes.window_lights(w, d, h, spacing=2.0, offset=0.05))
    lights = Lights(**light_set)
    targets = []
    for i in range(4):
        size = (w * (1 + 0.15 * i), d * (1 + 0.1 * i), h * (1 + 0.2 * i))
        targets.append(Mesh(*shapes.box((0, 0, 0), size), f"tower {i}"))
    base = targets[1]
    turn = shapes.rotation((0, 0, 1), 0.7)
    mirror = shapes.rotation((0, 0, 1), 2.0) @ np.diag([1.0, -1.0, 1.0])
    targets.insert(2, Mesh(base.vertices @ turn.T + [40, 0, 0], base.faces, "turned copy of 1"))
    targets.append(Mesh(base.vertices @ mirror.T + [0, 40, 0], base.faces, "mirrored copy of 1"))
    targets.append(Mesh(1.5 * base.vertices + [80, 0, 0], base.faces, "scaled copy of 1"))
    mast = shapes.merge([shapes.box((0, 0, 0), (w, d, h)), shapes.box((2, 1.5, h), (4, 2.5, 15))])
    targets.append(Mesh(*mast, "tower with a mast"))
    targets.append(Mesh(targets[0].vertices + [0, -40, 0], targets[0].faces, "moved copy of 0"))
    return example, lights, targets


@pytest.fixture(scope="module")
def scene():
    return city()


@pytest.fixture(scope="module")
def one_machine(scene, tmp_path_factory):
    """OUT.json bytes and the result of api.transfer on this machine."""
    result = api.transfer(*scene, OPTIONS)
    path = tmp_path_factory.mktemp("one") / "out.json"
    lights_json.write_result(path, result)
    return path.read_bytes(), result


def out_json(result, tmp_path, name):
    path = tmp_path / name
    lights_json.write_result(path, result)
    return path.read_bytes()


@pytest.fixture(scope="module")
def workers_import_the_addon():
    """Worker processes import light_transfer from the checkout (a farm installs the wheel)."""
    old = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (str(ADDON), old) if p)
    yield
    if old is None:
        del os.environ["PYTHONPATH"]
    else:
        os.environ["PYTHONPATH"] = old


@pytest.fixture(scope="module")
def local_client(workers_import_the_addon):
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address=None, silence_logs=40,
    )
    client = distributed.Client(cluster, set_as_default=False)
    yield client
    client.close()
    cluster.close()


def test_groups_keep_copies_together_and_shards_balance(scene):
    _, _, targets = scene
    groups, costs = ltd.group_targets(targets, OPTIONS)
    assert sorted(map(sorted, groups)) == [[0, 8], [1, 2, 5, 6], [3], [4], [7]]
    # The scaled copy is solved on its own (another light spacing): twice a box's cost.
    assert costs[[g[0] for g in groups].index(1)] == pytest.approx(12 * (2 + 0.01 * 2))
    alone, _ = ltd.group_targets(targets, TransferOptions(reuse_copies=False))
    assert alone == [[i] for i in range(len(targets))]
    for n in (1, 2, 3, 50):
        shards = ltd.make_shards(groups, costs, n)
        assert len(shards) == min(n, len(groups))
        assert sorted(i for s in shards for i in s) == list(range(len(targets)))
        for group in groups:  # a class never split
            assert sum(bool(set(group) & set(s)) for s in shards) == 1
        assert shards == ltd.make_shards(groups, costs, n)
    bad = [*targets[:3], Mesh(np.zeros((3, 3)), np.array([[0, 1, 2]]), "flat")]
    with pytest.raises(ValueError, match="transfer: target 3"):
        ltd.group_targets(bad, OPTIONS)


def test_local_cluster_is_byte_identical_for_any_sharding(
    local_client, scene, one_machine, tmp_path
):
    expected, reference = one_machine
    events_before = 0
    for shards in (1, 2, 3, 100):  # 100: every congruence class alone (5 shards)
        seen = []
        result = ltd.transfer(*scene, OPTIONS, lambda f, s, seen=seen: seen.append((f, s)),
                              client=local_client, shards=shards)
        assert out_json(result, tmp_path, f"out{shards}.json") == expected, shards
        report = result.report
        assert report["distributed"]["shards"] == min(shards, 5)
        assert [(p["target"], p["copy_of"], p["target_name"]) for p in report["target_parts"]] == [
            (p["target"], p["copy_of"], p["target_name"])
            for p in reference.report["target_parts"]
        ]
        np.testing.assert_array_equal(result.source_a, reference.source_a)
        np.testing.assert_array_equal(result.blend, reference.blend)
        fractions = [f for f, _ in seen]
        assert fractions == sorted(fractions) and fractions[-1] == 1.0
        # Workers publish their progress as events (a shard of this scene can finish before
        # its first event reaches the client's progress, so it is read on the scheduler).
        worker_events = [m for events in local_client.get_events().values()
                         for _, m in events if isinstance(m, dict) and "shard" in m]
        assert len(worker_events) > events_before, seen
        events_before = len(worker_events)
        assert any(s.endswith("shards done") for _, s in seen)


def test_workers_report_progress_naming_targets_by_their_index_in_the_run(local_client, scene):
    example, lights, targets = scene
    events, indices = [], [3, 7, 8]
    local_client.subscribe_topic("light-transfer-test", lambda event: events.append(event[1]))
    try:
        result = local_client.submit(
            ltd._run_shard, (example, lights), [targets[i] for i in indices], OPTIONS,
            "light-transfer-test", 5, 0.0, indices, pure=False).result()
        deadline = time.monotonic() + 10
        while not any("transferred target" in e["stage"] for e in events) and \
                time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        local_client.unsubscribe_topic("light-transfer-test")
    assert sorted(set(result.target.tolist())) == [0, 1, 2]  # the shard's own numbering
    named = [int(m.group(1)) for e in events
             if (m := re.match(r"transferred target (\d+)", e["stage"]))]
    assert named and set(named) <= set(indices), events
    assert {e["shard"] for e in events} == {5}
    fractions = [e["fraction"] for e in events]
    assert fractions == sorted(fractions)


def test_no_worker_progress_still_reports_finished_shards(local_client, scene, one_machine,
                                                         tmp_path):
    seen = []
    result = ltd.transfer(*scene, OPTIONS, lambda f, s: seen.append(s), client=local_client,
                          shards=2, worker_progress=False)
    assert out_json(result, tmp_path, "out.json") == one_machine[0]
    assert "2 of 2 shards done" in seen and not any(":" in s for s in seen)


def test_cancel_stops_the_cluster_tasks(local_client, scene):
    """Cancelling stops the shards running on the workers, not only the queued ones: each worker
    (one thread) takes a new task long before its shard could have finished (timed against one
    target of the same run, on this machine, now)."""
    example, lights, _ = scene
    slow = TransferOptions(resolution=128)
    towers = [Mesh(*shapes.box((0, 0, 0), (6 + 0.3 * i, 4 + 0.1 * i, 12 + 0.5 * i)), f"t{i}")
              for i in range(24)]  # no two congruent: each one is solved
    start = time.perf_counter()
    api.transfer(example, lights, towers[:1], slow)
    per_target = time.perf_counter() - start
    said_stop = []

    def progress(fraction, stage):
        if stage.startswith("shard ") and not said_stop:
            said_stop.append(time.perf_counter())
        return not said_stop

    with pytest.raises(api.Cancelled):
        ltd.transfer(example, lights, towers, slow, progress, client=local_client, shards=2,
                     progress_interval=0.1)
    workers = list(local_client.scheduler_info(n_workers=-1)["workers"])
    probes = [local_client.submit(ltd._noop, w, workers=[w], allow_other_workers=False,
                                  pure=False) for w in workers]
    assert local_client.gather(probes) == workers
    freed = time.perf_counter() - said_stop[0]
    assert freed < 12 * per_target / 3, (freed, per_target)  # a shard is 12 targets


def test_bad_input_fails_before_any_work(local_client, scene):
    example, lights, targets = scene
    with pytest.raises(ValueError, match="resolution"):
        ltd.transfer(example, lights, targets, TransferOptions(resolution=1), client=local_client)
    with pytest.raises(ValueError, match="no targets"):
        ltd.transfer(example, lights, [], client=local_client)
    with pytest.raises(ValueError, match="transfer: target 1"):
        ltd.transfer(example, lights, [targets[0], Mesh(np.zeros((3, 3)), [[0, 1, 2]])],
                     client=local_client)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_wrong_address_is_a_clear_error_before_any_work(tmp_path):
    port = free_port()  # nothing listens there
    start = time.perf_counter()
    with pytest.raises(ConnectionError, match=f"127.0.0.1:{port}: not reachable"):
        ltd.connect(f"tcp://127.0.0.1:{port}", timeout=3)
    assert time.perf_counter() - start < 3
    with pytest.raises(ConnectionError, match="answer.* as a Dask scheduler"):
        with socket.socket() as listener:  # something else listens
            listener.bind(("127.0.0.1", 0))
            listener.listen()
            other = listener.getsockname()[1]
            server = threading.Thread(target=_answer_http, args=(listener,), daemon=True)
            server.start()
            ltd.connect(f"tcp://127.0.0.1:{other}", timeout=2)
    out = tmp_path / "out.json"
    box = write_obj(tmp_path / "box.obj", Mesh(*shapes.box((0, 0, 0), (1, 1, 1))))
    light = write_lights(tmp_path / "l.json", Lights(**shapes.light_set(np.array([[0.5, -0.1,
                                                                                  0.5]]))))
    start = time.perf_counter()
    r = cli("--example", box, "--lights", light, "--target", box, "--out", out,
            "--dask-scheduler", f"tcp://127.0.0.1:{port}", "--dask-timeout", "3")
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip().splitlines()[-1].startswith(
        f"light_transfer transfer: error: dask scheduler tcp://127.0.0.1:{port}: not reachable")
    assert not out.exists() and time.perf_counter() - start < 20


def _answer_http(listener):
    try:
        conn, _ = listener.accept()
        conn.sendall(b"HTTP/1.1 200 OK\r\n\r\n" * 8)
        time.sleep(0.5)
        conn.close()
    except OSError:
        pass


@pytest.fixture(scope="module")
def process_cluster(workers_import_the_addon, tmp_path_factory):
    """`dask scheduler` and two `dask worker` processes (no nanny: a killed worker stays dead)
    on 127.0.0.1, dashboards off.  Yields (address, {worker address: Popen})."""
    folder = tmp_path_factory.mktemp("cluster")
    file = folder / "scheduler.json"
    dask = [sys.executable, "-m", "dask"]
    logs = open(folder / "log.txt", "w")  # noqa: SIM115 (kept open for the processes)
    procs = [subprocess.Popen(
        [*dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
         "--scheduler-file", str(file)], stdout=logs, stderr=subprocess.STDOUT)]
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
                 "--nthreads", "1", "--no-nanny", "--no-dashboard", "--name", f"w{i}",
                 "--local-directory", str(folder / f"w{i}")],
                stdout=logs, stderr=subprocess.STDOUT))
        with ltd.connect(address) as client:
            client.wait_for_workers(2, timeout=120)
            info = client.scheduler_info(n_workers=-1)["workers"]
        by_name = {w["name"]: a for a, w in info.items()}
        yield address, {by_name[f"w{i}"]: procs[1 + i] for i in range(2)}
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
        logs.close()


def test_scheduler_and_workers_processes_through_the_command_line(process_cluster, scene,
                                                                  tmp_path):
    address, _ = process_cluster
    example, lights, targets = scene
    args = ["--example", write_obj(tmp_path / "example.obj", example[0]),
            "--lights", write_lights(tmp_path / "lights.json", lights),
            "--resolution", str(OPTIONS.resolution), "--quiet"]
    for i, t in enumerate(targets):
        args += ["--target", write_obj(tmp_path / f"t{i}.obj", t)]
    one = cli(*args, "--out", tmp_path / "one.json")
    assert one.returncode == 0, one.stderr
    for shards in ("3",):
        out, report = tmp_path / f"d{shards}.json", tmp_path / f"r{shards}.json"
        r = cli(*args, "--out", out, "--report", report, "--dask-scheduler", address,
                "--dask-shards", shards)
        assert r.returncode == 0, r.stderr
        assert out.read_bytes() == (tmp_path / "one.json").read_bytes()
        assert json.loads(report.read_text())["distributed"]["shards"] == int(shards)


def test_a_worker_killed_mid_run_loses_nothing(process_cluster, scene, one_machine, tmp_path):
    address, workers = process_cluster
    marker = str(tmp_path / "killed")

    def kill_the_first_worker_to_start_a_shard():
        # A worker plugin, built here so that cloudpickle sends it by value.  The first worker
        # that starts executing a shard (whichever the scheduler chose: shards follow the
        # example's data, so it may be either) writes its address and kills itself (SIGKILL: no
        # goodbye), so the kill falls inside the run however fast the shards are.
        from distributed.diagnostics.plugin import WorkerPlugin

        class KillOnShard(WorkerPlugin):
            def setup(self, worker):
                self.address = worker.address

            def transition(self, key, start, finish, **kwargs):
                if finish != "executing" or "-shard-" not in str(key):
                    return
                try:
                    fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
                except FileExistsError:
                    return
                os.write(fd, self.address.encode())
                os.close(fd)
                os.kill(os.getpid(), signal.SIGKILL)

        return KillOnShard()

    with ltd.connect(address) as client:
        client.register_plugin(kill_the_first_worker_to_start_a_shard(), name="kill-on-shard")
        try:
            result = ltd.transfer(*scene, OPTIONS, client=client, shards=6,
                                  progress_interval=0.05)
        finally:
            client.unregister_worker_plugin("kill-on-shard")
        victim_address = pathlib.Path(marker).read_text()
        assert workers[victim_address].wait(timeout=10) == -signal.SIGKILL
        assert out_json(result, tmp_path, "out.json") == one_machine[0]
        assert victim_address not in {w for ws in result.report["distributed"]["shard_workers"]
                                      for w in ws}


def test_the_pinned_version_is_the_one_installed_and_required():
    pins = (ADDON.parent / "requirements-dev.txt").read_text().split()
    assert ltd.REQUIREMENT in pins
    assert ltd.REQUIREMENT == f"distributed=={distributed.__version__}"


def test_without_dask_the_error_says_how_to_install_it(monkeypatch, tmp_path, capsys):
    from light_transfer import cli as light_transfer_cli

    monkeypatch.setitem(sys.modules, "distributed", None)  # as if not installed
    with pytest.raises(ImportError, match=f"pip install '{ltd.REQUIREMENT}'"):
        ltd.connect("tcp://127.0.0.1:8786")
    box = write_obj(tmp_path / "box.obj", Mesh(*shapes.box((0, 0, 0), (1, 1, 1))))
    light = write_lights(tmp_path / "l.json", Lights(**shapes.light_set(np.ones((1, 3)) * 2)))
    code = light_transfer_cli.main(["transfer", "--example", box, "--lights", light, "--target",
                                    box, "--out", str(tmp_path / "o.json"),
                                    "--dask-scheduler", "tcp://127.0.0.1:8786"])
    assert code == 2 and "needs Dask's distributed package" in capsys.readouterr().err
    assert not (tmp_path / "o.json").exists()
