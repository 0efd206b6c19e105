"""The local signed distance of steps 5-6 (usdgarment/dress/_posed_surface.py) against
libigl's exact distance and winding-number sign."""

import multiprocessing
import os

import igl
import numpy as np
import pytest
import trimesh

from usdgarment.dress import _posed_surface as posed_surface
from usdgarment.dress._posed_surface import PosedSurface


def _exact(P, V, F):
    d2, _, C = igl.point_mesh_squared_distance(P, V, F)
    inside = igl.fast_winding_number(V, F, P) >= 0.5
    return np.where(inside, -1.0, 1.0) * np.sqrt(d2), C


@pytest.fixture(scope="module")
def sphere():
    m = trimesh.creation.icosphere(subdivisions=3, radius=10.0)
    return np.asarray(m.vertices, float), np.asarray(m.faces, np.int64)


def test_signed_distance_is_exact_near_a_closed_mesh(sphere):
    V, F = sphere
    S = PosedSurface(F, len(V))
    S.set_points(V)
    rng = np.random.default_rng(2)
    u = rng.normal(size=(3000, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    P = u * rng.uniform(8.0, 12.0, size=(3000, 1))
    d, C, N = S.signed_distance(P, k=2)
    ref, Cref = _exact(P, V, F)
    assert np.allclose(d, ref, atol=1e-9)
    assert np.allclose(C, Cref, atol=1e-9)
    assert np.allclose(np.linalg.norm(N, axis=1), 1.0)
    assert np.all(np.einsum("ij,ij->i", N, u) > 0.9)  # outward
    assert S.conflicts == 0


def test_points_beyond_reach_are_not_searched(sphere):
    V, F = sphere
    S = PosedSurface(F, len(V))
    S.set_points(V)
    d, C, _ = S.signed_distance(np.array([[0.0, 0.0, 30.0], [0.0, 0.0, 10.5]]), reach=3.0)
    assert np.isinf(d[0]) and np.isnan(C[0]).all()
    assert d[1] == pytest.approx(_exact(np.array([[0.0, 0.0, 10.5]]), V, F)[0][0])


def test_self_intersection_is_seen(sphere):
    """Two overlapping spheres as one mesh (a posed body that intersects itself). Near the
    circle where the sheets cross, the two nearest vertices lie on different spheres:
    the points some one-ring puts inside are inside (winding number), and the
    disagreement is counted, which is what sends a pose to the exact pass. (Deep in the
    overlap, with both nearest vertices on the inner sheet, the local sign can be wrong
    without a conflict; the garment reaches such places only by crossing the circle.)"""
    V, F = sphere
    V2 = np.concatenate([V, V + [15.0, 0.0, 0.0]])
    F2 = np.concatenate([F, F + len(V)])
    S = PosedSurface(F2, len(V2))
    S.set_points(V2)
    # The spheres cross on the circle x = 7.5, radius sqrt(100 - 7.5^2) in the y-z plane.
    rng = np.random.default_rng(3)
    t = rng.uniform(0, 2 * np.pi, 2000)
    r = np.sqrt(100 - 7.5**2)
    P = np.stack([np.full_like(t, 7.5), r * np.cos(t), r * np.sin(t)], 1)
    P += rng.uniform(-1.0, 1.0, P.shape)
    d, C, _ = S.signed_distance(P, k=2)
    ref, _ = _exact(P, V2, F2)
    assert S.conflicts > 20
    assert np.all(ref[d < 0] < 1e-9)  # no point outside called inside
    # The only misses are inside points whose closest sheet is an inner one (the part
    # of one sphere inside the other).
    Cm = C[(d > 0) & (ref < 0)]
    assert len(Cm) and np.all(np.linalg.norm(Cm, axis=1) < 10.0 + 1e-6)
    assert np.all(np.linalg.norm(Cm - [15.0, 0.0, 0.0], axis=1) < 10.0 + 1e-6)
    # Away from the crossing there is nothing to see.
    far = np.array([[20.0, 0.0, 10.5], [-10.5, 0.0, 0.0]])
    S.signed_distance(far, k=2)
    assert S.conflicts == 0


def test_set_points_follows_the_pose(sphere):
    V, F = sphere
    S = PosedSurface(F, len(V))
    S.set_points(V)
    S.set_points(V * 0.5 + [1.0, 2.0, 3.0])
    d, _, _ = S.signed_distance(np.array([[1.0, 2.0, 8.5]]))
    ref, _ = _exact(np.array([[1.0, 2.0, 8.5]]), V * 0.5 + [1.0, 2.0, 3.0], F)
    assert d[0] == pytest.approx(ref[0])


def test_a_stray_vertex_is_not_searched(sphere):
    """A point of the mesh that no triangle uses (has no one-ring) is never the nearest."""
    V, F = sphere
    V2 = np.concatenate([V, [[0.0, 0.0, 10.6]]])
    S = PosedSurface(F, len(V2))
    S.set_points(V2)
    P = np.array([[0.0, 0.0, 10.55], [0.0, 0.0, 9.5]])
    d, _, _ = S.signed_distance(P)
    ref, _ = _exact(P, V, F)
    np.testing.assert_allclose(d, ref, atol=1e-9)
    _, j = S.nearest(P, 2)
    assert np.all(j < len(V))


@pytest.mark.parametrize("forked", [False, True])
def test_nearest_matches_a_brute_force_search(sphere, forked, monkeypatch):
    """The k nearest vertices within reach, and none (inf, ``n_points``) past the reach or
    past the mesh's vertex count (pykdtree returns a sentinel there, not inf); the same
    with scipy's tree, which a forked process uses."""
    monkeypatch.setattr(posed_surface, "_FORKED", forked)
    V, F = sphere
    S = PosedSurface(F, len(V))
    S.set_points(V)
    rng = np.random.default_rng(5)
    P = rng.uniform(-14.0, 14.0, size=(500, 3))
    dist, j = S.nearest(P, 3, reach=4.0)
    D = np.linalg.norm(P[:, None] - V[None], axis=2)
    ref = np.sort(D, axis=1)[:, :3]
    within = ref < 4.0
    assert within.any() and (~within).any()
    np.testing.assert_allclose(dist[within], ref[within], atol=1e-12)
    np.testing.assert_allclose(
        D[np.arange(500)[:, None], np.minimum(j, len(V) - 1)][within], ref[within]
    )
    assert np.all(np.isinf(dist[~within])) and np.all(j[~within] == len(V))
    tri = PosedSurface(np.array([[0, 1, 2]]), 3)
    tri.set_points(np.eye(3))
    d5, j5 = tri.nearest(np.zeros((1, 3)), 5)
    assert np.all(np.isfinite(d5[0, :3])) and np.all(np.isinf(d5[0, 3:]))
    assert np.all(j5[0, 3:] == 3)


_INHERITED = {}  # what a forked child finds in its copy of this process


def _child_nearest():
    S, P = _INHERITED["surface"], _INHERITED["points"]
    before = S.nearest(P, 2)  # the tree built before the fork
    S.set_points(S.points)
    return before, S.nearest(P, 2)


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_forked_process_can_query(sphere):
    """GNU OpenMP's thread pool (pykdtree's queries) does not survive a fork: a child's
    query on it would hang. A forked process uses scipy's tree, the same neighbours."""
    V, F = sphere
    S = PosedSurface(F, len(V))
    S.set_points(V)
    P = np.random.default_rng(7).uniform(-12.0, 12.0, size=(20000, 3))
    ref = S.nearest(P, 2)  # starts the OpenMP threads in this process
    _INHERITED.update(surface=S, points=P)
    with multiprocessing.get_context("fork").Pool(1) as workers:
        before, after = workers.apply_async(_child_nearest).get(timeout=60)
    for got in (before, after):
        np.testing.assert_array_equal(got[1], ref[1])
        np.testing.assert_allclose(got[0], ref[0], rtol=0, atol=1e-12)


def test_a_posed_surface_pickles(sphere):
    """A posed surface (a Dressing holds one) pickles, k-d tree and all: the tree is made
    again from its points on first use, the same neighbours."""
    import pickle

    V, F = sphere
    S = PosedSurface(F, len(V))
    with pytest.raises(ValueError, match="no posed points"):
        S.nearest(V[:2])
    S.set_points(V)
    P = np.random.default_rng(8).uniform(-12.0, 12.0, size=(300, 3))
    ref = S.nearest(P, 2)
    got = pickle.loads(pickle.dumps(S)).nearest(P, 2)
    np.testing.assert_array_equal(got[1], ref[1])
    np.testing.assert_array_equal(got[0], ref[0])


def test_values_are_interpolated_at_the_closest_point(sphere):
    """``values``: a per-vertex quantity read at the closest point (barycentric): a linear
    function of the vertex positions comes back as that function of the closest point."""
    V, F = sphere
    S = PosedSurface(F, len(V))
    S.set_points(V)
    rng = np.random.default_rng(3)
    u = rng.normal(size=(500, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    P = u * rng.uniform(8.0, 12.0, size=(500, 1))
    a = np.array([0.3, -1.0, 2.0])
    d, C, N, val = S.signed_distance(P, k=2, values=V @ a + 5.0)
    np.testing.assert_allclose(val, C @ a + 5.0, atol=1e-9)


def test_medial_depth_of_a_sphere_is_its_radius(sphere):
    """The rest medial depth (step 5's release) of a 10 cm sphere's surface: its radius,
    within the field's voxel."""
    from usdgarment.body.distance_field import DistanceField
    from usdgarment.dress.collisions import medial_depth

    V, F = sphere
    field = DistanceField.from_mesh(V, F, voxel=1.0)
    S = PosedSurface(F, len(V))
    S.set_geometry(V)
    m = medial_depth(field, S.points, S.vertex_normals)
    assert np.all(np.abs(m - 10.0) < 1.0), (m.min(), m.max())
