"""Exact closest triangle of a mesh for arbitrary points: k-d trees over the triangles'
centroids with a distance certificate, and a fast approximate query over surface samples.
Used by :class:`usdgarment.body.DistanceField` for its closest surface points and to
extrapolate outside its grid box (Sec. 3, Sec. 6.2).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from usdgarment.geometry.triangles import closest_on_triangles as _closest_on_triangles
from usdgarment.geometry.triangles import triangle_constants as _triangle_constants

__all__ = ["TriangleSearch"]


class TriangleSearch:
    """Exact closest triangle of a mesh for arbitrary points (k-d trees over centroids).

    The triangles are split by size (the distance R from centroid to farthest corner) into
    a few groups, each with a k-d tree over its centroids. Per group the ``k`` nearest
    centroids are tested exactly, ``k`` doubling until the k-th centroid is farther than
    ``u + R_group`` (``u`` the best distance found over all groups): no untested triangle of
    the group can then be closer. Ties go to the lowest triangle index.

    Example
    -------
    >>> import numpy as np
    >>> from usdgarment.body import capsule_body
    >>> body = capsule_body()
    >>> search = TriangleSearch(body.points, body.faces)
    >>> tri, bary, dist = search.query(np.array([[0.0, 200, 0]]))  # 30 cm above the head
    >>> dist.tolist(), bool(np.allclose(bary.sum(axis=1), 1.0))
    ([30.0], True)
    """

    def __init__(self, V: NDArray[np.float64], F: NDArray[np.int64]) -> None:
        self._K = _triangle_constants(V, F)
        T = V[F]
        centroids = T.mean(axis=1)
        radius = np.linalg.norm(T - centroids[:, None, :], axis=2).max(axis=1)
        cuts = np.unique(np.quantile(radius, [0.0, 0.75, 0.95, 1.0]))
        group = np.clip(np.searchsorted(cuts, radius, side="left") - 1, 0, None)
        self._groups = []
        for g in np.unique(group):
            members = np.flatnonzero(group == g)
            tree = cKDTree(centroids[members])
            self._groups.append((members, float(radius[members].max()), tree))

        # Surface samples (vertices and centroids) for the fast far-field query.
        owner = np.zeros(V.shape[0], dtype=np.int64)
        owner[F[::-1].reshape(-1)] = np.repeat(np.arange(F.shape[0])[::-1], 3)
        self._sample_owner = np.concatenate([owner, np.arange(F.shape[0])])
        self._samples = np.concatenate([V, centroids])
        self._sample_tree: cKDTree | None = None

    def approx(
        self, P: NDArray[np.float64], k: int = 4
    ) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
        """Like :meth:`query` over the triangles owning the k nearest surface samples.

        An upper bound of the distance; for a point at distance d from the surface it exceeds
        the true one by about ``r**2 / (2 d)`` (r the sample spacing), negligible far away.
        """
        if self._sample_tree is None:
            self._sample_tree = cKDTree(self._samples, balanced_tree=False, compact_nodes=False)
        n = P.shape[0]
        k = min(k, self._samples.shape[0])
        _, near = self._sample_tree.query(P, k=k)
        cand = self._sample_owner[near.reshape(n, k)]
        d2 = _closest_on_triangles(np.repeat(P, k, axis=0), cand.reshape(-1), self._K)[3]
        best = cand[np.arange(n), np.lexsort((cand, d2.reshape(n, k)), axis=1)[:, 0]]
        v, w, _, d2 = _closest_on_triangles(P, best, self._K)
        return best, np.stack([1.0 - v - w, v, w], axis=1), np.sqrt(d2)

    def query(
        self, P: NDArray[np.float64]
    ) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
        """``(tri (k,), bary (k,3), dist (k,))`` of the closest surface point to each P."""
        K = self._K
        n = P.shape[0]
        best_d2 = np.full(n, np.inf)
        best_t = np.zeros(n, dtype=np.int64)

        def _test(rows: NDArray[np.int64], cand: NDArray[np.int64]) -> None:
            c = cand.shape[1]
            d2 = _closest_on_triangles(np.repeat(P[rows], c, axis=0), cand.reshape(-1), K)[3]
            d2 = d2.reshape(-1, c)
            order = np.lexsort((cand, d2), axis=1)[:, 0]
            pick_d2 = d2[np.arange(rows.size), order]
            pick_t = cand[np.arange(rows.size), order]
            old_d2, old_t = best_d2[rows], best_t[rows]
            better = (pick_d2 < old_d2) | ((pick_d2 == old_d2) & (pick_t < old_t))
            best_d2[rows[better]] = pick_d2[better]
            best_t[rows[better]] = pick_t[better]

        if n:
            state = []
            for members, _, tree in self._groups:
                k = min(8, members.size)
                dist, local = tree.query(P, k=k)
                _test(np.arange(n), members[local.reshape(n, k)])
                state.append((k, dist.reshape(n, k)[:, -1]))
            for (members, r_group, tree), (k, kth) in zip(self._groups, state, strict=True):
                rows = np.arange(n)
                while rows.size and k < members.size:
                    rows = rows[kth[rows] < np.sqrt(best_d2[rows]) + r_group]
                    if rows.size == 0:
                        break
                    k = min(2 * k, members.size)
                    dist, local = tree.query(P[rows], k=k)
                    _test(rows, members[local.reshape(rows.size, k)])
                    kth[rows] = dist.reshape(rows.size, k)[:, -1]
        v, w, _, d2 = _closest_on_triangles(P, best_t, K)
        return best_t, np.stack([1.0 - v - w, v, w], axis=1), np.sqrt(d2)
