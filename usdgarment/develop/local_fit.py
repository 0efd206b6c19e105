"""Per-triangle fit of a developable surface of constant slope (paper Sec. 4.1, Eq. 1)."""

from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from usdgarment._threads import split_rows
from usdgarment.develop._mesh import (
    check_edges,
    check_mesh,
    check_panels,
    face_normals,
    ring_matrix,
)

#: The paper's inequality |cos θ| < 0.5 keeps cone apices off the surface (Sec. 4.1).
COS_BOUND = 0.5
#: How the plane is compared with the best cone: ``"energy"`` by Eq. 1 (the paper),
#: ``"angle"`` by the squared angles between the normals and the fitted normal circle.
PLANE_TESTS = ("energy", "angle")
_BISECTIONS = 12
_NEWTON = 6
#: Cyclic Jacobi sweeps of the batched 3x3 eigensolver (quadratic convergence: four reach
#: the rounding level on the garments' neighbourhood matrices; one more for margin).
_JACOBI_SWEEPS = 5


class LocalFit(NamedTuple):
    """Result of :func:`local_fit`, one row per triangle.

    axis : (m,3) float64, unit axis N.
    cos_theta : (m,) float64, cos θ; 1 for a plane, within [-0.5, 0.5] for a cone.
    plane : (m,) bool, True where the plane (θ = 0) fits at least as well as any cone.
    energy : (m,) float64, Eq. 1 at the fit, Σ_j ((n_j·N − cos θ)/2)².
    size : (m,) int64, number of triangles in the neighbourhood (the triangle included).

    Examples
    --------
    >>> LocalFit._fields
    ('axis', 'cos_theta', 'plane', 'energy', 'size')
    """

    axis: NDArray[np.float64]
    cos_theta: NDArray[np.float64]
    plane: NDArray[np.bool_]
    energy: NDArray[np.float64]
    size: NDArray[np.int64]


def local_fit(
    V: ArrayLike,
    F: ArrayLike,
    panels: ArrayLike | None = None,
    *,
    rings: int = 2,
    cut_edges: ArrayLike | None = None,
    plane_test: str = "energy",
) -> LocalFit:
    """Fit a developable surface of constant slope to each triangle's neighbourhood.

    Paper Sec. 4.1, Eq. 1: for every triangle t, with n_j the unit normals of the
    triangles j of its neighbourhood, find the axis N and angle θ minimising
    ``Σ_j ((n_j·N − cos θ)/2)²`` subject to ``|N| = 1`` and ``|cos θ| ≤ 0.5``; also fit
    the plane (θ = 0) explicitly and keep it when it fits at least as well. The paper's
    strict ``|cos θ| < 0.5`` is taken as the closed bound (an open set has no minimum).

    The neighbourhood of t is ``rings`` rings of triangles around t, a ring being every
    triangle that shares a vertex with the previous ones (the usual mesh "k-ring"; two
    rings hold about 37 triangles on a regular mesh), taken inside t's own panel on the
    mesh cut open along the seams and along ``cut_edges`` (darts): a neighbourhood never
    reaches over a seam or a dart, not even through a shared vertex. Rings through
    shared edges only hold about 10 triangles at two rings, too few for a stable cone fit
    (a short arc of normals leaves the cone angle free; docs/develop/README.md).

    How the constrained problem is solved (exactly, batched over all triangles): with
    ``M = Σ n_j n_jᵀ / k``, ``μ = Σ n_j / k`` and ``C = M − μμᵀ`` (k the neighbourhood
    size), Eq. 1 is ``k/4 (Nᵀ M N − 2c μ·N + c²)`` with c = cos θ. For fixed N the best c
    is ``clamp(μ·N, ±0.5)``.

    1. Unconstrained, c = μ·N and the energy is ``k/4 NᵀCN``: N is the eigenvector of the
       smallest eigenvalue of C (batched, :func:`eigh3`). When the two smallest
       eigenvalues tie, the unit vector of that eigenplane orthogonal to μ is tried too.
       If one of them has ``|μ·N| ≤ 0.5`` it is the constrained optimum.
    2. Otherwise no minimiser of ``NᵀCN`` lies in the band ``|μ·N| ≤ 0.5`` and the optimum
       has ``c = 0.5`` (up to the sign of N): minimise ``NᵀMN − μ·N`` over the unit
       sphere, a trust-region subproblem solved globally through the eigenvectors of M
       and bisection plus Newton steps on its secular equation. The energy of that N
       with c clamped to the bound is the constrained minimum; the argument: on the
       band the minimum of ``NᵀCN`` is on its boundary, where it equals
       ``NᵀMN − μ·N + 1/4``, and outside the band the energy is exactly that function.
    3. The plane: c = 1, minimise ``NᵀMN − 2μ·N`` on the sphere, the same subproblem.

    Every candidate is evaluated with the true Eq. 1 energy; the lowest cone is compared
    with the plane and ties go to the plane.

    ``plane_test="angle"`` (a deviation from the paper, off by default) compares the plane
    and the best cone by ``Σ_j (∠(n_j, N) − θ)²`` instead, the squared angle of every
    normal to the fitted normal circle (θ = 0 for the plane). Reason: in Eq. 1 a plane's
    residual ``n_j·N − 1 ≈ −δ_j²/2`` is second order in the angle δ_j while a cone's
    ``n_j·N − cos θ ≈ sin θ δ_j`` is first order, so a small neighbourhood of a curved
    surface is almost always fitted by a plane; the planes average the normals and the
    surface keeps flattening and drifting over the iterations. With ``"angle"`` the cones
    win, the steps shrink and the surface settles (the measurements on a hip-like panel
    are in docs/develop/README.md).

    The returned N is oriented so that ``μ·N ≥ 0`` (a cone (N, c) and (−N, −c) is the
    same surface).

    Parameters
    ----------
    V : (n,3) array_like of float, vertex positions in cm.
    F : (m,3) array_like of int, triangles.
    panels : (m,) array_like of int, optional, panel id per face; None means one panel.
    rings : int, number of vertex rings of triangles in a neighbourhood (>= 1).
    cut_edges : (k,2) array_like of int, optional, edges inside panels (darts) that a
        neighbourhood does not cross.
    plane_test : ``"energy"`` (Eq. 1, the paper) or ``"angle"``, how the plane case is
        compared with the best cone (see above).

    Returns
    -------
    LocalFit
        Per-triangle axis, cos θ, plane flag, energy and neighbourhood size.

    Examples
    --------
    A half cylinder of radius 5 cm around the y axis (a 9 x 5 vertex grid, 64
    triangles): every neighbourhood is fitted exactly by a cone of axis ±y and
    θ = 90° (cos θ = 0), none by a plane.

    >>> import numpy as np
    >>> t, y = np.meshgrid(np.linspace(0, np.pi, 9), np.linspace(0, 8, 5), indexing="ij")
    >>> V = np.c_[5 * np.cos(t.ravel()), y.ravel(), 5 * np.sin(t.ravel())]
    >>> a = (np.arange(8)[:, None] * 5 + np.arange(4)).ravel()
    >>> F = np.r_[np.c_[a, a + 5, a + 6], np.c_[a, a + 6, a + 1]]
    >>> fit = local_fit(V, F)
    >>> fit.axis.shape, int(fit.plane.sum()), bool(np.allclose(np.abs(fit.axis[:, 1]), 1))
    ((64, 3), 0, True)
    >>> bool(np.allclose(fit.cos_theta, 0) and np.allclose(fit.energy, 0))
    True
    >>> int(fit.size.min()), int(fit.size.max())
    (9, 32)
    """
    V, F = check_mesh(V, F)
    panels = check_panels(panels, len(F))
    cut = check_edges(cut_edges, len(V), "cut_edges")
    rings = _check_rings(rings)
    plane_test = _check_plane_test(plane_test)
    R = ring_matrix(F, panels, cut, len(V), rings)
    return fit_normals(face_normals(V, F), R, plane_test)


def _check_plane_test(plane_test: str) -> str:
    if plane_test not in PLANE_TESTS:
        raise ValueError(f"plane_test must be one of {PLANE_TESTS}, got {plane_test!r}")
    return plane_test


def _check_rings(rings: int) -> int:
    if isinstance(rings, bool) or not isinstance(rings, int | np.integer) or rings < 1:
        raise ValueError(f"rings must be an integer >= 1, got {rings!r}")
    return int(rings)


# Triangles from which fit_normals splits its per-row work over threads.
_PARALLEL_ROWS = 2048


def fit_normals(
    normals: NDArray[np.float64], R: sp.csr_matrix, plane_test: str = "energy"
) -> LocalFit:
    """Eq. 1 for every row of the 0/1 neighbourhood matrix ``R`` (m,m); see local_fit."""
    m = len(normals)
    x, y, z = normals[:, 0], normals[:, 1], normals[:, 2]
    # One pass over R for the neighbourhood sums of the six distinct entries of n nᵀ and
    # of n (column by column the same sums as separate products); k, the sizes, are the
    # row sums of R.
    S = R @ np.column_stack([x * x, x * y, x * z, y * y, y * z, z * z, normals])
    k = np.asarray(R.sum(axis=1), dtype=np.float64).ravel()
    M = (S[:, [0, 1, 2, 1, 3, 4, 2, 4, 5]] / k[:, None]).reshape(m, 3, 3)
    mu = S[:, 6:9] / k[:, None]
    C = M - mu[:, :, None] * mu[:, None, :]

    # Row by row from here on: blocks of rows on the cores give the same result bit for bit.
    def block(a, b):
        Rb = R[a:b] if plane_test == "angle" else None
        return _fit_rows(normals, Rb, M[a:b], mu[a:b], C[a:b], k[a:b], plane_test)

    parts = split_rows(block, m, _PARALLEL_ROWS)
    fields = [np.concatenate(x) for x in zip(*parts, strict=True)]
    return LocalFit(*fields, k.astype(np.int64))


def _fit_rows(normals, R, M, mu, C, k, plane_test):
    """Eq. 1's three candidates and the plane test for a block of rows (R: its rows of the
    neighbourhood matrix, needed by the angle test only)."""
    m = len(M)

    # 1. Unconstrained cone: smallest eigenvector of the covariance.
    lam, Q = eigh3(C)
    cands = [Q[:, :, 0]]
    # Tied smallest eigenvalues: the eigenplane's unit vector orthogonal to μ.
    q0, q1 = Q[:, :, 0], Q[:, :, 1]
    a0 = np.einsum("ij,ij->i", mu, q0)
    a1 = np.einsum("ij,ij->i", mu, q1)
    w = -a1[:, None] * q0 + a0[:, None] * q1
    wn = np.linalg.norm(w, axis=1, keepdims=True)
    w = np.where(wn > 1e-12, w / np.maximum(wn, 1e-300), q0)
    tied = (lam[:, 1] - lam[:, 0]) <= 1e-9 * np.maximum(lam[:, 2], 1e-12)
    cands.append(np.where(tied[:, None], w, q0))
    # 2. Cone on the constraint's bound (M's eigenbasis is shared with the plane's fit).
    # LAPACK here: a plane fit sits on the trust-region problem's hard case, where the
    # rounding of the eigenvectors moves the minimiser by about its cube root.
    eig_M = np.linalg.eigh(M)
    cands.append(_sphere_quadratic_min(M, COS_BOUND * mu, eig_M))

    best_N = np.zeros((m, 3))
    best_c = np.zeros(m)
    best_e = np.full(m, np.inf)
    for N in cands:
        c = np.clip(np.einsum("ij,ij->i", mu, N), -COS_BOUND, COS_BOUND)
        e = _energy(M, mu, k, N, c)
        better = e < best_e
        best_N[better], best_c[better], best_e[better] = N[better], c[better], e[better]

    # 3. The plane, θ = 0.
    Np = _sphere_quadratic_min(M, mu, eig_M)
    ep = _energy(M, mu, k, Np, np.ones(m))
    if plane_test == "angle":
        cone_angle = np.arccos(np.clip(best_c, -1.0, 1.0))
        plane = _angle_residual(normals, R, Np, np.zeros(m)) <= _angle_residual(
            normals, R, best_N, cone_angle
        )
    else:
        plane = ep <= best_e + 1e-15 * k
    axis = np.where(plane[:, None], Np, best_N)
    cos_theta = np.where(plane, 1.0, best_c)
    energy = np.where(plane, ep, best_e)
    flip = np.einsum("ij,ij->i", mu, axis) < 0
    axis[flip] *= -1.0
    cos_theta[flip] *= -1.0
    return axis, cos_theta, plane, np.maximum(energy, 0.0)


def _angle_residual(normals, R, N, theta):
    """``Σ_j R_tj (∠(n_j, N_t) − θ_t)²`` per row t: squared angles to the normal circle."""
    rows = np.repeat(np.arange(R.shape[0]), np.diff(R.indptr))
    dots = np.clip(np.einsum("ij,ij->i", normals[R.indices], N[rows]), -1.0, 1.0)
    r = (np.arccos(dots) - theta[rows]) ** 2 * R.data
    return np.bincount(rows, weights=r, minlength=R.shape[0])


def _energy(M, mu, k, N, c):
    """Eq. 1, ``k/4 (NᵀMN − 2c μ·N + c²)``."""
    quad = np.einsum("ij,ijk,ik->i", N, M, N)
    return 0.25 * k * (quad - 2.0 * c * np.einsum("ij,ij->i", mu, N) + c * c)


def _sphere_quadratic_min(
    M: NDArray[np.float64], b: NDArray[np.float64], eig: tuple | None = None
) -> NDArray[np.float64]:
    """Global minimiser over |N| = 1 of ``NᵀMN − 2 b·N`` for each of m symmetric M (m,3,3).

    Trust-region subproblem: N = (M − λI)⁻¹ b with λ ≤ λ_min(M) and |N| = 1. In the
    eigenbasis of M, N_i = β_i / t_i with t_i = m_i − λ. With t = t_0 = m_0 − λ on
    (0, |β|], g(t) = 1/|N| − 1 rises from −1 (or the hard case) to at least 0 and is
    concave (Moré and Sorensen 1983), so a few bisections in log t followed by Newton
    steps from the left converge monotonically. The component along the smallest
    eigenvector is then set from |N| = 1, which also covers the hard case (β_0 = 0).
    ``eig``: ``np.linalg.eigh(M)`` when the caller has it.
    """
    with np.errstate(divide="ignore", invalid="ignore", under="ignore"):
        return _sphere_quadratic_min_impl(M, b, np.linalg.eigh(M) if eig is None else eig)


def eigh3(A: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Eigenvalues (m,3), ascending, and unit eigenvectors (m,3,3) (columns) of m
    symmetric 3x3 matrices (m,3,3): ``np.linalg.eigh`` for this case, batched.

    Cyclic Jacobi rotations (Golub and Van Loan, Sec. 8.5) on the six distinct entries as
    (m,) arrays, a fixed number of sweeps: a few times faster than LAPACK called once per
    matrix, and as accurate (residual and orthogonality at the rounding level). Row by row
    the same numbers, whatever the batch. Only the upper triangle of A is read.

    Examples
    --------
    >>> lam, Q = eigh3(np.diag([3.0, 1.0, 2.0])[None])
    >>> lam.round(12).tolist(), np.abs(Q[0, :, 0]).round(12).tolist()
    ([[1.0, 2.0, 3.0]], [0.0, 1.0, 0.0])
    """
    m = len(A)
    d = [A[:, 0, 0].copy(), A[:, 1, 1].copy(), A[:, 2, 2].copy()]
    off = {(0, 1): A[:, 0, 1].copy(), (0, 2): A[:, 0, 2].copy(), (1, 2): A[:, 1, 2].copy()}
    v = [[np.zeros(m) for _ in range(3)] for _ in range(3)]
    for i in range(3):
        v[i][i] = np.ones(m)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for _ in range(_JACOBI_SWEEPS):
            for p, q, r in ((0, 1, 2), (0, 2, 1), (1, 2, 0)):
                apq = off[(p, q)]
                # The rotation zeroing apq: t = tan of its angle, the smaller root.
                theta = (d[q] - d[p]) / (2.0 * apq)
                t = np.where(theta < 0.0, -1.0, 1.0) / (
                    np.abs(theta) + np.sqrt(theta * theta + 1.0)
                )
                t = np.where(apq == 0.0, 0.0, np.where(np.isnan(t), 1.0, t))
                c = 1.0 / np.sqrt(t * t + 1.0)
                s = t * c
                d[p] = d[p] - t * apq
                d[q] = d[q] + t * apq
                off[(p, q)] = np.zeros(m)
                rp, rq = (min(r, p), max(r, p)), (min(r, q), max(r, q))
                arp, arq = off[rp], off[rq]
                off[rp] = c * arp - s * arq
                off[rq] = s * arp + c * arq
                for row in v:
                    vp, vq = row[p], row[q]
                    row[p] = c * vp - s * vq
                    row[q] = s * vp + c * vq
    lam = np.stack(d, axis=1)
    Q = np.stack([np.stack(row, axis=1) for row in v], axis=1)
    order = np.argsort(lam, axis=1, kind="stable")
    return np.take_along_axis(lam, order, axis=1), np.take_along_axis(Q, order[:, None, :], axis=2)


def _sum3(x):
    """``x.sum(axis=1)`` for (m, 3) rows, added in the same order (the same numbers), without
    numpy's slow reduction over a short last axis."""
    return (x[:, 0] + x[:, 1]) + x[:, 2]


def _sphere_quadratic_min_impl(M, b, eig):
    m_eig, Q = eig
    beta = np.einsum("mji,mj->mi", Q, b)
    beta2 = beta**2
    bnorm = np.sqrt(_sum3(beta2))
    gap = m_eig - m_eig[:, :1]
    hi = np.log(np.maximum(bnorm, 1e-300)) + 1e-12
    lo = hi - 80.0
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        t = np.exp(mid)[:, None] + gap
        too_long = _sum3(beta2 / (t * t)) > 1.0
        lo = np.where(too_long, mid, lo)
        hi = np.where(too_long, hi, mid)
    t0, t_hi = np.exp(lo), np.exp(hi)
    for _ in range(_NEWTON):
        t = t0[:, None] + gap
        s = _sum3(beta2 / (t * t))
        ds = _sum3(beta2 / t**3)
        ok = (s > 0) & (ds > 0)
        s_safe = np.where(ok, s, 1.0)
        g = 1.0 / np.sqrt(s_safe) - 1.0
        dg = np.where(ok, ds, 1.0) / s_safe**1.5
        step = np.where(ok, -g / dg, 0.0)
        t0 = np.clip(t0 + step, t0, t_hi)
    t = t0[:, None] + gap
    y = np.where(t > 0, beta / t, 0.0)
    rest = np.sum(y[:, 1:] ** 2, axis=1)
    sign = np.where(beta[:, 0] < 0, -1.0, 1.0)
    y[:, 0] = sign * np.sqrt(np.maximum(1.0 - rest, 0.0))
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    return np.einsum("mij,mj->mi", Q, y)
