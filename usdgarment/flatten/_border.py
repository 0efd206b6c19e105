"""Seam-true, true-size refinement of a flattening: sewn border edges keep their 3D
lengths and the pattern keeps the 3D area.

A panel that is not exactly developable cannot be flattened isometrically; ABF++ (angle
based, close to conformal) puts the residual area distortion into a slowly varying scale,
which is largest along the border, so the two sides of a seam come out several percent
apart. This refinement is an as-rigid-as-possible (ARAP) local/global iteration (Liu,
Zhang, Xu, Gotsman, Gortler, "A local/global approach to mesh parameterization", SGP 2008)
started from the ABF++ layout, with an extra, heavily weighted term per held border edge
that asks for its 3D length in its current 2D direction.

Holding the border alone lets the interior area drift (a panel of positive curvature
comes out a few percent small: its true border encloses less than its 3D area). The
triangles' rest shapes are therefore scaled by one factor ``s``: for fixed rotations the
global step is linear in ``s`` (``U(s) = s U_rest + U_held``), so the pattern area is a
quadratic in ``s`` and each global step takes the ``s`` that gives exactly the 3D area.
The interior then absorbs the area, the held edges keep their lengths, and the free
border (hems, necklines, cuffs) moves as it needs to.
"""

import logging

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from usdgarment.flatten._solve import SPDSolver

log = logging.getLogger("usdgarment.flatten.abf")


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


def _edges(F: NDArray, U: NDArray) -> tuple[NDArray, NDArray]:
    # np.take: row gathers several times as fast as fancy indexing (the same values).
    U0 = np.take(U, F[:, 0], axis=0)
    return np.take(U, F[:, 1], axis=0) - U0, np.take(U, F[:, 2], axis=0) - U0


def _area_scale(F: NDArray, Ur: NDArray, Uh: NDArray, target: float, s0: float) -> float:
    """The ``s`` nearest ``s0`` with area(s Ur + Uh) == target (a quadratic in s); the
    minimiser of |area - target| when no real root exists."""
    r1, r2 = _edges(F, Ur)
    h1, h2 = _edges(F, Uh)
    a = 0.5 * float((r1[:, 0] * r2[:, 1] - r1[:, 1] * r2[:, 0]).sum())
    c = 0.5 * float((h1[:, 0] * h2[:, 1] - h1[:, 1] * h2[:, 0]).sum())
    b = 0.5 * float(
        (
            r1[:, 0] * h2[:, 1] - r1[:, 1] * h2[:, 0] + h1[:, 0] * r2[:, 1] - h1[:, 1] * r2[:, 0]
        ).sum()
    )
    if abs(a) < 1e-300:
        return s0 if abs(b) < 1e-300 else (target - c) / b
    disc = b * b - 4 * a * (c - target)
    if disc < 0:
        return -b / (2 * a)
    roots = (-b + np.array([-1.0, 1.0]) * np.sqrt(disc)) / (2 * a)
    return float(roots[np.argmin(np.abs(roots - s0))])


def keep_border_lengths(
    V: NDArray[np.float64],
    F: NDArray[np.int64],
    UV: NDArray[np.float64],
    *,
    held: NDArray[np.int64] | None = None,
    true_area: bool = True,
    border_weight: float = 1000.0,
    max_iterations: int = 200,
    tolerance: float = 1e-7,
) -> tuple[NDArray[np.float64], int]:
    """ARAP refinement of ``UV`` whose held border edges keep their 3D lengths.

    Energy: sum over the triangles' half-edges of w_ij |(u_i - u_j) - s R_t (p_i - p_j)|^2
    (cotangent weights w_ij of the 3D triangle, clamped to [1e-3, 1e3], R_t the best
    rotation of triangle t) plus, per held border edge, ``border_weight`` * median(w) *
    |(u_i - u_j) - l_ij d_ij|^2 with l_ij the 3D length and d_ij the 2D direction of the
    last iterate. ``s`` = 1 without ``true_area``; with it, each global step takes the s
    that makes the pattern area equal to the 3D area. The system matrix is fixed:
    factored once, four right-hand sides per iteration (two without ``true_area``).

    Parameters
    ----------
    V : (n,3) cm; F : (m,3) int64 disk panel; UV : (n,2) cm, the starting layout.
    held : (k,2) vertex pairs: the border edges held to their 3D length (the sewn ones:
        seams, dart legs); pairs that are not border edges are ignored. None holds every
        border edge.
    true_area : hold the pattern area at the 3D area (see the module docstring).
    border_weight : weight of the border-length term relative to a median edge.
    max_iterations : local/global iterations at most.
    tolerance : stop when no edge length changes by more than ``tolerance`` times the
        median edge length in an iteration.

    Returns
    -------
    UV : (n,2) cm, the refined layout (true size with ``true_area``; not rescaled).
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
    if held is not None:
        h = np.sort(np.asarray(held, np.int64).reshape(-1, 2), axis=1)
        keep = np.isin(key[border], h[:, 0] * n + h[:, 1])
        border, bi, bj, blen = border[keep], bi[keep], bj[keep], blen[keep]
    wb = float(border_weight) * float(np.median(hw))
    ei = np.concatenate([hi, bi])
    ej = np.concatenate([hj, bj])
    ew = np.concatenate([hw, np.full(len(bi), wb)])
    L = sp.coo_matrix(
        (np.concatenate([ew, ew, -ew, -ew]), (np.r_[ei, ej, ei, ej], np.r_[ei, ej, ej, ei])),
        shape=(n, n),
    ).tocsc()
    # b = sum over edges (i, j) of +r at i and -r at j.
    k = np.arange(len(ei))
    incidence = sp.csr_matrix(
        (np.r_[np.ones(len(ei)), -np.ones(len(ei))], (np.r_[ei, ej], np.r_[k, k])),
        shape=(n, len(ei)),
    )
    # Translation is free; one vertex is held by a tiny regulariser towards its place.
    reg = sp.csc_matrix(([1e-9 * wb], ([0], [0])), shape=(n, n))
    lu = SPDSolver(L + reg)
    U = np.array(UV, dtype=np.float64)
    target = 0.5 * float(
        np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1).sum()
    )
    scale = float(np.median(np.linalg.norm(dP, axis=1)))
    dU = np.take(U, hi, axis=0) - np.take(U, hj, axis=0)
    length = np.sqrt((dU * dU).sum(1))
    m = len(F)
    nh = len(hi)
    # Half-edge arrays hold the three half-edges of every triangle as three blocks of m:
    # seen as (3, m) they broadcast against per-triangle values without tiling.
    wx, wy = (hw * dP[:, 0]).reshape(3, m), (hw * dP[:, 1]).reshape(3, m)
    # Columns: the rest shapes' pull (x, y), then the held edges' pull (x, y); both
    # together when s stays 1. Every slot that is not zero is rewritten each iteration.
    cols = 4 if true_area else 2
    r = np.zeros((nh + len(bi), cols))
    wbl = (wb * blen)[:, None]
    s_area = 1.0
    it = 0
    while it < max_iterations:
        it += 1
        # dU: the current layout's half-edge vectors (the last iteration's new ones).
        # S = sum over a triangle's half-edges of w dU dPᵀ; only the rotation part is used.
        ux, uy = dU[:, 0].reshape(3, m), dU[:, 1].reshape(3, m)
        s00 = (ux * wx).sum(0)
        s01 = (ux * wy).sum(0)
        s10 = (uy * wx).sum(0)
        s11 = (uy * wy).sum(0)
        # The rotation nearest to S (its polar factor), in closed form for 2 x 2.
        cs, sn = s00 + s11, s10 - s01
        h = np.hypot(cs, sn)
        h[h == 0] = 1.0
        c, s = cs / h, sn / h
        c[(cs == 0) & (sn == 0)] = 1.0
        d = np.take(dU, border, axis=0)
        d = d / np.maximum(np.sqrt((d * d).sum(1)), 1e-300)[:, None] * wbl
        r[:nh, 0] = (c * wx - s * wy).ravel()
        r[:nh, 1] = (s * wx + c * wy).ravel()
        r[nh:, cols - 2 :] = d
        b = incidence @ r
        b[0, cols - 2 :] += 1e-9 * wb * U[0]
        X = lu.solve(b)
        if true_area:
            Ur, Uh = X[:, :2], X[:, 2:]
            s_area = _area_scale(F, Ur, Uh, target, s_area)
            U_new = s_area * Ur + Uh
        else:
            U_new = X
        # The shape has settled when no edge length moves (a slow rigid drift may remain).
        # np.take: row gathers several times as fast as U[hi] (the same values).
        dU = np.take(U_new, hi, axis=0) - np.take(U_new, hj, axis=0)
        new_length = np.sqrt((dU * dU).sum(1))
        step = float(np.abs(new_length - length).max())
        U, length = U_new, new_length
        if step <= tolerance * scale:
            break
    return U, it


def refine(
    V: NDArray[np.float64],
    F: NDArray[np.int64],
    UV: NDArray[np.float64],
    *,
    held: NDArray[np.int64] | None = None,
    true_area: bool = True,
    **options,
) -> tuple[NDArray[np.float64] | None, str]:
    """``keep_border_lengths`` with the area held, then (where that flips a triangle: a
    border held all round that encloses less than the 3D area) without it.

    ``options``: further keywords of ``keep_border_lengths``. Returns ``(UV, what)``: the
    flip-free layout and "border + area" or "border"; or
    ``(None, "")`` when both flip. Each refusal is logged as a warning.
    """
    for area in (True, False) if true_area else (False,):
        U, steps = keep_border_lengths(V, F, UV, held=held, true_area=area, **options)
        e1 = U[F[:, 1]] - U[F[:, 0]]
        e2 = U[F[:, 2]] - U[F[:, 0]]
        if np.all(np.isfinite(U)) and np.all(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] > 0):
            log.debug("border-length refinement in %d iterations", steps)
            return U, "border + area" if area else "border"
        log.warning(
            "abf: the border-length refinement%s flips triangles",
            " with the 3D area" if area else "",
        )
    return None, ""
