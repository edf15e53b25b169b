"""Session 6's hostile inputs that hung (issue 9): a polygon of 10^5 vertices, a vertex shared by
10^5 faces, 200k example lights.  Each is now refused with a one-line error naming the limit or
run as before; the counts of progress calls (not seconds) show that no stage went quadratic."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from light_transfer import api
from light_transfer._native_loader import native
from shapes import box


def _polygon_obj(path, n, wave=0.0):
    """One OBJ polygon of n corners on the unit circle (z alternating by +-wave)."""
    a = 2 * np.pi * np.arange(n) / n
    z = wave * np.where(np.arange(n) % 2, 1.0, -1.0)
    lines = [f"v {math.cos(t)!r} {math.sin(t)!r} {float(h)!r}" for t, h in zip(a, z, strict=True)]
    lines.append("f " + " ".join(str(i + 1) for i in range(n)))
    path.write_text("\n".join(lines) + "\n")


def _cube_obj(path):
    V, F = box((0, 0, 0), (1, 1, 1))
    path.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in V)
                    + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in F))


def _lights(P):
    n = len(P)
    return api.Lights(positions=np.asarray(P, float), colors=np.ones((n, 3)),
                      energies=np.full(n, 10.0), radii=np.full(n, 0.1))


def _cli(tmp_path, target, lights_text):
    cube = tmp_path / "cube.obj"
    _cube_obj(cube)
    lights = tmp_path / "lights.json"
    lights.write_text(lights_text)
    return subprocess.run([sys.executable, "-m", "light_transfer", "transfer", "--example",
                           str(cube), "--lights", str(lights), "--target", str(target), "--out",
                           str(tmp_path / "out.json")], capture_output=True, text=True,
                          timeout=600)


ONE_LIGHT = '{"lights": [{"position": [0.5, 0.5, 1.2]}]}'


@pytest.mark.parametrize("wave", [0.0, 0.05])
def test_a_polygon_of_100k_corners_is_refused_in_one_line(tmp_path, wave):
    """A 10^5-gon (fanned into 99,998 needles around one corner) went 35 s without a progress
    call (CGAL's Surface_mesh build is O(valence^2)) and then about 15 minutes of rays."""
    target = tmp_path / "gon.obj"
    _polygon_obj(target, 100_000, wave)
    p = _cli(tmp_path, target, ONE_LIGHT)
    assert p.returncode == 2, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert "too long and thin" in p.stderr and "limit" in p.stderr


def _cone(n):
    """A closed cone of n sides: its apex and its base's centre are shared by n faces each."""
    a = 2 * np.pi * np.arange(n) / n
    V = np.vstack([np.c_[np.cos(a), np.sin(a), np.zeros(n)], [[0, 0, 2], [0, 0, 0]]])
    i = np.arange(n)
    F = np.vstack([np.c_[i, (i + 1) % n, np.full(n, n)],
                   np.c_[(i + 1) % n, i, np.full(n, n + 1)]]).astype(np.int32)
    return V, F


def test_a_vertex_of_100k_faces_is_refused_before_any_ray_and_calls_progress_at_once():
    """Through the bindings: the refusal comes at the stage's first progress call, not after
    tens of seconds of Surface_mesh building or minutes of rays."""
    V, F = _cone(100_000)
    calls = []
    with pytest.raises(ValueError, match="segmentation: the mesh's triangles are too long"):
        native().segment_sdf(V, F, progress=lambda f, s: calls.append((f, s)) or True)
    assert len(calls) <= 1
    with pytest.raises(ValueError, match="too long and thin"):
        api.transfer([api.Mesh(*box((0, 0, 0), (1, 1, 1)))],
                     _lights([[0.5, 0.5, 1.2]]), [api.Mesh(V, F)])


def test_a_fan_of_5000_faces_within_the_ray_budget_is_segmented():
    """A vertex shared by 5,000 small faces inside an ordinary mesh is within kMaxRayBoxTests
    (its rays cost about 5000^2 box tests, a fan of 20,000 would be refused like the 10^5-gon):
    it is segmented, with progress to the end."""
    n = 5_000
    a = 2 * np.pi * np.arange(n) / n
    disk = np.c_[0.5 + 1e-3 * np.cos(a), 0.5 + 1e-3 * np.sin(a), np.full(n, 1.5)]
    V0, F0 = box((0, 0, 0), (1, 1, 1))
    V = np.vstack([V0, [[0.5, 0.5, 1.5]], disk])
    i = np.arange(n)
    fan = np.c_[np.full(n, 8), 9 + i, 9 + (i + 1) % n]
    F = np.vstack([F0, fan]).astype(np.int32)
    calls = []
    labels, sdf, parts = native().segment_sdf(V, F, progress=lambda f, s: calls.append(f) or True)
    assert len(labels) == len(F) and parts >= 2  # the cube and the disk at least
    assert calls and calls[-1] == 1.0


def _surface_points(n, rng):
    """n points on the surface of the unit cube."""
    P = rng.random((n, 3))
    axis = rng.integers(0, 3, n)
    P[np.arange(n), axis] = rng.integers(0, 2, n)
    return P


def test_200k_example_lights_are_refused_early_naming_the_budget(tmp_path):
    """200k lights on one part ran past 120 s (the classifier's and the report's O(K^2) loops);
    session 6 refused it in the MST after 6.3 s of silence (the report's figures of the 200k
    lights); now the refusal comes before "preparing example parts", the report's stage."""
    rng = np.random.default_rng(1)
    P = _surface_points(200_000, rng)
    calls = []
    with pytest.raises(ValueError, match="kMaxLightsPerPart = 100000"):
        api.transfer([api.Mesh(*box((0, 0, 0), (1, 1, 1)))], _lights(P),
                     [api.Mesh(*box((0, 0, 0), (1.2, 1, 1)))],
                     progress=lambda f, s: calls.append(s) or True)
    assert "orienting open parts" in calls and "preparing example parts" not in calls
    target = tmp_path / "t.obj"
    _cube_obj(target)
    text = json.dumps({"lights": [{"position": list(map(float, p))} for p in P]})
    p = _cli(tmp_path, target, text)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert "kMaxLightsPerPart" in p.stderr


def test_lights_past_the_exact_pairs_limit_are_classified_like_fewer():
    """Above 8,192 lights the classifier and the report use a Kd-tree and a Delaunay MST: a
    lattice wall of 20k lights reads as a lattice (synthesis), a line of 20k as a chain (MST),
    and the report's median spacings are the lattice's."""
    cols, rows = 200, 100
    y, z = np.meshgrid(np.arange(cols) * 0.05, np.arange(rows) * 0.05)
    wall = np.c_[np.zeros(cols * rows), y.ravel(), 1.0 + z.ravel()]
    example = api.Mesh(*box((0, 0, 1), (0.02, 10, 6)))
    opts = api.TransferOptions(segment_targets=False)
    r = api.transfer([example], _lights(wall), [api.Mesh(*box((0, 0, 1), (0.02, 10, 6)))],
                     opts)
    part = r.report["example_parts"][0]
    assert part["method"] == "synthesis", part
    assert part["figures"]["median_nn_distance"] == pytest.approx(0.05, rel=1e-9)
    assert part["figures"]["median_mst_edge"] == pytest.approx(0.05, rel=1e-9)


def test_finding_copies_calls_progress_and_cancels():
    """find_target_copies ran before intake with no callback: a cancel waited for it.  It now
    reports "finding copies" at fraction 0, through the run and stages.find_copies."""
    from light_transfer import stages
    from light_transfer.api import Cancelled

    targets = [api.Mesh(*box((0, 0, 0), (1, 1, 1))), api.Mesh(*box((2, 0, 0), (3, 1, 1)))]
    seen = []
    copies = stages.find_copies(targets, progress=lambda f, s: seen.append((f, s)) or True)
    assert ("finding copies" in {s for _, s in seen}) and all(f == 0.0 for f, _ in seen)
    assert list(copies.solve) == [1, 0]
    with pytest.raises(Cancelled):
        stages.find_copies(targets, progress=lambda f, s: False)
    stages_seen = []
    with pytest.raises(Cancelled):
        api.transfer([api.Mesh(*box((0, 0, 0), (1, 1, 1)))], _lights([[0.5, 0.5, 1.2]]), targets,
                     progress=lambda f, s: stages_seen.append(s) or s != "finding copies")
    assert stages_seen == ["finding copies"]
