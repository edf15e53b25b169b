"""Mesh reading and intake through the Python layer: maps back to input faces, clear errors."""

import numpy as np
import pytest
from light_transfer import meshes

TRIANGLE_V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
TRIANGLE_F = np.array([[0, 1, 2]])


def test_read_mesh_types_and_polygon_map(shared_data, tmp_path):
    V, F, face_to_input = meshes.read_mesh(shared_data / "cgal" / "cactus.off")
    assert V.dtype == np.float64 and V.shape[1] == 3
    assert F.dtype == np.int32 and F.shape[1] == 3
    assert face_to_input.dtype == np.int32
    np.testing.assert_array_equal(face_to_input, np.arange(len(F)))  # all triangles already
    # Quads and a hexagon are fan-triangulated; every triangle names its polygon.
    path = tmp_path / "quads.obj"
    path.write_text(
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nv 3 0.5 0\n"
        "f 1 2 3 4\nf 2 5 6 3\nf 1 2 5 7 6 3\n"
    )
    mesh = meshes.read_mesh_file(path)
    assert mesh.polygon_count == 3
    np.testing.assert_array_equal(mesh.face_to_input, [0, 0, 1, 1, 2, 2, 2, 2])


def test_read_missing_or_broken_file_names_the_path(tmp_path):
    missing = tmp_path / "missing.obj"
    with pytest.raises(ValueError, match="missing.obj"):
        meshes.read_mesh(missing)
    broken = tmp_path / "broken.ply"
    broken.write_text("ply\nthis is not a ply file\n")
    with pytest.raises(ValueError, match="broken.ply"):
        meshes.read_mesh(broken)


def test_every_kenney_face_is_kept(shared_data):
    for path in sorted(shared_data.glob("kenney_*/obj/*.obj")):
        V, F, _ = meshes.read_mesh(path)
        result = meshes.intake(V, F)
        a, b, c = (V[F[:, i]] for i in range(3))
        area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
        kept = result.input_to_face >= 0
        # Only zero-area faces are dropped; each kept face appears exactly once.
        assert np.all(area[~kept] < 1e-9), path.name
        assert kept.sum() == len(result.F), path.name
        np.testing.assert_array_equal(
            result.face_to_input[result.input_to_face[kept]], np.flatnonzero(kept)
        )
        assert result.dropped_degenerate == (~kept).sum()


def test_intake_welds_a_soup():
    # Two triangles of a square given with six separate vertices weld to four.
    V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 0, 0], [1, 1, 0], [0, 1, 0]])
    F = np.array([[0, 1, 2], [3, 4, 5]])
    result = meshes.intake(V, F)
    assert len(result.V) == 4 and len(result.F) == 2
    assert result.welded_vertices == 2
    assert len(set(result.F[0]) & set(result.F[1])) == 2


@pytest.mark.parametrize(
    "V, F, message",
    [
        (np.zeros((0, 3)), np.zeros((0, 3), int), "no vertices"),
        (TRIANGLE_V, np.zeros((0, 3), int), "no faces"),
        (np.array([[0.0, 0, 0], [1, 0, 0], [np.nan, 1, 0]]), TRIANGLE_F, "non-finite"),
        (np.array([[0.0, 0, 0], [1, 0, 0], [np.inf, 1, 0]]), TRIANGLE_F, "non-finite"),
        (TRIANGLE_V, np.array([[0, 1, 3]]), "out of range"),
        (TRIANGLE_V, np.array([[0, -1, 2]]), "out of range"),
        (TRIANGLE_V, np.array([[0, 1, 2**40]]), "out of range"),
        (np.array([[0.0, 0, 0], [1, 1, 1], [2, 2, 2]]), TRIANGLE_F, "non-degenerate"),
        (TRIANGLE_V[:, :2], TRIANGLE_F, "shape"),
        (TRIANGLE_V, np.array([0, 1, 2]), "shape"),
    ],
)
def test_bad_input_raises_value_error(V, F, message):
    with pytest.raises(ValueError, match=message):
        meshes.intake(V, F)


def test_a_turned_mesh_drops_the_faces_its_original_drops(shared_data):
    # The Kenney lanterns have faces whose corners are exactly collinear; turned 37 degrees they
    # are collinear only up to rounding, and were kept (4 of the single lantern's 8), so that a
    # turned copy was cut into other parts than its original.
    from shapes import rotation

    path = shared_data / "kenney_graveyard_kit" / "obj" / "lanternDouble.obj"
    V, F, _ = meshes.read_mesh(path)
    square = meshes.intake(V, F)
    assert square.dropped_degenerate > 0
    for axis, degrees in (((1, 0, 0), 37), ((0.3, 0.5, 0.8), 71)):
        R = rotation(axis, np.radians(degrees))
        turned = meshes.intake(V @ R.T + [1e3, -2e3, 5e2], F)
        assert turned.dropped_degenerate == square.dropped_degenerate
        np.testing.assert_array_equal(turned.input_to_face >= 0, square.input_to_face >= 0)
        assert len(turned.F) == len(square.F) and turned.split_vertices == square.split_vertices
