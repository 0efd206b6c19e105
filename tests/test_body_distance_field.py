"""Tests for usdgarment.body.distance_field (Sec. 3, Sec. 6.2)."""

import numpy as np
import pytest
import trimesh

from usdgarment.body import DistanceField

VOXEL = 1.0


def _segment_distance(P, A, B):
    """(k,m) distance from points (k,3) to segments A-B (m,3)."""
    ab = B - A
    t = np.einsum("kmj,mj->km", P[:, None, :] - A[None], ab) / np.maximum((ab * ab).sum(1), 1e-300)
    t = np.clip(t, 0.0, 1.0)
    Q = A[None] + t[..., None] * ab[None]
    return np.linalg.norm(P[:, None, :] - Q, axis=2)


def _oracle_unsigned(V, F, P):
    """Brute-force distance from points to a mesh: plane inside the triangle, else edges.

    Independent of the Voronoi-region walk used by the library.
    """
    A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    n = np.cross(B - A, C - A)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    h = np.einsum("kmj,mj->km", P[:, None, :] - A[None], n)
    proj = P[:, None, :] - h[..., None] * n[None]
    inside = np.ones(h.shape, dtype=bool)
    for p, q in ((A, B), (B, C), (C, A)):
        edge_side = np.einsum("kmj,mj->km", np.cross(q - p, proj - p[None]), n)
        inside &= edge_side >= 0
    edges = np.minimum.reduce(
        [_segment_distance(P, A, B), _segment_distance(P, B, C), _segment_distance(P, C, A)]
    )
    return np.where(inside, np.abs(h), edges).min(axis=1)


def _sphere(radius=10.0, subdivisions=3):
    m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    return np.asarray(m.vertices), np.asarray(m.faces, dtype=np.int64)


def _convex_signed(V, F, P):
    """Exact signed distance to a closed convex mesh."""
    A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    n = np.cross(B - A, C - A)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    inside = (np.einsum("kmj,mj->km", P[:, None, :] - A[None], n) < 0).all(axis=1)
    return np.where(inside, -1.0, 1.0) * _oracle_unsigned(V, F, P)


def _box_signed(P, half):
    """Analytic signed distance to an axis-aligned box centred at 0."""
    q = np.abs(P) - half
    return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)


@pytest.fixture(scope="module")
def sphere_field():
    V, F = _sphere()
    return V, F, DistanceField.from_mesh(V, F, VOXEL, margin=6.0)


def test_oracle_matches_trimesh():
    V, F = _sphere(subdivisions=1)
    P = np.random.default_rng(3).uniform(-15, 15, (200, 3))
    _, dist, _ = trimesh.proximity.closest_point(trimesh.Trimesh(V, F, process=False), P)
    np.testing.assert_allclose(_oracle_unsigned(V, F, P), dist, atol=1e-9)


def test_grid_geometry(sphere_field):
    V, _, df = sphere_field
    assert df.grid.shape == df.shape
    assert df.voxel == VOXEL
    lo, hi = df.bounds
    assert np.all(lo <= V.min(axis=0) - 6.0 + 1e-9) and np.all(hi >= V.max(axis=0) + 6.0 - 1e-9)
    # Grid samples reproduce the stored values exactly.
    ijk = np.array([[3, 4, 5], [10, 11, 12], [0, 0, 0]])
    np.testing.assert_allclose(df.sample(df.origin + VOXEL * ijk), df.grid[tuple(ijk.T)])


def test_sphere_sign_and_accuracy(sphere_field):
    V, F, df = sphere_field
    rng = np.random.default_rng(0)
    P = rng.uniform(-17.0, 17.0, (1500, 3))  # band, far inside, far outside in the grid
    exact = _convex_signed(V, F, P)
    d = df.sample(P)
    assert np.abs(d - exact).max() < 0.5 * VOXEL
    clear = np.abs(exact) > 0.5 * VOXEL
    np.testing.assert_array_equal(np.sign(d[clear]), np.sign(exact[clear]))
    assert (d[np.linalg.norm(P, axis=1) < 8.0] < 0).all()


def test_outside_grid_is_extrapolated(sphere_field):
    V, F, df = sphere_field
    rng = np.random.default_rng(1)
    direction = rng.normal(size=(300, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    P = direction * rng.uniform(28.0, 60.0, (300, 1))
    lo, hi = df.bounds
    assert (np.any(P < lo, axis=1) | np.any(P > hi, axis=1)).all()
    d = df.sample(P)
    exact = _oracle_unsigned(V, F, P)
    assert np.abs(d - exact).max() < 0.5 * VOXEL
    assert (d >= exact - 1e-9).all()  # an upper bound outside the grid


def test_box_accuracy_with_sharp_edges():
    half = np.array([6.0, 4.0, 3.0])
    m = trimesh.creation.box(extents=2 * half)
    V, F = np.asarray(m.vertices), np.asarray(m.faces, dtype=np.int64)
    df = DistanceField.from_mesh(V, F, VOXEL, margin=4.0)
    P = np.random.default_rng(2).uniform(-9.0, 9.0, (3000, 3))
    exact = _box_signed(P, half)
    d = df.sample(P)
    assert np.abs(d - exact).max() < 0.5 * VOXEL
    clear = np.abs(exact) > 0.5 * VOXEL
    np.testing.assert_array_equal(np.sign(d[clear]), np.sign(exact[clear]))
    # The grid samples themselves are exact where the closest point is found in the band.
    ijk = np.argwhere(np.abs(df.grid) < 1.5)
    X = df.origin + VOXEL * ijk
    np.testing.assert_allclose(df.grid[tuple(ijk.T)], _box_signed(X, half), atol=1e-9)


def test_gradient_is_unit_and_outward(sphere_field):
    _, _, df = sphere_field
    rng = np.random.default_rng(4)
    direction = rng.normal(size=(500, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    P = direction * rng.uniform(8.5, 12.0, (500, 1))  # within 1.5 cm of the surface
    g = df.gradient(P)
    np.testing.assert_allclose(np.linalg.norm(g, axis=1), 1.0, atol=1e-12)
    assert (np.einsum("ij,ij->i", g, direction) > 0.95).all()
    far = direction * 40.0  # outside the grid box too
    assert (np.einsum("ij,ij->i", df.gradient(far), direction) > 0.95).all()


def test_push_out_reaches_clearance(sphere_field):
    _, _, df = sphere_field
    rng = np.random.default_rng(5)
    P = rng.uniform(-12.0, 12.0, (2000, 3))
    P[0] = 0.0  # the centre, where the gradient vanishes
    clearance = 1.0
    Q = df.push_out(P, clearance)
    assert (df.sample(Q) >= clearance).all()
    untouched = df.sample(P) >= clearance
    assert untouched.any()
    np.testing.assert_array_equal(Q[untouched], P[untouched])
    # Points move outward, not through the body to the far side.
    moved = ~untouched & (np.linalg.norm(P, axis=1) > 2.0)
    cos = np.einsum("ij,ij->i", P[moved], Q[moved]) / (
        np.linalg.norm(P[moved], axis=1) * np.linalg.norm(Q[moved], axis=1)
    )
    assert (cos > 0.95).all()


def test_closest_surface_point(sphere_field):
    V, F, df = sphere_field
    P = np.random.default_rng(6).uniform(-12.0, 12.0, (500, 3))
    s = df.closest_surface_point(P)
    exact = _oracle_unsigned(V, F, P)
    np.testing.assert_allclose(s.distance, exact, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(P - s.points, axis=1), s.distance, atol=1e-9)
    corners = V[F[s.triangles]]
    np.testing.assert_allclose(np.einsum("kc,kcj->kj", s.barycentric, corners), s.points)


def test_small_hole_keeps_signs():
    V, F = _sphere()
    closed = DistanceField.from_mesh(V, F, VOXEL, margin=6.0)
    centroids = V[F].mean(axis=1)
    hole = np.linalg.norm(centroids - np.array([0.0, 0.0, 10.0]), axis=1) < 1.3
    assert 0 < hole.sum() < 20
    df = DistanceField.from_mesh(V, F[~hole], VOXEL, margin=6.0)
    P = np.random.default_rng(7).uniform(-16.0, 16.0, (1000, 3))
    rim = V[np.unique(F[hole])]
    near_rim = np.linalg.norm(P[:, None, :] - rim[None], axis=2).min(axis=1) < 2.0
    exact = _convex_signed(V, F, P)
    keep = ~near_rim & (np.abs(exact) > 0.5 * VOXEL)
    np.testing.assert_array_equal(np.sign(df.sample(P[keep])), np.sign(exact[keep]))
    # The cone behind the hole is inside, as with the closed sphere.
    behind = np.array([[0.0, 0.0, z] for z in (2.0, 5.0, 7.0)])
    assert (df.sample(behind) < 0).all()
    assert (closed.sample(behind) < 0).all()
    exact = _oracle_unsigned(V, F[~hole], P[keep])
    assert np.abs(np.abs(df.sample(P[keep])) - exact).max() < 0.5 * VOXEL


def test_self_intersecting_union_is_signed_as_the_union():
    a = trimesh.creation.icosphere(subdivisions=2, radius=8.0)
    b = trimesh.creation.icosphere(subdivisions=2, radius=8.0)
    V = np.concatenate([a.vertices, np.asarray(b.vertices) + [9.0, 0.0, 0.0]])
    F = np.concatenate([a.faces, np.asarray(b.faces) + len(a.vertices)]).astype(np.int64)
    df = DistanceField.from_mesh(V, F, VOXEL, margin=5.0)
    P = np.random.default_rng(8).uniform(-12.0, 21.0, (1500, 3))
    union = np.minimum(np.linalg.norm(P, axis=1), np.linalg.norm(P - [9.0, 0.0, 0.0], axis=1))
    union -= 8.0
    to_any_face = _oracle_unsigned(V, F, P)
    deep = (union < 0) & (to_any_face > 2.0)  # includes points beside the buried faces
    assert deep.sum() > 20
    assert (df.sample(P[deep]) < 0).all()
    assert (df.sample(P[union > 0.5]) > 0).all()


def test_inward_oriented_mesh_gives_same_field(sphere_field):
    V, F, df = sphere_field
    flipped = DistanceField.from_mesh(V, F[:, ::-1], VOXEL, margin=6.0)
    assert (np.sign(flipped.grid) == np.sign(df.grid)).all()
    # Ties between triangles may break differently (rounding), never by more than the bound.
    assert np.abs(flipped.grid - df.grid).max() < 0.5 * VOXEL


def test_deterministic(sphere_field):
    V, F, df = sphere_field
    again = DistanceField.from_mesh(V, F, VOXEL, margin=6.0)
    np.testing.assert_array_equal(again.grid, df.grid)


def test_bad_input():
    V, F = _sphere(subdivisions=1)
    with pytest.raises(ValueError, match="V"):
        DistanceField.from_mesh(V[:, :2], F)
    with pytest.raises(ValueError, match="F"):
        DistanceField.from_mesh(V, F + V.shape[0])
    with pytest.raises(ValueError, match="F"):
        DistanceField.from_mesh(V, F.astype(float))
    bad = V.copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError, match="V"):
        DistanceField.from_mesh(bad, F)
    with pytest.raises(ValueError, match="voxel"):
        DistanceField.from_mesh(V, F, voxel=0.0)
    df = DistanceField.from_mesh(V, F, 2.0)
    with pytest.raises(ValueError, match="P"):
        df.sample(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="P"):
        df.gradient(np.full((1, 3), np.inf))


@pytest.mark.slow
def test_far_field_on_the_lattice_stays_accurate():
    """Samples far from the surface (computed on the 2-voxel lattice and interpolated in
    between, step 2) stay close to the exact distance, at the grid samples and in between."""
    V, F = _sphere(radius=6.0, subdivisions=3)
    df = DistanceField.from_mesh(V, F, VOXEL, margin=16.0)
    rng = np.random.default_rng(5)
    ijk = np.argwhere(np.abs(df.grid) > 5.0)
    ijk = ijk[rng.choice(len(ijk), 2000, replace=False)]
    X = df.origin + VOXEL * ijk
    lo, hi = df.bounds
    P = rng.uniform(lo, hi, (3000, 3))
    P = P[np.linalg.norm(P, axis=1) > 12.0]
    # Measured: p95 0.06, max 0.09 voxel at both (the seeds' error; with every sample
    # beyond 10 cm on its seed triangle: p95 0.10, max 0.25).
    for error in (
        np.abs(df.grid[tuple(ijk.T)] - _convex_signed(V, F, X)),
        np.abs(df.sample(P) - _convex_signed(V, F, P)),
    ):
        assert np.percentile(error, 95) < 0.08 * VOXEL
        assert error.max() < 0.15 * VOXEL
