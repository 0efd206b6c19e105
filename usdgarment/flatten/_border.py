"""Seam-true refinement of a flattening: border edges keep their 3D lengths.

A panel that is not exactly developable cannot be flattened isometrically; ABF++ (angle
based, close to conformal) puts the residual area distortion into a slowly varying scale,
which is largest along the border, so the two sides of a seam come out several percent
apart. This refinement is an as-rigid-as-possible (ARAP) local/global iteration (Liu,
Zhang, Xu, Gotsman, Gortler, "A local/global approach to mesh parameterization", SGP 2008)
started from the ABF++ layout, with an extra, heavily weighted term per border edge that
asks for its 3D length in its current 2D direction. The interior absorbs what the border
no longer takes.
"""

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray


def _local_frames(V: NDArray, F: NDArray) -> NDArray[np.float64]:
    """(m,3,2): each triangle laid isometrically into its own plane."""
    e1 = V[F[:, 1]] - V[F[:, 0]]
    e2 = V[F[:, 2]] - V[F[:, 0]]
    l1 = np.linalg.norm(e1, axis=1)
    x = e1 / l1[:, None]
    nrm = np.cross(e1, e2)
    y = np.cross(nrm / np.linalg.norm(nrm, axis=1)[:, None], x)
    P = np.zeros((len(F), 3, 2))
    P[:, 1, 0] = l1
    P[:, 2, 0] = (e2 * x).sum(1)
    P[:, 2, 1] = (e2 * y).sum(1)
    return P


def keep_border_lengths(
    V: NDArray[np.float64],
    F: NDArray[np.int64],
    UV: NDArray[np.float64],
    *,
    border_weight: float = 1000.0,
    max_iterations: int = 200,
    tolerance: float = 1e-7,
) -> tuple[NDArray[np.float64], int]:
    """ARAP refinement of ``UV`` whose border edges keep their 3D lengths.

    Energy: sum over the triangles' half-edges of w_ij |(u_i - u_j) - R_t (p_i - p_j)|^2
    (cotangent weights w_ij of the 3D triangle, clamped to [1e-3, 1e3], R_t the best
    rotation of triangle t) plus, per border edge, ``border_weight`` * median(w) *
    |(u_i - u_j) - l_ij d_ij|^2 with l_ij the 3D length and d_ij the current 2D
    direction. The system matrix is fixed: factored once, two right-hand sides per
    iteration.

    Parameters
    ----------
    V : (n,3) cm; F : (m,3) int64 disk panel; UV : (n,2) cm, the starting layout.
    border_weight : weight of the border-length term relative to a median edge.
    max_iterations : local/global iterations at most.
    tolerance : stop when no vertex moves by more than ``tolerance`` times the panel size.

    Returns
    -------
    UV : (n,2) cm, the refined layout (not rescaled).
    iterations : iterations done.
    """
    n = len(V)
    P = _local_frames(V, F)
    cot = np.empty((len(F), 3))
    for k in range(3):
        a = P[:, (k + 1) % 3] - P[:, k]
        b = P[:, (k + 2) % 3] - P[:, k]
        cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
        cot[:, k] = (a * b).sum(1) / np.where(np.abs(cross) > 0, cross, 1e-300)
    cot = 0.5 * np.clip(cot, 1e-3, 1e3)
    # Half-edge k of triangle t joins corners k+1 and k+2 (opposite corner k).
    hi = np.concatenate([F[:, (k + 1) % 3] for k in range(3)])
    hj = np.concatenate([F[:, (k + 2) % 3] for k in range(3)])
    hw = np.concatenate([cot[:, k] for k in range(3)])
    dP = np.concatenate([P[:, (k + 1) % 3] - P[:, (k + 2) % 3] for k in range(3)])
    key = np.minimum(hi, hj) * n + np.maximum(hi, hj)
    _, inv, count = np.unique(key, return_inverse=True, return_counts=True)
    border = np.flatnonzero(count[inv] == 1)
    bi, bj = hi[border], hj[border]
    blen = np.linalg.norm(V[bi] - V[bj], axis=1)
    wb = float(border_weight) * float(np.median(hw))
    ei = np.concatenate([hi, bi])
    ej = np.concatenate([hj, bj])
    ew = np.concatenate([hw, np.full(len(bi), wb)])
    L = sp.coo_matrix(
        (np.concatenate([ew, ew, -ew, -ew]), (np.r_[ei, ej, ei, ej], np.r_[ei, ej, ej, ei])),
        shape=(n, n),
    ).tocsc()
    # Translation is free; one vertex is held by a tiny regulariser towards its place.
    reg = sp.csc_matrix(([1e-9 * wb], ([0], [0])), shape=(n, n))
    lu = spla.splu((L + reg).tocsc())
    U = np.array(UV, dtype=np.float64)
    size = float(np.ptp(U, axis=0).max())
    m = len(F)
    wx, wy = hw * dP[:, 0], hw * dP[:, 1]
    it = 0
    while it < max_iterations:
        it += 1
        # np.take: row gathers several times as fast as U[hi] (the same values).
        dU = np.take(U, hi, axis=0) - np.take(U, hj, axis=0)
        # S = sum over a triangle's half-edges of w dU dPᵀ; only the rotation part is used.
        ux, uy = dU[:, 0], dU[:, 1]
        s00 = (ux * wx).reshape(3, m).sum(0)
        s01 = (ux * wy).reshape(3, m).sum(0)
        s10 = (uy * wx).reshape(3, m).sum(0)
        s11 = (uy * wy).reshape(3, m).sum(0)
        # The rotation nearest to S (its polar factor), in closed form for 2 x 2.
        th = np.arctan2(s10 - s01, s00 + s11)
        c, s = np.tile(np.cos(th), 3), np.tile(np.sin(th), 3)
        rx = c * wx - s * wy
        ry = s * wx + c * wy
        d = np.take(dU, border, axis=0)
        d = d / np.maximum(np.linalg.norm(d, axis=1), 1e-300)[:, None] * (wb * blen)[:, None]
        rx = np.concatenate([rx, d[:, 0]])
        ry = np.concatenate([ry, d[:, 1]])
        b = np.stack(
            [np.bincount(ei, r, n) - np.bincount(ej, r, n) for r in (rx, ry)],
            axis=1,
        )
        b[0] += 1e-9 * wb * U[0]
        U_new = lu.solve(b)
        step = float(np.abs(U_new - U).max())
        U = U_new
        if step <= tolerance * size:
            break
    return U, it
