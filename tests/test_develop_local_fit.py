"""Tests of the best developable fit per triangle neighbourhood (local_fit, Sec. 4.1, Eq. 1)."""

import numpy as np
import pytest
from develop_meshes import (
    cone_mesh,
    cylinder_mesh,
    distinct_normals,
    hip_panel,
    panel_seam_edges,
    plane_mesh,
    sphere_points,
    two_panel_strip,
)

from usdgarment.develop import (
    approximate,
    approximate_with_history,
    local_fit,
)
from usdgarment.develop._mesh import (
    face_normals,
    ring_matrix,
)
from usdgarment.develop.local_fit import eigh3, fit_normals


def test_fit_recovers_axis_and_angle_of_exact_cone():
    # Quads between two generators are planar: the mesh is exactly developable and every
    # face normal lies on the cone's normal circle. Three distinct normals fix the circle.
    V, F = cone_mesh(70.0, jitter=False)
    fit = local_fit(V, F, rings=1)
    R = ring_matrix(F, np.zeros(len(F), np.int64), np.zeros((0, 2), np.int64), len(V), 1)
    ok = distinct_normals(V, F, R) >= 3
    assert ok.mean() > 0.8
    assert not fit.plane[ok].any()
    along = fit.axis[ok, 2]
    np.testing.assert_allclose(np.abs(along), 1.0, atol=1e-9)
    # cos θ is signed with the axis; normals of this cone point outwards and down. The
    # faces are chords of the smooth cone, so their normals sit on a slightly different
    # circle: all at the same angle to the axis, within 1e-3 of 70 degrees.
    nz = face_normals(V, F)[:, 2]
    np.testing.assert_allclose(nz, nz[0], atol=1e-12)
    assert abs(nz[0] + np.cos(np.radians(70))) < 1e-3
    np.testing.assert_allclose(fit.cos_theta[ok] * np.sign(along), nz[0], atol=1e-9)
    np.testing.assert_allclose(fit.energy, 0.0, atol=1e-14)
    # Two rings: every face sees at least three normals.
    fit2 = local_fit(V, F)
    np.testing.assert_allclose(np.abs(fit2.axis[:, 2]), 1.0, atol=1e-9)
    np.testing.assert_allclose(np.abs(fit2.cos_theta), -nz[0], atol=1e-9)


def test_fit_recovers_plane():
    V, F, n = plane_mesh()
    fit = local_fit(V, F)
    assert fit.plane.all()
    np.testing.assert_allclose(fit.axis, np.tile(n, (len(F), 1)), atol=1e-12)
    np.testing.assert_array_equal(fit.cos_theta, 1.0)


def test_fit_of_cylinder_is_cone_with_right_angle():
    V, F = cylinder_mesh()
    fit = local_fit(V, F)
    assert not fit.plane.any()
    np.testing.assert_allclose(np.abs(fit.axis[:, 2]), 1.0, atol=1e-9)
    np.testing.assert_allclose(fit.cos_theta, 0.0, atol=1e-9)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_fit_is_the_constrained_global_minimum(seed):
    # Naive oracle: Eq. 1 on a dense sphere of axes with the best feasible c per axis.
    rng = np.random.default_rng(seed)
    k = 7
    centre = rng.normal(size=3)
    normals = centre / np.linalg.norm(centre) + rng.normal(scale=0.5, size=(k, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    import scipy.sparse as sp

    R = sp.csr_matrix(np.ones((k, k)))
    fit = fit_normals(normals, R)
    N = sphere_points(200_000)
    dots = N @ normals.T
    c = np.clip(dots.mean(axis=1), -0.5, 0.5)
    cone = np.sum(((dots - c[:, None]) / 2) ** 2, axis=1).min()
    plane = np.sum(((dots - 1.0) / 2) ** 2, axis=1).min()
    brute = min(cone, plane)
    direct = np.sum(((normals @ fit.axis[0] - fit.cos_theta[0]) / 2) ** 2)
    np.testing.assert_allclose(fit.energy, direct, rtol=1e-9, atol=1e-15)
    assert fit.energy[0] <= brute + 1e-9
    assert fit.energy[0] >= brute - 1e-3 * brute - 1e-6  # the oracle grid is fine enough
    assert fit.plane[0] or abs(fit.cos_theta[0]) <= 0.5


def test_neighbourhoods_never_cross_panels():
    V, F, panels, _ = two_panel_strip()
    R = ring_matrix(F, panels, np.zeros((0, 2), np.int64), len(V), 3)
    rows, cols = R.nonzero()
    assert np.all(panels[rows] == panels[cols])
    fit = local_fit(V, F, panels, rings=3)
    # The flat panel right at the seam is fitted exactly by its plane ...
    flat = panels == 1
    assert fit.plane[flat].all()
    np.testing.assert_allclose(np.abs(fit.axis[flat, 1]), 1.0, atol=1e-12)
    # ... and the curved one by its cylinder, axis z, cos θ = 0.
    curved = panels == 0
    assert not fit.plane[curved].any()
    np.testing.assert_allclose(np.abs(fit.axis[curved, 2]), 1.0, atol=1e-9)
    # One panel, but a dart along the seam line separates neighbourhoods the same way.
    seams = panel_seam_edges(F, panels)
    fit_dart = local_fit(V, F, None, rings=3, cut_edges=seams)
    np.testing.assert_allclose(fit_dart.axis, fit.axis, atol=1e-12)
    # Without either, flat faces near the seam see the curved side and become cones.
    fit_mixed = local_fit(V, F, None, rings=3)
    assert not fit_mixed.plane[flat].all()


def test_fit_rejects_bad_rings():
    V, F, _ = plane_mesh()
    with pytest.raises(ValueError, match="rings"):
        local_fit(V, F, rings=0)


def test_sphere_quadratic_solver_meets_global_optimality_conditions():
    # Trust-region subproblem on the sphere: (M - λI) N = b with M - λI positive
    # semi-definite is necessary and sufficient for the global minimum of NᵀMN - 2b·N.
    from usdgarment.develop.local_fit import _sphere_quadratic_min

    rng = np.random.default_rng(0)
    A = rng.normal(size=(500, 3, 3))
    M = A @ A.transpose(0, 2, 1)
    b = rng.normal(size=(500, 3)) * rng.choice([0.0, 1e-6, 1.0, 10.0], size=(500, 1))
    N = _sphere_quadratic_min(M, b)
    np.testing.assert_allclose(np.linalg.norm(N, axis=1), 1.0, atol=1e-12)
    lam = np.einsum("mi,mij,mj->m", N, M, N) - np.einsum("mi,mi->m", b, N)
    residual = np.einsum("mij,mj->mi", M, N) - lam[:, None] * N - b
    assert np.abs(residual).max() < 1e-9 * max(1.0, np.abs(M).max())
    assert np.all(lam <= np.linalg.eigvalsh(M)[:, 0] + 1e-8)


def test_angle_plane_test_settles_instead_of_drifting():
    # 4 rings on the 2 cm hip panel (360 faces). Eq. 1 judges a plane by residuals
    # second order in the normals' angles, so almost every neighbourhood takes the plane
    # and the surface keeps flattening (measured after 12 iterations: deviation 9.2 cm).
    # Judged by angle, the cones win, the surface settles (2.3 cm) and becomes far more
    # developable (1.001244 -> 1.000012).
    from usdgarment.flatten import abf
    from usdgarment.metrics import l2_stretch

    V, F = hip_panel()
    waist = np.flatnonzero(V[:, 1] == V[:, 1].max())
    before = l2_stretch(V, F, abf(V, F))
    kw = {"iterations": 12, "pinned": waist, "rings": 4}
    Va, ha = approximate_with_history(V, F, plane_test="angle", **kw)
    _, he = approximate_with_history(V, F, **kw)
    after = l2_stretch(Va, F, abf(Va, F))
    assert after - 1.0 < (before - 1.0) / 20.0
    assert ha[12]["plane_fraction"] == 0.0 and he[12]["plane_fraction"] > 0.5
    assert ha[12]["deviation_max"] < 3.0
    assert ha[12]["deviation_max"] < 0.5 * he[12]["deviation_max"]
    # Settling: the last iteration moves the surface much less than the first (measured
    # 0.044 cm against 0.41 cm).
    assert ha[12]["deviation_max"] - ha[11]["deviation_max"] < 0.15 * ha[1]["deviation_max"]
    np.testing.assert_array_equal(Va[waist], V[waist])
    with pytest.raises(ValueError, match="plane_test"):
        approximate(V, F, plane_test="cone")
    with pytest.raises(ValueError, match="plane_test"):
        local_fit(V, F, plane_test="")


def test_eigh3_is_an_eigendecomposition_like_lapacks():
    """Random, rank-deficient, repeated-eigenvalue, diagonal and zero 3x3 matrices, and
    neighbourhood covariances (tiny entries): ascending eigenvalues as numpy's, A Q = Q Λ
    and QᵀQ = I at the rounding level."""
    rng = np.random.default_rng(3)
    X = rng.normal(size=(400, 3, 3))
    A = [X + X.transpose(0, 2, 1)]
    u = rng.normal(size=(200, 3, 1))
    A.append(u * u.transpose(0, 2, 1))  # rank one: a double zero eigenvalue
    Q0 = np.linalg.qr(rng.normal(size=(200, 3, 3)))[0]
    A.append(Q0 @ (np.array([1.0, 1.0, 2.0])[:, None] * Q0.transpose(0, 2, 1)))
    A.append(np.stack([np.diag(rng.normal(size=3)) for _ in range(50)]))
    A.append(np.zeros((5, 3, 3)))
    A.append(np.array([[[0.5, 0.0, -0.5], [0.0, 0.0, 0.0], [-0.5, 0.0, 0.5]]]))  # equal diagonal
    n = rng.normal(size=(300, 8, 3)) * np.array([1e-3, 1e-3, 1.0])
    n /= np.linalg.norm(n, axis=2, keepdims=True)
    mu = n.mean(1)
    A.append(np.einsum("mki,mkj->mij", n, n) / 8 - mu[:, :, None] * mu[:, None, :])
    A = np.concatenate(A)
    lam, Q = eigh3(A)
    scale = np.maximum(np.abs(A).max(axis=(1, 2)), 1e-300)[:, None]
    np.testing.assert_array_less(np.abs(lam - np.linalg.eigvalsh(A)) / scale, 1e-12)
    assert np.all(np.diff(lam, axis=1) >= 0)
    resid = np.abs(A @ Q - Q * lam[:, None, :]).max(axis=(1, 2))
    np.testing.assert_array_less(resid / scale[:, 0], 1e-12)
    np.testing.assert_allclose(
        Q.transpose(0, 2, 1) @ Q, np.broadcast_to(np.eye(3), A.shape), atol=1e-12
    )
    # row by row the same numbers, whatever the batch
    lam1, Q1 = eigh3(A[7:8])
    assert lam1.tobytes() == lam[7:8].tobytes() and Q1.tobytes() == Q[7:8].tobytes()
