"""Which triangle of a planar triangulation holds each point, with its barycentric
coordinates (e.g. a control grid in a sewing pattern, Sec. 6.1)."""

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["locate_in_triangles"]


def locate_in_triangles(
    UV: ArrayLike, F: ArrayLike, Q: ArrayLike, *, tol: float = -1e-9
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """The triangle of ``(UV, F)`` holding each point of ``Q`` and the point's barycentric
    coordinates in it.

    The result is the one of the brute force over every (point, triangle) pair: the
    triangle whose smallest barycentric coordinate is largest (the lowest index on ties,
    e.g. a point on a shared edge), if that coordinate is at least ``tol``; else none.
    Only the triangles whose bounding box (grown by a millionth of its size) holds the
    point are tried, found through a uniform grid of cells of the median triangle size, so
    the cost grows with the number of points and triangles, not with their product; the
    coordinates are computed by the same operations, so they are the same numbers.

    Parameters
    ----------
    UV : (n,2) float, vertex positions (e.g. a pattern, cm).
    F : (m,3) int, triangles; a zero-area triangle never holds a point.
    Q : (k,2) float, points.
    tol : the smallest barycentric coordinate still counted as inside (<= 0).

    Returns
    -------
    tri : (k,) int64, the triangle of every point, -1 where none holds it.
    bary : (k,3) float64, its barycentric coordinates (weights of ``F[tri]``'s corners);
        zeros where ``tri`` is -1.

    Examples
    --------
    >>> UV = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    >>> F = np.array([[0, 1, 2], [0, 2, 3]])
    >>> tri, bary = locate_in_triangles(UV, F, [[0.75, 0.25], [0.25, 0.75], [0.5, 0.5], [2, 2]])
    >>> tri.tolist()
    [0, 1, 0, -1]
    >>> bary[0].round(6).tolist()
    [0.25, 0.5, 0.25]
    """
    UV = np.asarray(UV, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    Q = np.asarray(Q, dtype=np.float64).reshape(-1, 2)
    if UV.ndim != 2 or UV.shape[1] != 2 or F.ndim != 2 or F.shape[1] != 3:
        raise ValueError(f"UV must be (n,2) and F (m,3), got {UV.shape} and {F.shape}")
    if len(F) and (F.min() < 0 or F.max() >= len(UV)):
        raise ValueError("F indexes vertices outside UV")
    if not (np.isfinite(UV).all() and np.isfinite(Q).all()) or tol > 0:
        raise ValueError("UV and Q must be finite and tol <= 0")
    tri = np.full(len(Q), -1, np.int64)
    bary = np.zeros((len(Q), 3))
    if len(F) == 0 or len(Q) == 0:
        return tri, bary
    A, B, C = UV[F[:, 0]], UV[F[:, 1]], UV[F[:, 2]]
    e1, e2 = B - A, C - A
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    det = np.where(np.abs(det) > 1e-300, det, 1e-300)

    # Cells of the triangles' grown bounding boxes, as sorted (cell, triangle) pairs.
    lo = np.minimum(np.minimum(A, B), C)
    hi = np.maximum(np.maximum(A, B), C)
    extent = (hi - lo).max(axis=1)
    grow = (1e-6 * (1.0 + extent))[:, None]
    lo, hi = lo - grow, hi + grow
    h = max(float(np.median(extent)), 1e-12)
    origin = lo.min(axis=0)
    i0 = np.floor((lo - origin) / h).astype(np.int64)
    i1 = np.floor((hi - origin) / h).astype(np.int64)
    nx, ny = int(i1[:, 0].max()) + 1, int(i1[:, 1].max()) + 1
    cy = i1[:, 1] - i0[:, 1] + 1
    count = (i1[:, 0] - i0[:, 0] + 1) * cy
    t = np.repeat(np.arange(len(F)), count)
    k = np.arange(len(t)) - np.repeat(np.cumsum(count) - count, count)
    cell = (i0[t, 0] + k // cy[t]) * ny + i0[t, 1] + k % cy[t]
    order = np.lexsort((t, cell))
    cell, t = cell[order], t[order]

    # Every point against the triangles of its cell.
    qi = np.floor((Q - origin) / h).astype(np.int64)
    ok = (qi[:, 0] >= 0) & (qi[:, 0] < nx) & (qi[:, 1] >= 0) & (qi[:, 1] < ny)
    qcell = np.where(ok, qi[:, 0] * ny + qi[:, 1], -1)
    start = np.searchsorted(cell, qcell, "left")
    n = np.where(ok, np.searchsorted(cell, qcell, "right") - start, 0)
    p = np.repeat(np.arange(len(Q)), n)
    if len(p) == 0:
        return tri, bary
    ct = t[start[p] + np.arange(len(p)) - np.repeat(np.cumsum(n) - n, n)]
    d = Q[p] - A[ct]
    wb = (d[:, 0] * e2[ct, 1] - d[:, 1] * e2[ct, 0]) / det[ct]
    wc = (e1[ct, 0] * d[:, 1] - e1[ct, 1] * d[:, 0]) / det[ct]
    wa = 1.0 - wb - wc
    worst = np.minimum(np.minimum(wa, wb), wc)
    # Per point, the first candidate (lowest triangle) of the largest smallest coordinate.
    o = np.lexsort((ct, -worst, p))
    first = o[np.r_[True, p[o][1:] != p[o][:-1]]]
    sel = first[worst[first] >= tol]
    tri[p[sel]] = ct[sel]
    bary[p[sel]] = np.stack([wa[sel], wb[sel], wc[sel]], axis=-1)
    return tri, bary
