"""SDF segmentation through the Python layer: the Princeton benchmark, the map back to input
faces, the segment command, and errors."""

import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from light_transfer import meshes, segmentation

# Bound on the mean Rand Index error over the 53 Princeton meshes with the default parameters
# (k = 5, lambda = 0.08, min_part_area = 0.005, merge_contrast = 0.5, concavity_weight = 5, the
# concavity being the boundary's mean concave dihedral angle): issue 10's goal.  Measured with
# CGAL 5.5.1: 0.1887 (benchmarks/bench_segmentation.py; session 4's merging, with convex edges
# cancelling concave ones at 0.2 / 2, gave 0.2144; session 3's defaults, without merging,
# 0.2515; lambda = 0.26 gave 0.360).  The trivial baselines computed below are 0.639 (one
# segment) and 0.417 (random labels).
PRINCETON_BOUND = 0.20


def rand_index_error(a, b):
    """Fraction of face pairs on which the labelings a and b disagree about same/different
    segment, from the contingency table (O(n) memory, no pair loop)."""
    _, a = np.unique(np.asarray(a), return_inverse=True)
    _, b = np.unique(np.asarray(b), return_inverse=True)
    joint = np.bincount(a * (b.max() + 1) + b).astype(np.float64)

    def pairs(counts):
        return float((counts * (counts - 1) / 2).sum())

    n = len(a)
    same_a = pairs(np.bincount(a).astype(np.float64))
    same_b = pairs(np.bincount(b).astype(np.float64))
    return (same_a + same_b - 2 * pairs(joint)) / (n * (n - 1) / 2)


def test_rand_index_error_known_answers():
    assert rand_index_error([0, 0, 1, 1], [5, 5, 7, 7]) == 0.0  # same partition, other names
    # [0,0,1,1] vs [0,1,1,1]: pairs (0,1) (0,2)... 6 pairs; they disagree on (0,1), (1,2), (1,3).
    assert rand_index_error([0, 0, 1, 1], [0, 1, 1, 1]) == pytest.approx(3 / 6)
    rng = np.random.default_rng(1)
    a, b = rng.integers(0, 4, 60), rng.integers(0, 3, 60)
    brute = np.mean([(a[i] == a[j]) != (b[i] == b[j]) for i in range(60) for j in range(i + 1, 60)])
    assert rand_index_error(a, b) == pytest.approx(brute)


def _princeton_case(off, seg_dir):
    humans = [np.loadtxt(path, dtype=np.int64) for path in sorted(seg_dir.glob("*.seg"))]
    V, F, _ = meshes.read_mesh(off)
    result = segmentation.segment(V, F)
    assert len(result.labels) == len(F) == len(humans[0])
    rng = np.random.default_rng(int(off.stem))
    random = rng.integers(0, result.part_count, len(F))
    ours = np.mean([rand_index_error(result.labels, h) for h in humans])
    one = np.mean([rand_index_error(np.zeros(len(F), int), h) for h in humans])
    rand = np.mean([rand_index_error(random, h) for h in humans])
    return off.stem, ours, one, rand, result.part_count


def test_princeton_rand_index(princeton_data, capsys, record_property):
    root = princeton_data
    offs = sorted((root / "off").glob("*.off"), key=lambda p: int(p.stem))
    assert len(offs) == 53
    threads = max(2, os.cpu_count() or 1)  # the native calls release the GIL
    with ThreadPoolExecutor(threads) as pool:
        cases = list(pool.map(lambda off: _princeton_case(off, root / "seg" / off.stem), offs))
    ours = np.array([c[1] for c in cases])
    one = np.array([c[2] for c in cases])
    rand = np.array([c[3] for c in cases])
    record_property("princeton_rand_index_error_mean", float(ours.mean()))
    with capsys.disabled():
        print(
            f"\nPrinceton subset ({len(cases)} meshes): mean Rand Index error {ours.mean():.4f} "
            f"(one segment {one.mean():.4f}, random labels {rand.mean():.4f}); "
            f"median parts {np.median([c[4] for c in cases]):.0f}"
        )
    assert ours.mean() < PRINCETON_BOUND
    assert ours.mean() < 0.7 * min(one.mean(), rand.mean())
    # The hand that lambda = 0.26 collapses into one part is split as people do.
    hand = dict((c[0], c[1]) for c in cases)["185"]
    assert hand < 0.3


def _vertex_components(F, n):
    """Connected components of the faces of F (n vertices) through shared vertices."""
    parent = np.arange(n)

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for a, b, c in F:
        for u, v in ((a, b), (b, c)):
            ru, rv = find(u), find(v)
            if ru != rv:
                parent[max(ru, rv)] = min(ru, rv)
    return np.array([find(a) for a, _, _ in F])


@pytest.mark.parametrize("name", ["garage", "small-a", "small-b", "small-c", "small-d"])
def test_buildings_do_not_shatter_into_wall_fragments(shared_data, name):
    # The Kenney city-builder buildings are 9-11 separate pieces (walls block, roof, door,
    # awnings...), and a piece cannot share a part with another.  The walls block, the piece
    # with the largest area, stays in at most 4 parts (measured 1, 2, 2, 4, 2: the window
    # recesses behind concave creases; k = 3 with lambda = 0.03 gives 1, 5, 7, 9, 4), and the
    # whole building has at most 5 parts more than pieces (measured 2-5 more).
    V, F, _ = meshes.read_mesh(shared_data / "kenney_city_builder" / "obj" / f"building-{name}.obj")
    mesh = meshes.intake(V, F)
    result = segmentation.segment(V, F)
    labels = result.labels[mesh.face_to_input]
    piece = _vertex_components(mesh.F, len(mesh.V))
    a, b, c = (mesh.V[mesh.F[:, i]] for i in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    pieces, piece = np.unique(piece, return_inverse=True)
    walls = np.argmax(np.bincount(piece, area))
    assert len(np.unique(labels[piece == walls])) <= 4
    assert result.part_count <= len(pieces) + 5
    # Parts never straddle two pieces.
    assert all(len(np.unique(piece[labels == p])) == 1 for p in range(result.part_count))


def test_merging_similar_parts_only_joins_neighbours(shared_data):
    from light_transfer._native_loader import native

    V, F, _ = meshes.read_mesh(shared_data / "cgal" / "hand.off")
    mesh = meshes.intake(V, F)
    sdf = native().shape_diameter(mesh.V, mesh.F)
    plain, _, plain_count = native().segment_from_sdf(mesh.V, mesh.F, sdf, merge_contrast=0.0)
    merged, _, merged_count = native().segment_from_sdf(mesh.V, mesh.F, sdf)
    everything, _, one = native().segment_from_sdf(mesh.V, mesh.F, sdf, merge_contrast=10.0,
                                                   concavity_weight=0.0)
    assert one == 1
    assert 2 <= merged_count < plain_count
    # Merging coarsens: every part before lies inside one part after.
    plain, merged = np.asarray(plain), np.asarray(merged)
    assert all(len(np.unique(merged[plain == p])) == 1 for p in range(plain_count))
    with pytest.raises(ValueError, match="merge_contrast"):
        native().segment_from_sdf(mesh.V, mesh.F, sdf, merge_contrast=-1.0)


def test_labels_follow_input_faces(shared_data):
    V, F, _ = meshes.read_mesh(shared_data / "cgal" / "cactus.off")
    base = segmentation.segment(V, F)
    assert base.labels.dtype == np.int32 and len(base.labels) == len(F)
    assert base.part_count == base.labels.max() + 1
    assert np.all(np.isfinite(base.sdf)) and np.all(base.sdf > 0)
    # The same surface as an unwelded soup, faces shuffled: the same parts, per input face.
    rng = np.random.default_rng(3)
    order = rng.permutation(len(F))
    soup_V = V[F[order].ravel()]
    soup_F = np.arange(3 * len(F)).reshape(-1, 3)
    soup = segmentation.segment(soup_V, soup_F)
    assert soup.part_count == base.part_count
    assert rand_index_error(soup.labels, base.labels[order]) < 0.01
    np.testing.assert_allclose(np.median(soup.sdf), np.median(base.sdf), rtol=0.02)
    # Deterministic.
    again = segmentation.segment(V, F)
    np.testing.assert_array_equal(again.labels, base.labels)
    np.testing.assert_array_equal(again.sdf, base.sdf)


def test_degenerate_faces_get_minus_one(shared_data):
    V, F, _ = meshes.read_mesh(shared_data / "cgal" / "cactus.off")
    F = np.vstack([F, [[0, 0, 1]]])
    result = segmentation.segment(V, F)
    assert result.labels[-1] == -1 and np.isnan(result.sdf[-1])
    assert np.all(result.labels[:-1] >= 0)


@pytest.mark.parametrize(
    "V, F, options, message",
    [
        (np.zeros((0, 3)), np.zeros((0, 3), int), {}, "no vertices"),
        (np.array([[0.0, 0, 0], [1, 0, 0], [0, np.nan, 0]]), [[0, 1, 2]], {}, "non-finite"),
        (np.eye(3), [[0, 1, 5]], {}, "out of range"),
        (np.eye(3), [[0, 1, 2]], {"clusters": 0}, "clusters"),
        (np.eye(3), [[0, 1, 2]], {"smoothing": 2.0}, "smoothing"),
        (np.eye(3), [[0, 1, 2]], {"min_part_area": 0.9}, "min_part_area"),
        (np.eye(3), [[0, 1, 2]], {"rays": 0}, "rays"),
    ],
)
def test_bad_input_raises_value_error(V, F, options, message):
    with pytest.raises(ValueError, match=message):
        segmentation.segment(V, F, **options)


def _cli(*args):
    env = dict(os.environ)
    return subprocess.run(
        [sys.executable, "-m", "light_transfer", "segment", *map(str, args)],
        capture_output=True,
        text=True,
        env=env,
    )


def test_cli_writes_one_label_per_file_face(shared_data, tmp_path):
    out = tmp_path / "labels.seg"
    off = shared_data / "cgal" / "hand.off"
    done = _cli(off, "--out", out, "--clusters", 5, "--smoothing", 0.1)
    assert done.returncode == 0, done.stderr
    labels = np.loadtxt(out, dtype=int)
    assert len(labels) == len(meshes.read_mesh(off)[1])
    V, F, _ = meshes.read_mesh(off)
    np.testing.assert_array_equal(labels, segmentation.segment(V, F, smoothing=0.1).labels)
    # Polygons: one line per polygon of the file, not per triangle.
    V, F, _ = meshes.read_mesh(shared_data / "cgal" / "cactus.off")
    quads = tmp_path / "cactus_quads.obj"
    lines = [f"v {x} {y} {z}" for x, y, z in V]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in F[2:]]
    lines.append(f"f {F[0][0] + 1} {F[0][1] + 1} {F[0][2] + 1}")
    quads.write_text("\n".join(lines) + "\n")
    done = _cli(quads, "--out", out, "--min-part-area", 0.01)
    assert done.returncode == 0, done.stderr
    assert len(out.read_text().splitlines()) == len(F) - 1


def test_cli_missing_or_broken_file_exits_2(tmp_path):
    done = _cli(tmp_path / "missing.off", "--out", tmp_path / "x.seg")
    assert done.returncode == 2
    assert "missing.off" in done.stderr and len(done.stderr.strip().splitlines()) == 1
    broken = tmp_path / "broken.off"
    broken.write_text("OFF\n3 1 0\n0 0 0\n")
    done = _cli(broken, "--out", tmp_path / "x.seg")
    assert done.returncode == 2
    assert "broken.off" in done.stderr and len(done.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x.seg").exists()


def test_cli_gives_degenerate_polygons_a_neighbour_part(shared_data, tmp_path):
    V, F, _ = meshes.read_mesh(shared_data / "cgal" / "cactus.off")
    soup = tmp_path / "cactus_degenerate.obj"
    lines = [f"v {x} {y} {z}" for x, y, z in V]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in F]
    lines.append(f"f {F[5][0] + 1} {F[5][0] + 1} {F[5][1] + 1}")  # zero area, beside face 5
    soup.write_text("\n".join(lines) + "\n")
    out = tmp_path / "labels.seg"
    done = _cli(soup, "--out", out)
    assert done.returncode == 0, done.stderr
    labels = np.loadtxt(out, dtype=int)
    assert len(labels) == len(F) + 1
    assert labels.min() >= 0
    assert labels[-1] == labels[5]
