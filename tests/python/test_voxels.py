"""Voxel shells, PCA frames and shell geodesics through the Python package."""

import os
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest
from light_transfer import voxels
from light_transfer.meshes import read_mesh
from shapes import surface_samples

HALF_DIAGONAL = np.sqrt(3.0) / 2.0
ROAD = "kenney_city_builder/obj/road-straight-lightposts.obj"


def unit_cube():
    V = np.array(
        [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
        dtype=float,
    )
    F = np.array(
        [
            [0, 2, 1],
            [0, 3, 2],
            [4, 5, 6],
            [4, 6, 7],
            [0, 1, 5],
            [0, 5, 4],
            [1, 2, 6],
            [1, 6, 5],
            [2, 3, 7],
            [2, 7, 6],
            [3, 0, 4],
            [3, 4, 7],
        ]
    )
    return V, F


def _segment_distance(P, a, b):
    ab = b - a
    t = np.clip(
        np.einsum("ij,ij->i", P - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0, 1
    )
    return np.linalg.norm(P - (a + t[:, None] * ab), axis=1)


def surface_distance(V, F, P):
    """Brute-force distance from each point of P to the triangles (V, F), in numpy."""
    A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    N = np.cross(B - A, C - A)
    keep = np.linalg.norm(N, axis=1) > 0
    A, B, C, N = A[keep], B[keep], C[keep], N[keep]
    best = np.full(len(P), np.inf)
    for a, b, c, n in zip(A, B, C, N, strict=True):
        a, b, c = (np.broadcast_to(x, P.shape) for x in (a, b, c))
        nn = n / np.linalg.norm(n)
        d = np.einsum("ij,j->i", P - a, nn)
        q = P - d[:, None] * nn  # projection onto the plane
        inside = np.ones(len(P), dtype=bool)
        for u, v in ((a, b), (b, c), (c, a)):
            inside &= np.einsum("ij,j->i", np.cross(v - u, q - u), n) >= 0
        dist = np.where(
            inside,
            np.abs(d),
            np.minimum.reduce(
                [_segment_distance(P, a, b), _segment_distance(P, b, c), _segment_distance(P, c, a)]
            ),
        )
        best = np.minimum(best, dist)
    return best


def check_shell(V, F, h):
    shell = voxels.voxelize_shell(V, F, h)
    assert shell.voxel_size == h
    assert shell.ijk.dtype == np.int32 and shell.ijk.shape == (len(shell), 3)
    np.testing.assert_allclose(shell.centers, shell.ijk * h, atol=1e-12)
    d = surface_distance(V, F, shell.centers)
    assert d.max() <= HALF_DIAGONAL * h * (1 + 1e-9)
    np.testing.assert_allclose(
        np.linalg.norm(shell.closest_point - shell.centers, axis=1), d, atol=1e-9 * h
    )
    np.testing.assert_allclose(np.linalg.norm(shell.normal, axis=1), 1.0)
    assert 0 <= shell.closest_face.min() and shell.closest_face.max() < len(F)
    order = np.lexsort(shell.ijk.T[::-1])
    assert np.array_equal(order, np.arange(len(shell))), "voxels are not sorted"
    for p in np.rint(surface_samples(V, F, 5000, seed=3) / h).astype(int):
        assert shell.find(*p) >= 0, f"surface sample in voxel {p} is not in the shell"
    return shell


def test_unit_cube_shell(native):
    V, F = unit_cube()
    shell = check_shell(V, F, 1 / 32)
    assert len(shell) == 33**3 - 31**3
    check_shell(V @ np.linalg.qr(np.arange(9.0).reshape(3, 3) + np.eye(3))[0].T + 0.3, F, 1 / 17.3)


def test_cactus_and_open_road_shells(shared_data):
    for name, resolution in (("cgal/cactus.off", 32), (ROAD, 48)):
        V, F, _ = read_mesh(shared_data / name)
        check_shell(V, F, voxels.voxel_size_for(V, resolution) * 1.013)


def test_voxelize_is_deterministic(shared_data):
    V, F, _ = read_mesh(shared_data / "cgal/cactus.off")
    a = voxels.voxelize(V, F, resolution=40)
    b = voxels.voxelize(V, F, resolution=40)
    assert np.array_equal(a.ijk, b.ijk) and np.array_equal(a.closest_face, b.closest_face)


@pytest.mark.parametrize(
    "V, F, h, message",
    [
        (np.zeros((0, 3)), np.zeros((0, 3), int), 0.1, "no vertices"),
        (unit_cube()[0], np.zeros((0, 3), int), 0.1, "no triangles"),
        (
            np.where(np.arange(24).reshape(8, 3) == 4, np.nan, unit_cube()[0]),
            unit_cube()[1],
            0.1,
            "finite",
        ),
        (unit_cube()[0], unit_cube()[1] + 1, 0.1, "outside [0, 8)"),
        (unit_cube()[0], unit_cube()[1] - 1, 0.1, "outside [0, 8)"),
        (unit_cube()[0], unit_cube()[1].astype(float), 0.1, "integer"),
        (unit_cube()[0][:, :2], unit_cube()[1], 0.1, "shape (N, 3)"),
        (unit_cube()[0], unit_cube()[1], 0.0, "voxel size"),
        (unit_cube()[0], unit_cube()[1], float("nan"), "voxel size"),
        (unit_cube()[0], np.array([[0, 1, 1]]), 0.1, "degenerate"),
    ],
)
def test_bad_input_raises_value_error(V, F, h, message):
    with pytest.raises(ValueError, match="voxelize: .*" + re.escape(message)):
        voxels.voxelize_shell(V, F, h)


def test_resolution_past_the_budget():
    V, F = unit_cube()
    pattern = r"about \d+ voxels exceed the budget of 100000; lower the resolution to \d+"
    with pytest.raises(ValueError, match=pattern) as e:
        voxels.voxelize(V, F, resolution=2000, voxel_budget=100_000)
    suggested = int(str(e.value).rsplit(" ", 1)[1])
    assert len(voxels.voxelize(V, F, resolution=suggested, voxel_budget=100_000)) <= 100_000
    with pytest.raises(ValueError, match="resolution"):
        voxels.voxel_size_for(V, 0)


def test_cancel_from_progress(shared_data):
    V, F, _ = read_mesh(shared_data / "cgal/cactus.off")
    seen = []

    def stop_second_time(fraction, stage):
        seen.append((fraction, stage))
        return len(seen) < 2

    with pytest.raises(voxels.Cancelled):
        voxels.voxelize(V, F, resolution=64, progress=stop_second_time)
    assert len(seen) == 2 and all(0 <= f <= 1 for f, _ in seen)
    assert issubclass(voxels.Cancelled, RuntimeError)
    fractions = []
    voxels.voxelize(V, F, resolution=64, progress=lambda f, s: fractions.append(f))  # None: go on
    assert fractions[-1] == 1.0 and fractions == sorted(fractions)


def test_an_error_in_the_progress_callback_propagates(shared_data):
    V, F, _ = read_mesh(shared_data / "cgal/man.off")
    calls = []

    def fail(fraction, stage):
        calls.append(stage)
        if len(calls) == 3:
            raise KeyError("stop here")

    with pytest.raises(KeyError, match="stop here"):
        voxels.voxelize(V, F, resolution=200, progress=fail)
    assert len(calls) == 3


def test_shell_arrays_are_read_only_views():
    V, F = unit_cube()
    shell = voxels.voxelize_shell(V, F, 0.25)
    assert shell.centers.shape == (len(shell), 3) and shell.closest_face.shape == (len(shell),)
    with pytest.raises(ValueError):
        shell.centers[0, 0] = 5.0
    centers = shell.centers
    del shell
    assert np.isfinite(centers).all()  # the view keeps its shell alive


def test_pca_frames_align_a_rotated_copy(shared_data):
    V, F, _ = read_mesh(shared_data / "cgal/cactus.off")
    h = voxels.voxel_size_for(V, 40)
    example = voxels.voxelize_shell(V, F, h)
    fe = voxels.pca_frame(example.centers)
    rng = np.random.default_rng(11)
    for _ in range(3):
        R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        R *= np.sign(np.linalg.det(R))
        target = voxels.voxelize_shell(V @ R.T + rng.normal(size=3) * 5, F, h)
        ft = voxels.align_frame(
            fe, example.centers, voxels.pca_frame(target.centers), target.centers
        )
        assert np.linalg.det(ft.axes) > 0.999
        mapped = voxels.from_unit_cube(fe, voxels.to_unit_cube(ft, target.centers))
        assert voxels.chamfer_distance(mapped, example.centers) < h
    unit = voxels.to_unit_cube(fe, example.centers)
    assert unit.min() == pytest.approx(0.0, abs=1e-12) and unit.max() == pytest.approx(
        1.0, abs=1e-12
    )
    with pytest.raises(ValueError, match="no points"):
        voxels.pca_frame(np.zeros((0, 3)))
    with pytest.raises(ValueError, match="finite"):
        voxels.pca_frame(np.full((4, 3), np.nan))


def prism(polygon, triangles, z0, z1):
    """A closed prism over a counter-clockwise polygon (its triangulation given), from z0 to z1."""
    n = len(polygon)
    P = np.asarray(polygon, float)
    V = np.vstack([np.c_[P, np.full(n, z0)], np.c_[P, np.full(n, z1)]])
    F = [[a, c, b] for a, b, c in triangles] + [[a + n, b + n, c + n] for a, b, c in triangles]
    for i in range(n):
        j = (i + 1) % n
        F += [[i, j, j + n], [i, j + n, i + n]]
    return V, np.array(F)


def l_slab():
    """The 10 x 2.5 x 0.6 L-shaped slab of the MST report: 3.8 voxels thick at resolution 64."""
    L = [[0, 0], [10, 0], [10, 1], [1.2, 1], [1.2, 2.5], [0, 2.5]]
    return prism(L, [(3, 4, 5), (3, 5, 0), (3, 0, 1), (3, 1, 2)], 0.0, 0.6)


def stepped_t():
    """A T whose bar (10 x 1.5, 2 thick) is mirror-symmetric along its length and whose stem
    (1.5 x 5, 1 thick) is flush with the bar's lower face: the longest axis has no skewness, the
    two others do, so the longest axis's sign follows from theirs (det = +1)."""
    bar = prism([[0, 5], [10, 5], [10, 6.5], [0, 6.5]], [(0, 1, 2), (0, 2, 3)], 0.0, 2.0)
    stem = prism([[4.25, 0], [5.75, 0], [5.75, 5], [4.25, 5]], [(0, 1, 2), (0, 2, 3)], 0.0, 1.0)
    return np.vstack([bar[0], stem[0]]), np.vstack([bar[1], stem[1] + len(bar[0])])


def check_rigid_copies_align(V, F, resolution, seed, trials=6):
    """Random rigid motions of (V, F) align back onto it: Chamfer below a voxel, and the aligned
    frame's axes are the example's axes rotated (the shapes have no proper symmetry)."""
    h = voxels.voxel_size_for(V, resolution)
    example = voxels.voxelize_shell(V, F, h)
    fe = voxels.pca_frame(example.centers)
    rng = np.random.default_rng(seed)
    for trial in range(trials):
        R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        R *= np.sign(np.linalg.det(R))
        target = voxels.voxelize_shell(V @ R.T + rng.normal(size=3) * 5, F, h)
        ft = voxels.align_frame(
            fe, example.centers, voxels.pca_frame(target.centers), target.centers
        )
        mapped = voxels.from_unit_cube(fe, voxels.to_unit_cube(ft, target.centers))
        chamfer = voxels.chamfer_distance(mapped, example.centers) / h
        assert chamfer < 1.0, f"trial {trial}: Chamfer {chamfer:.2f} voxels"
        error = np.linalg.norm(R @ fe.axes - ft.axes, axis=0)
        assert error.max() < 0.1, f"trial {trial}: axis errors {error}"
    return fe


def test_thin_l_slab_and_its_rigid_motions_align_back():
    fe = check_rigid_copies_align(*l_slab(), resolution=64, seed=3, trials=8)
    # The thin axis spans a few voxels: its skewness is voxel layering, not shape.
    assert fe.ambiguous[2] == 1


def test_a_shape_whose_longest_axis_is_ambiguous_aligns():
    fe = check_rigid_copies_align(*stepped_t(), resolution=64, seed=4)
    assert fe.ambiguous[0] == 1


def test_geodesics_on_a_plane_and_paths():
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    F = np.array([[0, 1, 2], [0, 2, 3]])
    h = 1 / 48
    shell = voxels.voxelize_shell(V, F, h)
    graph = voxels.ShellGraph(shell)
    src = shell.find(24, 24, 0)
    d = graph.distances(src)
    e = np.linalg.norm(shell.centers - shell.centers[src], axis=1)
    far = e > 8 * h
    rel = d[far] / e[far] - 1
    # The 26-neighbour metric overestimates by at most sqrt(1 + (sqrt 2 - 1)^2) - 1 = 8.24 %.
    assert rel.min() >= -1e-12 and rel.max() <= 0.0825 and rel.mean() < 0.08
    b = shell.find(47, 3, 0)
    path, length = graph.path(src, b)
    assert path[0] == src and path[-1] == b
    steps = np.abs(np.diff(shell.ijk[path], axis=0))
    assert steps.max() == 1 and steps.sum(axis=1).min() >= 1
    assert length == pytest.approx(h * np.sqrt(steps.sum(axis=1)).sum())
    assert length == pytest.approx(d[b])
    dist, nearest = graph.distances_multi([src, b])
    np.testing.assert_allclose(dist, np.minimum(d, graph.distances(b)))
    assert set(np.unique(nearest)) == {0, 1}
    with pytest.raises(ValueError, match="not a voxel index"):
        graph.distances(len(shell))
    with pytest.raises(ValueError):
        graph.path(-1, 0)


def run_cli(*args):
    env = dict(os.environ, PYTHONPATH=str(pathlib.Path(voxels.__file__).parents[1]))
    command = [sys.executable, "-m", "light_transfer", "voxelize", *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, env=env)


def test_command_line(shared_data, tmp_path):
    out = run_cli(shared_data / ROAD, "--resolution", 32)
    assert out.returncode == 0, out.stderr
    V, F, _ = read_mesh(shared_data / ROAD)
    count = len(voxels.voxelize(V, F, resolution=32))
    assert f"shell voxels: {count}" in out.stdout and "seconds:" in out.stdout
    missing = run_cli(tmp_path / "none.obj", "--resolution", 32)
    assert (
        missing.returncode == 2 and missing.stderr.count("\n") == 1 and "none.obj" in missing.stderr
    )
    budget = run_cli(shared_data / ROAD, "--resolution", 4000, "--budget", 1000)
    assert budget.returncode == 2 and "budget of 1000" in budget.stderr
