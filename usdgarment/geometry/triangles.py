"""Triangles: the vectorised closest point of a point on a triangle (Ericson's
Voronoi-region walk), shared by the body's distance field (Sec. 3) and the posed body's
collision pass (Sec. 6.2). Plain numpy in and out; validate inputs with
:func:`usdgarment.geometry.mesh.validate_mesh` first.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from usdgarment._threads import split_rows

__all__ = [
    "EDGE_AB",
    "EDGE_BC",
    "EDGE_CA",
    "FACE",
    "VERT_A",
    "VERT_B",
    "VERT_C",
    "closest_on_triangles",
    "closest_pairs",
    "closest_points",
    "triangle_constants",
]

#: Closest-feature codes returned by :func:`closest_pairs`: the face, a vertex, an edge.
FACE, VERT_A, VERT_B, VERT_C, EDGE_AB, EDGE_BC, EDGE_CA = range(7)

# Point-triangle pairs from which closest_on_triangles splits the work over threads.
_PARALLEL_PAIRS = 1 << 15


def triangle_constants(V: NDArray[np.float64], F: NDArray[np.int64]) -> NDArray[np.float64]:
    """(m,12) per triangle: A, B - A, C - A and the dot products ab.ab, ab.ac, ac.ac.

    Example
    -------
    >>> V = np.array([[0.0, 0, 0], [2, 0, 0], [0, 2, 0]])  # one triangle, cm
    >>> K = triangle_constants(V, np.array([[0, 1, 2]]))
    >>> K.shape
    (1, 12)
    """
    A = np.take(V, F[:, 0], axis=0)
    ab = np.take(V, F[:, 1], axis=0) - A
    ac = np.take(V, F[:, 2], axis=0) - A
    dots = np.stack(
        [
            np.einsum("ij,ij->i", ab, ab),
            np.einsum("ij,ij->i", ab, ac),
            np.einsum("ij,ij->i", ac, ac),
        ],
        axis=1,
    )
    return np.concatenate([A, ab, ac, dots], axis=1)


def closest_on_triangles(
    P: NDArray[np.float64], tri: NDArray[np.int64], K: NDArray[np.float64], points: bool = False
) -> tuple[NDArray, ...]:
    """:func:`closest_pairs`, split over the cores for large inputs (element-wise, so the
    result is the same bit for bit; numpy releases the GIL in these array operations).

    Example
    -------
    >>> V = np.array([[0.0, 0, 0], [2, 0, 0], [0, 2, 0]])  # one triangle, cm
    >>> K = triangle_constants(V, np.array([[0, 1, 2]]))
    >>> closest_on_triangles(np.array([[0.5, 0.5, 1.0]]), np.array([0]), K)[3].tolist()
    [1.0]
    """
    out = split_rows(
        lambda a, b: closest_pairs(P[a:b], tri[a:b], K, points), len(tri), _PARALLEL_PAIRS
    )
    if len(out) == 1:
        return out[0]
    return tuple(np.concatenate(x) for x in zip(*out, strict=True))


def closest_pairs(
    P: NDArray[np.float64], tri: NDArray[np.int64], K: NDArray[np.float64], points: bool = False
) -> tuple[NDArray, ...]:
    """Closest point of triangle ``tri[i]`` to ``P[i]`` as ``A + v (B - A) + w (C - A)``.

    The Voronoi-region walk of Ericson, *Real-Time Collision Detection* (2005), Sec. 5.1.5,
    vectorised; all six dot products follow from two per pair and the per-triangle
    constants ``K`` of :func:`triangle_constants`. Returns ``(v, w, feature, dist2)`` with
    the region of the closest point (``FACE``, a vertex or an edge code) and the squared
    distance, and with ``points`` the closest points (n,3) too. A degenerate (zero-area)
    triangle falls back to its nearest vertex.

    Example
    -------
    >>> V = np.array([[0.0, 0, 0], [2, 0, 0], [0, 2, 0]])  # one triangle, cm
    >>> K = triangle_constants(V, np.array([[0, 1, 2]]))
    >>> P = np.array([[0.5, 0.5, 1.0], [3.0, 0, 0]])  # above the face; beyond vertex B
    >>> v, w, feature, dist2 = closest_pairs(P, np.array([0, 0]), K)
    >>> v.tolist(), w.tolist(), feature.tolist() == [FACE, VERT_B], dist2.tolist()
    ([0.25, 1.0], [0.25, 0.0], True, [1.0, 1.0])
    """
    k = np.take(K, tri, axis=0)  # a row gather, several times as fast as K[tri]
    ap = P - k[:, 0:3]
    ab = k[:, 3:6]
    ac = k[:, 6:9]
    aa, bc, cc = k[:, 9], k[:, 10], k[:, 11]
    d1 = np.einsum("ij,ij->i", ab, ap)
    d2 = np.einsum("ij,ij->i", ac, ap)
    d3 = d1 - aa
    d4 = d2 - bc
    d5 = d1 - bc
    d6 = d2 - cc
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        v = vb / denom
        w = vc / denom
        feature = np.full(d1.shape, FACE, np.int8)
        # Ericson's regions in reverse order, so that the first one that holds wins.
        e = (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0)
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        v, w, feature[e] = np.where(e, 1.0 - t, v), np.where(e, t, w), EDGE_BC
        e = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        v, w, feature[e] = np.where(e, 0.0, v), np.where(e, d2 / (d2 - d6), w), EDGE_CA
        e = (d6 >= 0) & (d5 <= d6)
        v, w, feature[e] = np.where(e, 0.0, v), np.where(e, 1.0, w), VERT_C
        e = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        v, w, feature[e] = np.where(e, d1 / (d1 - d3), v), np.where(e, 0.0, w), EDGE_AB
        e = (d3 >= 0) & (d4 <= d3)
        v, w, feature[e] = np.where(e, 1.0, v), np.where(e, 0.0, w), VERT_B
        e = (d1 <= 0) & (d2 <= 0)
        v, w, feature[e] = np.where(e, 0.0, v), np.where(e, 0.0, w), VERT_A
    bad = ~(np.isfinite(v) & np.isfinite(w))
    if bad.any():
        zero = np.zeros(np.count_nonzero(bad))
        corners = np.stack([zero, d1[bad] - 0.5 * aa[bad], d2[bad] - 0.5 * cc[bad]], axis=1)
        nearest = np.argmax(corners, axis=1)  # max of p.x - |x|^2/2 over the corners
        v[bad] = nearest == 1
        w[bad] = nearest == 2
        feature[bad] = (VERT_A + nearest).astype(np.int8)
    dist2 = (
        np.einsum("ij,ij->i", ap, ap)
        - 2.0 * (v * d1 + w * d2)
        + v * v * aa
        + 2.0 * v * w * bc
        + w * w * cc
    )
    if points:
        Q = k[:, 0:3] + v[:, None] * ab + w[:, None] * ac
        return v, w, feature, np.maximum(dist2, 0.0), Q
    return v, w, feature, np.maximum(dist2, 0.0)


def closest_points(
    V: NDArray[np.float64],
    F: NDArray[np.int64],
    P: NDArray[np.float64],
    tri: NDArray[np.int64],
    K: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.int8]]:
    """Closest point of triangle ``tri[i]`` to ``P[i]``: ``(Q, dist, bary, feature)``.

    Example
    -------
    >>> V = np.array([[0.0, 0, 0], [2, 0, 0], [0, 2, 0]])
    >>> Q, dist, bary, feature = closest_points(
    ...     V, np.array([[0, 1, 2]]), np.array([[0.5, 0.5, 1.0]]), np.array([0])
    ... )
    >>> Q.tolist(), dist.tolist(), bary.tolist()
    ([[0.5, 0.5, 0.0]], [1.0], [[0.5, 0.25, 0.25]])
    """
    if K is None:
        K = triangle_constants(V, F)
    v, w, feature, _, Q = closest_on_triangles(P, tri, K, points=True)
    bary = np.stack([1.0 - v - w, v, w], axis=1)
    D = P - Q
    # |D| summed in np.linalg.norm's order (the same numbers), without its reduction.
    dist = np.sqrt((D[:, 0] * D[:, 0] + D[:, 1] * D[:, 1]) + D[:, 2] * D[:, 2])
    return Q, dist, bary, feature
