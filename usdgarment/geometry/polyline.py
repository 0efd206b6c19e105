"""Polylines in the plane or in space: arc length, distances to segments, nearest points.

Shared by the sketch stage (Sec. 3: strokes, silhouettes, seams), the patterns (Sec. 4.4:
borders, notches) and the posed folds (Sec. 6.2).
"""

import numpy as np
from numpy.typing import NDArray

__all__ = ["arc_length", "nearest_on_polyline", "point_segment_distance", "polyline_length"]


def arc_length(P: NDArray) -> NDArray[np.float64]:
    """Cumulative arc length (k,) of the polyline ``P`` (k,d), starting at 0, in P's units.

    Example
    -------
    >>> arc_length(np.array([[0.0, 0], [3, 4], [3, 5]])).tolist()
    [0.0, 5.0, 6.0]
    """
    seg = np.linalg.norm(np.diff(P, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(seg)])


def polyline_length(P: NDArray) -> float:
    """Total length of the polyline ``P`` (k,d) in P's units (0 for fewer than 2 points);
    the sum of its segment lengths (pairwise summation: may differ from ``arc_length(P)[-1]``
    in the last bits).

    Example
    -------
    >>> polyline_length(np.array([[0.0, 0], [3, 4], [3, 5]]))
    6.0
    """
    return float(np.linalg.norm(np.diff(P, axis=0), axis=1).sum())


def point_segment_distance(Q: NDArray, A: NDArray, B: NDArray):
    """Distances (q,s) from points ``Q`` (q,d) to the segments ``A``->``B`` (s,d), and the
    parameters t (q,s) in [0, 1] of the closest points ``A + t (B - A)``.

    Example
    -------
    >>> d, t = point_segment_distance(np.array([[1.0, 1]]), np.zeros((1, 2)), np.array([[2.0, 0]]))
    >>> d.tolist(), t.tolist()
    ([[1.0]], [[0.5]])
    """
    AB = B - A
    L2 = np.maximum(np.einsum("ij,ij->i", AB, AB), 1e-24)
    AQ = Q[:, None, :] - A[None, :, :]
    t = np.clip(np.einsum("qsj,sj->qs", AQ, AB) / L2, 0.0, 1.0)
    C = A[None] + t[..., None] * AB[None]
    return np.linalg.norm(Q[:, None, :] - C, axis=2), t


def nearest_on_polyline(Q: NDArray, P: NDArray, closed: bool = False):
    """Nearest points on the polyline ``P`` (k,d) (a closed loop with ``closed``) to the
    points ``Q`` (q,d).

    Returns ``(dist (q,), segment index (q,), parameter t (q,), point (q,d))``.

    Example
    -------
    >>> d, j, t, X = nearest_on_polyline(np.array([[1.0, 1]]), np.array([[0.0, 0], [2, 0]]))
    >>> d.tolist(), j.tolist(), X.tolist()
    ([1.0], [0], [[1.0, 0.0]])
    """
    A = P
    B = np.roll(P, -1, axis=0) if closed else P[1:]
    if not closed:
        A = P[:-1]
    D, T = point_segment_distance(np.atleast_2d(Q), A, B)
    j = np.argmin(D, axis=1)
    r = np.arange(len(j))
    t = T[r, j]
    return D[r, j], j, t, A[j] + t[:, None] * (B[j] - A[j])
