"""Congruent-mesh detection and the Embree SDF rays through the compiled module."""

import numpy as np
import pytest
from light_transfer import meshes


def _mesh(shared_data, name):
    V, F, _ = meshes.read_mesh(shared_data / name)
    m = meshes.intake(V, F)
    return m.V, m.F


def _rotation(seed):
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def test_copies_map_back_through_the_returned_similarity(native, shared_data):
    V, F = _mesh(shared_data, "cgal/cactus.off")
    W, G = _mesh(shared_data, "kenney_graveyard_kit/obj/lanternSingle.obj")
    R = _rotation(3)
    mirror = _rotation(4) @ np.diag([1.0, 1.0, -1.0])
    mirrored = meshes.intake(0.5 * V @ mirror.T, F)
    stretched = V * np.array([1.0, 1.0, 1.2])
    found = native.find_congruent_meshes(
        [(V, F), (W, G), (2.0 * V @ R.T + [1, 2, 3], F), (mirrored.V, mirrored.F), (stretched, F)]
    )
    assert [c["representative"] for c in found] == [0, 1, 0, 0, 4]
    assert [c["mirrored"] for c in found] == [False, False, False, True, False]
    moved = found[2]
    assert moved["scale"] == pytest.approx(2.0)
    np.testing.assert_allclose(moved["rotation"], R, atol=1e-9)
    back = moved["scale"] * V @ moved["rotation"].T + moved["translation"]
    np.testing.assert_allclose(back, 2.0 * V @ R.T + [1, 2, 3], atol=1e-9)
    assert np.linalg.det(found[3]["rotation"]) == pytest.approx(-1.0)
    without = native.find_congruent_meshes(
        [(V, F), (mirrored.V, mirrored.F)], allow_reflection=False
    )
    assert without[1]["representative"] == 1
    with pytest.raises(ValueError, match="congruent meshes"):
        native.find_congruent_meshes([(V, F)], tolerance=-1.0)


def test_embree_rays_equal_cgal_sdf_values(native, shared_data):
    V, F = _mesh(shared_data, "cgal/hand.off")
    ours = native.sdf_ray_values(V, F)
    cgal = native.cgal_sdf_values(V, F)
    assert ((ours < 0) == (cgal < 0)).all()
    np.testing.assert_allclose(ours, cgal, rtol=1e-6, atol=1e-9 * np.abs(cgal).max())
