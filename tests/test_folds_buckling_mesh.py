"""The buckling mesh (paper Sec. 5.3): precompute + evaluate, against naive oracles."""

import math

import numpy as np
import pytest

from usdgarment.folds import BucklingMesh


def _tube(n=4, rows=2, R=5.0, patch_h=2.0):
    phi = np.arange(2 * n) * math.pi / n
    y = np.arange(2 * rows + 1) * patch_h / 2
    return np.stack(
        np.broadcast_arrays(R * np.sin(phi)[None], y[:, None], R * np.cos(phi)[None]), axis=-1
    )


def _plane(nr=5, nc=7, dx=1.5, dy=0.8):
    x = np.arange(nc) * dx
    y = np.arange(nr) * dy
    return np.stack(np.broadcast_arrays(x[None], y[:, None], 0.0 * y[:, None]), axis=-1)


def _posed(rest, rng, scale=0.15):
    P = rest.copy()
    P[..., 1] *= 0.7  # axial compression
    return P + scale * rng.standard_normal(P.shape)


def test_topology_and_validation():
    m = BucklingMesh(_tube(), periodic=True, subdiv=3)
    NR, NC = m.grid_shape
    assert (NR, NC) == (4 * 3 + 1, 8 * 3)
    assert m.n_vertices == NR * NC
    assert m.faces.shape == (2 * (NR - 1) * NC, 3)
    assert m.faces.min() == 0 and m.faces.max() == m.n_vertices - 1
    for bad, kw in [
        (np.zeros((4, 8, 3)), dict(periodic=True)),  # even rows
        (np.zeros((5, 7, 3)), dict(periodic=True)),  # odd periodic columns
        (np.zeros((5, 6, 3)), dict(periodic=False)),
        (np.zeros((5, 7, 2)), {}),
        (_plane() * np.nan, {}),
        (np.zeros((5, 7, 3)), {}),  # zero-length rest edges
    ]:
        with pytest.raises(ValueError):
            BucklingMesh(bad, **kw)
    with pytest.raises(ValueError, match="subdiv"):
        BucklingMesh(_plane(), subdiv=0)
    with pytest.raises(ValueError, match="control_points"):
        BucklingMesh(_plane()).evaluate(np.zeros((3, 3, 3)))


def test_mesh_edges_follow_the_patch_diagonals():
    s = 3
    m = BucklingMesh(_plane(), subdiv=s)
    NR, NC = m.grid_shape
    edges = {tuple(sorted(e)) for f in m.faces for e in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0]))}
    vid = lambda I, J: I * NC + J  # noqa: E731
    # patch (0, 0): diagonal 7-5-3 from (0, 0) to (2s, 2s), diagonal 9-5-1 the other way
    for k in range(2 * s):
        assert tuple(sorted((vid(k, k), vid(k + 1, k + 1)))) in edges
        assert tuple(sorted((vid(k, 2 * s - k), vid(k + 1, 2 * s - k - 1)))) in edges


def test_outward_orientation_on_a_tube():
    m = BucklingMesh(_tube(), periodic=True)
    V = m.evaluate(_tube())
    F = m.faces
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    c = V[F].mean(axis=1)
    radial = c * np.array([1.0, 0.0, 1.0])
    assert np.all(np.einsum("ij,ij->i", n, radial) > 0)


def test_plane_at_rest_is_reproduced():
    rest = _plane()
    m = BucklingMesh(rest, subdiv=4)
    V = m.evaluate(rest)
    expect = np.column_stack([m.uv, np.zeros(m.n_vertices)])
    np.testing.assert_allclose(V, expect, atol=1e-9)


def test_spline_interpolates_control_points():
    rng = np.random.default_rng(1)
    rest = _tube()
    s = 4
    m = BucklingMesh(rest, periodic=True, subdiv=s, smoothing_passes=0)
    P = rest + 0.05 * rng.standard_normal(rest.shape)  # nearly uncompressed
    modes = m.evaluate_modes(P)
    NR, NC = m.grid_shape
    Ps = modes.P_s.reshape(NR, NC, 3)
    np.testing.assert_allclose(Ps[::s, ::s], modes.controls, atol=1e-12)


def _naive_cardinal(P, t, periodic, tau):
    """One cardinal-spline point by the textbook formula (loop oracle)."""
    n = len(P)
    ncell = n if periodic else n - 1
    c = min(int(t), ncell - 1)
    u = t - c

    def tangent(i):
        if periodic:
            return (1 - tau[i % n]) * (P[(i + 1) % n] - P[(i - 1) % n]) / 2
        if i == 0:
            return (1 - tau[0]) * (P[1] - P[0])
        if i == n - 1:
            return (1 - tau[i]) * (P[i] - P[i - 1])
        return (1 - tau[i]) * (P[i + 1] - P[i - 1]) / 2

    p0, p1 = P[c % n], P[(c + 1) % n]
    m0, m1 = tangent(c), tangent(c + 1)
    return (
        (2 * u**3 - 3 * u**2 + 1) * p0
        + (u**3 - 2 * u**2 + u) * m0
        + (-2 * u**3 + 3 * u**2) * p1
        + (u**3 - u**2) * m1
    )


def test_smooth_surface_matches_naive_spline_oracle():
    rng = np.random.default_rng(2)
    rest = _plane(nr=5, nc=5)
    s = 2
    m = BucklingMesh(rest, subdiv=s, smoothing_passes=0)
    P = _posed(rest, rng)
    modes = m.evaluate_modes(P)
    Q = modes.controls
    NR, NC = m.grid_shape

    def tau_of(pts, rest_pts, periodic=False):
        n = len(pts)
        out = np.empty(n)
        for i in range(n):
            lo, hi = max(i - 1, 0), min(i + 1, n - 1)
            d = np.linalg.norm(pts[hi] - pts[lo])
            d0 = np.linalg.norm(rest_pts[hi] - rest_pts[lo])
            out[i] = min(max(d / d0 - 1.0, -0.5), 1.0)
        return out

    # rest curves for the v-pass distances: rest rows splined with tau = 0
    C0 = np.array(
        [
            [_naive_cardinal(rest[i], J / s, False, np.zeros(5)) for J in range(NC)]
            for i in range(5)
        ]
    )
    C = np.array(
        [
            [_naive_cardinal(Q[i], J / s, False, tau_of(Q[i], rest[i])) for J in range(NC)]
            for i in range(5)
        ]
    )
    for I in range(NR):
        for J in range(NC):
            tau = tau_of(C[:, J], C0[:, J])
            expect = _naive_cardinal(C[:, J], I / s, False, tau)
            np.testing.assert_allclose(modes.P_s[I * NC + J], expect, atol=1e-10)


def test_diamond_positions_match_naive_triangle_oracle():
    rng = np.random.default_rng(3)
    rest = _tube(n=3, rows=2)
    s = 3
    m = BucklingMesh(rest, periodic=True, subdiv=s)
    posed = _posed(rest, rng)
    modes = m.evaluate_modes(posed)
    P = modes.controls  # after the axis-aligned displacement; normals from the posed points
    nr, nc = P.shape[:2]
    NR, NC = m.grid_shape

    def node(i, j):
        j = j % nc
        if (i + j) % 2 == 0:  # black: 1 3 5 7 9
            return P[i, j]
        # white: pushed in along the control normal by half its rest axial thread
        du = P[i, (j + 1) % nc] - P[i, (j - 1) % nc]
        lo, hi = max(i - 1, 0), min(i + 1, nr - 1)
        du = posed[i, (j + 1) % nc] - posed[i, (j - 1) % nc]
        nrm = np.cross(du, posed[hi, j] - posed[lo, j])
        nrm /= np.linalg.norm(nrm)
        up = [np.linalg.norm(rest[k + 1, j] - rest[k, j]) for k in (i - 1, i) if 0 <= k < nr - 1]
        return P[i, j] - np.mean(up) * nrm

    tris = {
        "b7": [(0, 0), (1, 0), (1, 1)],
        "b9": [(1, 0), (2, 0), (1, 1)],
        "t1": [(0, 2), (1, 2), (1, 1)],
        "t3": [(1, 2), (2, 2), (1, 1)],
        "lu": [(0, 2), (0, 1), (1, 1)],
        "ld": [(0, 1), (0, 0), (1, 1)],
        "ru": [(2, 2), (2, 1), (1, 1)],
        "rd": [(2, 1), (2, 0), (1, 1)],
    }
    for I in range(NR):
        for J in range(NC):
            pr, pc = min(I // (2 * s), nr // 2 - 1), J // (2 * s)
            x, y = J / s - 2 * pc, I / s - 2 * pr
            for tri in tris.values():
                (ax, ay), (bx, by), (cx, cy) = tri
                det = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay)
                wb = ((x - ax) * (cy - ay) - (cx - ax) * (y - ay)) / det
                wc = ((bx - ax) * (y - ay) - (x - ax) * (by - ay)) / det
                if min(wb, wc, 1 - wb - wc) >= -1e-9:
                    break
            else:
                raise AssertionError(f"vertex {(I, J)} in no triangle")
            pts = [node(2 * pr + ty, 2 * pc + tx) for tx, ty in tri]
            expect = (1 - wb - wc) * pts[0] + wb * pts[1] + wc * pts[2]
            np.testing.assert_allclose(modes.P_d[I * NC + J], expect, atol=1e-10)


def test_rigid_motion_equivariance():
    rng = np.random.default_rng(4)
    rest = _tube(n=4, rows=3)
    m = BucklingMesh(rest, periodic=True, subdiv=3)
    P = _posed(rest, rng, 0.05)
    P[..., 0] += 0.3 * P[..., 1]  # some shear for the twist mode
    Rm, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    if np.linalg.det(Rm) < 0:
        Rm[:, 0] *= -1
    t = np.array([3.0, -1.0, 2.0])
    np.testing.assert_allclose(m.evaluate(P @ Rm.T + t), m.evaluate(P) @ Rm.T + t, atol=1e-8)


def test_alpha_law_and_no_nan_when_degenerate():
    rest = _tube(n=4, rows=2)
    m = BucklingMesh(rest, periodic=True)
    for s_ax in (1.0, 0.8, 0.5, 0.0):
        P = rest * np.array([1.0, s_ax, 1.0])
        modes = m.evaluate_modes(P)
        np.testing.assert_allclose(modes.alpha, math.sqrt(1 - s_ax**2), atol=1e-12)
        assert np.all(np.isfinite(modes.V))
    for P in (np.zeros_like(rest), np.broadcast_to(rest[:1], rest.shape)):
        assert np.all(np.isfinite(m.evaluate(P)))


def test_axis_aligned_folds_push_middle_columns_out():
    rest = _tube(n=4, rows=2)
    m = BucklingMesh(rest, periodic=True)
    P = rest * np.array([0.7, 1.0, 0.7])  # compression across the axis
    modes = m.evaluate_modes(P)
    r = np.hypot(modes.controls[..., 0], modes.controls[..., 2])
    assert np.all(r[:, 1::2] > 3.5 + 0.5) and np.allclose(r[:, 0::2], 3.5)
    # the horizontal control thread 4-5-6 keeps its rest length (polygon through the nodes)
    C = modes.controls
    half = np.linalg.norm(C[:, 1::2] - C[:, 0::2], axis=-1)
    rest_len = np.linalg.norm(rest[:, 2] - rest[:, 1], axis=-1) + np.linalg.norm(
        rest[:, 1] - rest[:, 0], axis=-1
    )
    np.testing.assert_allclose(2 * half, rest_len[:, None] * np.ones_like(half), rtol=1e-9)
    # nothing moves at rest
    np.testing.assert_allclose(m.evaluate_modes(rest).controls, rest, atol=1e-12)


def test_deterministic():
    rng = np.random.default_rng(5)
    rest = _tube()
    P = _posed(rest, rng)
    a = BucklingMesh(rest, periodic=True).evaluate(P)
    b = BucklingMesh(rest, periodic=True).evaluate(P)
    assert np.array_equal(a, b)


def test_pattern_coordinates_of_refined_vertices():
    rest = _tube(n=4, rows=2, R=5.0, patch_h=2.0)
    phi = np.arange(8) * math.pi / 4
    uv = np.stack(np.broadcast_arrays(5.0 * phi[None], rest[:, :1, 1]), axis=-1)
    s = 3
    m = BucklingMesh(rest, uv, periodic=True, subdiv=s)
    NR, NC = m.grid_shape
    I, J = np.divmod(np.arange(m.n_vertices), NC)
    np.testing.assert_allclose(m.uv[:, 0], 5.0 * (math.pi / 4) * J / s, atol=1e-12)
    np.testing.assert_allclose(m.uv[:, 1], 1.0 * I / s, atol=1e-12)
    np.testing.assert_allclose(m.patch_coords, np.column_stack([J, I]) / (2 * s))


def test_open_panel_buckles_without_nan():
    """An open (seamed) panel, as Sec. 6.1 lays on a pattern: compressed, sheared."""
    rng = np.random.default_rng(6)
    rest = _plane(nr=7, nc=9, dx=2.0, dy=0.9)
    rest[..., 2] = -0.02 * (rest[..., 0] - 8.0) ** 2  # a gently curved panel
    m = BucklingMesh(rest)
    P = rest.copy()
    P[..., 1] *= 0.6
    P[..., 0] += 0.4 * P[..., 1]
    modes = m.evaluate_modes(P + 0.01 * rng.standard_normal(P.shape))
    assert np.all(np.isfinite(modes.V))
    assert modes.alpha.max() > 0.5 and modes.beta.max() > 0.0
    # border vertices stay near the border of the smooth surface (no fold blows them away)
    NR, NC = m.grid_shape
    G = modes.V.reshape(NR, NC, 3)
    Ps = modes.P_s.reshape(NR, NC, 3)
    assert np.abs(G[:, 0] - Ps[:, 0]).max() < 2.0


def test_stacked_meshes_evaluate_as_each_alone():
    """Meshes of one topology evaluated in one stacked pass give each mesh's own numbers
    bit for bit (periodic tubes and open plates, different rest shapes); poses of one
    mesh in one pass likewise; a different topology is refused."""
    rng = np.random.default_rng(7)
    for rest, periodic in ((_tube(n=4, rows=3), True), (_plane(), False)):
        rests = [rest * s + rng.normal(0, 0.05, rest.shape) for s in (1.0, 1.2, 0.9)]
        meshes = [BucklingMesh(R, periodic=periodic, subdiv=3) for R in rests]
        groups = BucklingMesh.stacks(meshes)
        assert [g for g, _ in groups] == [[0, 1, 2]]
        posed = np.stack([_posed(R, rng) for R in rests])
        together = groups[0][1].evaluate_many(posed)
        for i, m in enumerate(meshes):
            assert np.array_equal(together[i], m.evaluate(posed[i]))
        poses = np.stack([_posed(rests[0], rng) for _ in range(2)])
        many = meshes[0].evaluate_many(poses)
        for p in range(2):
            assert np.array_equal(many[p], meshes[0].evaluate(poses[p]))
    a = BucklingMesh(_plane(), subdiv=3)
    b = BucklingMesh(_plane(nr=7), subdiv=3)
    assert [g for g, _ in BucklingMesh.stacks([a, b, a])] == [[0, 2], [1]]
    with pytest.raises(ValueError, match="topology"):
        BucklingMesh.stack([a, b])
    with pytest.raises(ValueError, match="control_points"):
        a.evaluate_many(np.zeros((5, 7, 3)))


def _area(V, F):
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()


def test_keep_area_caps_twist_folds_by_the_area_a_patch_lost():
    """A plane sheared with its area kept (x += 0.4 y): the twist mode throws folds that
    add cloth (more than 1.05 times the rest area); with ``keep_area`` it adds none.
    Sheared and compressed to 0.8 of its area, the capped mesh still throws twist folds,
    no higher than the uncapped ones."""
    R = _plane(nr=9, nc=9, dx=1.0, dy=1.0)
    A0 = _area(BucklingMesh(R, subdiv=3).evaluate(R), BucklingMesh(R, subdiv=3).faces)
    sheared = R.copy()
    sheared[..., 0] += 0.4 * sheared[..., 1]
    free, capped = BucklingMesh(R, subdiv=3), BucklingMesh(R, subdiv=3, keep_area=True)
    assert np.abs(free.evaluate_modes(sheared).beta).max() > 0.1
    assert _area(free.evaluate(sheared), free.faces) > 1.05 * A0
    assert np.abs(capped.evaluate_modes(sheared).beta).max() < 1e-9
    assert abs(_area(capped.evaluate(sheared), capped.faces) / A0 - 1.0) < 0.01
    squeezed = sheared.copy()
    squeezed[..., 0] *= 0.8
    beta = np.abs(capped.evaluate_modes(squeezed).beta)
    assert beta.max() > 0.05
    assert np.all(beta <= np.abs(free.evaluate_modes(squeezed).beta) + 1e-12)


def test_keep_area_gives_patches_about_the_cloth_of_their_pattern():
    """Compressed to 0.7 along the axis and crumpled, the folds of a plane (diamonds,
    twist, step 6's gain together) give patches up to 1.3-1.5 times the area they have on
    the pattern; with ``keep_area`` the folds are shallower and the area above the
    pattern's is at most half as much (the scale is per patch, blended
    between patches as the modes' coefficients are, so it is not exact)."""
    R = _plane(nr=9, nc=9, dx=1.0, dy=1.0)
    free, capped = BucklingMesh(R, subdiv=3), BucklingMesh(R, subdiv=3, keep_area=True)
    pr, pc = free.n_patches
    centre = free.patch_coords[free.faces].mean(axis=1).astype(int)
    patch = centre[:, 1] * pc + centre[:, 0]

    def per_patch(V):
        a, b, c = V[free.faces[:, 0]], V[free.faces[:, 1]], V[free.faces[:, 2]]
        area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
        return np.bincount(patch, area, pr * pc)

    A0 = per_patch(np.c_[free.uv, np.zeros(len(free.uv))])
    for seed in range(3):
        P = _posed(R, np.random.default_rng(seed), scale=0.25)
        loose, modes = free.evaluate_modes(P), capped.evaluate_modes(P)
        A_free, A_cap = per_patch(loose.V), per_patch(modes.V)
        assert np.max(A_free / A0) > 1.2
        assert np.maximum(A_cap - A0, 0).sum() < 0.5 * np.maximum(A_free - A0, 0).sum()
        assert abs(A_cap.sum() / A0.sum() - 1) < abs(A_free.sum() / A0.sum() - 1)
        fold = np.linalg.norm(modes.V - modes.P_s, axis=1)
        assert fold.max() > 0.1  # compressed: it still folds
        assert fold.max() <= np.linalg.norm(loose.V - loose.P_s, axis=1).max()
