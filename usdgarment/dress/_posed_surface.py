"""Signed distance to the posed body near its surface, without a per-pose tree of triangles.

Per pose :class:`PosedSurface` builds only a k-d tree of the posed body *vertices*
(pykdtree); the signed distance of a query point
is then taken to the triangles around its ``k`` nearest vertices (their one-rings): the
exact closest point on those triangles (Ericson, *Real-Time Collision Detection*, 5.1.5;
the distance field's kernel) and the sign of the angle-weighted pseudonormal of the
closest feature (face, edge or vertex; Baerentzen and Aanaes 2005), which is exact on a
closed manifold mesh when the closest triangle is among them. Where the posed body
intersects itself (a calf inside the thigh in a squat) the closest sheet may be one
inside another part: the sign is then *inside* when any of the ``k`` one-rings says so,
and the disagreement is counted (:attr:`PosedSurface.conflicts`) so that the caller can
fall back to a global winding number. The set-up is topology only (vertex one-rings,
the face across each edge), built once from the rest mesh.
"""

from __future__ import annotations

import os

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray
from pykdtree.kdtree import KDTree
from scipy.spatial import cKDTree

from usdgarment.geometry.triangles import EDGE_AB as _EDGE_AB
from usdgarment.geometry.triangles import EDGE_BC as _EDGE_BC
from usdgarment.geometry.triangles import EDGE_CA as _EDGE_CA
from usdgarment.geometry.triangles import VERT_A as _VERT_A
from usdgarment.geometry.triangles import VERT_C as _VERT_C
from usdgarment.geometry.triangles import closest_on_triangles as _closest_on_triangles
from usdgarment.geometry.triangles import triangle_constants as _triangle_constants

# pykdtree's queries run on GNU OpenMP threads, whose pool does not survive a fork (a
# child's first query would hang): a process forked from one that has posed a garment uses
# scipy's k-d tree instead (the same nearest vertices, slower).
_FORKED = False


def _forked() -> None:
    global _FORKED
    _FORKED = True


if hasattr(os, "register_at_fork"):  # not on Windows, which has no fork
    os.register_at_fork(after_in_child=_forked)

# The edge a closest-point feature code names, as the corner it starts from (-1: no edge).
_EDGE_SLOT = np.full(7, -1, np.int64)
_EDGE_SLOT[[_EDGE_AB, _EDGE_BC, _EDGE_CA]] = [0, 1, 2]

# A point is a conflict (self-intersection seen) when one one-ring puts it more than this
# inside and another more than this outside; on the surface itself both are ~0 (noise).
_CONFLICT_CM = 0.05


class PosedSurface:
    """Topology of a closed triangle mesh, posed per call of :meth:`set_points`."""

    def __init__(self, faces: NDArray[np.int64], n_points: int):
        F = np.asarray(faces, dtype=np.int64)
        self.faces = F
        self._corners = np.ascontiguousarray(F.T)
        m = len(F)
        # Vertex one-rings, padded with the ring's first face.
        vtx = F.ravel()
        order = np.argsort(vtx, kind="stable")
        counts = np.bincount(vtx, minlength=n_points)
        deg = int(counts.max())
        start = np.concatenate([[0], np.cumsum(counts)[:-1]])
        slot = np.arange(len(vtx)) - np.repeat(start, counts)
        ring = np.zeros((n_points, deg), np.int64)
        used = np.flatnonzero(counts > 0)
        ring[used] = (order // 3)[start[used]][:, None]
        ring[vtx[order], slot] = order // 3
        self.ring = ring
        # Only vertices of some triangle are searched (a stray point has no one-ring).
        self._used = used
        self.n_points = int(n_points)
        # The face across each edge (a, b) = (F[f, c], F[f, c + 1]).
        a = F.ravel()
        b = F[:, [1, 2, 0]].ravel()
        key = np.minimum(a, b) * n_points + np.maximum(a, b)
        srt = np.argsort(key, kind="stable")
        ks = key[srt]
        across = np.arange(3 * m)  # a border edge is its own neighbour
        pair = np.flatnonzero(ks[1:] == ks[:-1])
        across[srt[pair]] = srt[pair + 1]
        across[srt[pair + 1]] = srt[pair]
        self.across = (across // 3).reshape(m, 3)
        self._incidence = sp.csr_matrix(
            (np.ones(3 * m), (F.ravel(), np.repeat(np.arange(m), 3))), shape=(n_points, m)
        )
        self.points = None
        self.conflicts = 0
        self.tree = None
        self._tree_points = None
        self.normals = None

    def __getstate__(self) -> dict:
        # A pykdtree tree does not pickle: it is made again from its points on first use.
        return {**self.__dict__, "tree": None}

    def set_points(self, points: NDArray[np.float64]) -> None:
        """Pose the mesh: :meth:`set_geometry` and :meth:`set_tree`."""
        self.set_geometry(points)
        self.set_tree(points)

    def set_geometry(self, points: NDArray[np.float64]) -> None:
        """The posed points (cm), unit face normals and (area-weighted) unit vertex normals.
        The triangles' closest-point constants are made in :meth:`signed_distance`, for
        the few triangles it searches."""
        B = np.ascontiguousarray(points, dtype=np.float64)
        # np.take: row gathers several times as fast as fancy indexing, the same values.
        A = np.take(B, self._corners[0], axis=0)
        u = np.take(B, self._corners[1], axis=0)
        u -= A
        v = np.take(B, self._corners[2], axis=0)
        v -= A
        n = np.cross(u, v)
        self.normals = n / np.maximum(np.sqrt(np.einsum("ij,ij->i", n, n)), 1e-300)[:, None]
        vn = self._incidence @ n
        norm = np.maximum(np.sqrt(np.einsum("ij,ij->i", vn, vn)), 1e-300)
        self.vertex_normals = vn / norm[:, None]
        self.points = B

    def set_tree(self, points: NDArray[np.float64]) -> None:
        """The k-d tree of the posed points (built without holding the GIL)."""
        self._tree_points = points
        P = np.ascontiguousarray(np.asarray(points, dtype=np.float64)[self._used])
        # Unbalanced, uncompacted cKDTree: half the build time, queries as fast here.
        self.tree = cKDTree(P, balanced_tree=False, compact_nodes=False) if _FORKED else KDTree(P)

    def nearest(
        self, P: NDArray[np.float64], k: int = 1, reach: float = np.inf
    ) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
        """(n,k) distances (cm) to and indices of the k nearest posed vertices within
        ``reach`` (inf and ``n_points`` beyond it)."""
        P = np.ascontiguousarray(np.asarray(P, dtype=np.float64).reshape(-1, 3))
        # None after unpickling; a pykdtree tree built before a fork would hang here.
        if self.tree is None or (_FORKED and isinstance(self.tree, KDTree)):
            if self._tree_points is None:
                raise ValueError("nearest: no posed points yet (set_tree or set_points first)")
            self.set_tree(self._tree_points)
        if isinstance(self.tree, KDTree):
            bound = float(reach) if np.isfinite(reach) else None
            dist, j = self.tree.query(P, k=k, distance_upper_bound=bound)
        else:
            dist, j = self.tree.query(P, k=k, distance_upper_bound=reach)
        dist = np.reshape(dist, (-1, k))
        j = np.reshape(j, (-1, k)).astype(np.int64)
        found = j < len(self._used)  # pykdtree: no neighbour is an index >= the tree size
        j = np.where(found, self._used[np.minimum(j, len(self._used) - 1)], self.n_points)
        return np.where(found, dist, np.inf), j

    def _pseudonormal(self, f, feature):
        """Angle-weighted pseudonormal of the closest ``feature`` (distance_field codes)
        of faces ``f``."""
        N = self.normals
        out = np.take(N, f, axis=0)
        # Edge: the two faces' normals.
        e = np.flatnonzero(feature >= _EDGE_AB)
        if len(e):
            slot = _EDGE_SLOT[feature[e]]
            out[e] += np.take(N, self.across[f[e], slot], axis=0)
        # Vertex: all faces of its ring, weighted by their angle at it.
        v = np.flatnonzero((feature >= _VERT_A) & (feature <= _VERT_C))
        if len(v):
            vid = self.faces[f[v], feature[v] - _VERT_A]
            rf = self.ring[vid]  # (k, deg) with repeats of the first face as padding
            first = np.concatenate([np.ones((len(v), 1), bool), rf[:, 1:] != rf[:, :1]], 1)
            B, Ff = self.points, self.faces[rf]
            at = np.argmax(Ff == vid[:, None, None], axis=2)
            p0 = np.take(B, vid, axis=0)[:, None]
            p1 = np.take(B, np.take_along_axis(Ff, ((at + 1) % 3)[..., None], 2)[..., 0], axis=0)
            p2 = np.take(B, np.take_along_axis(Ff, ((at + 2) % 3)[..., None], 2)[..., 0], axis=0)
            e1, e2 = p1 - p0, p2 - p0
            ang = np.arctan2(
                np.linalg.norm(np.cross(e1, e2), axis=2), np.einsum("...k,...k->...", e1, e2)
            )
            out[v] = np.einsum("kd,kdc->kc", ang * first, np.take(N, rf, axis=0))
        return out

    def signed_distance(
        self,
        P: NDArray[np.float64],
        *,
        k: int = 2,
        reach: float = np.inf,
        nearest: NDArray[np.int64] | None = None,
        values: NDArray[np.float64] | None = None,
    ) -> tuple[NDArray[np.float64], ...]:
        """Signed distance (cm, negative inside), closest points and unit outward normals.

        Only the one-rings of the ``k`` nearest posed vertices are searched; points with
        no vertex within ``reach`` cm get ``inf`` (and NaN closest points and normals).
        ``nearest``: those (n, k) vertex indices when known (``len(points)`` = none).
        ``values``: an (n_points,) or (n_points, c) quantity per mesh vertex; when given, a
        fourth array ((n,) or (n, c)) holds it interpolated (barycentric) at each closest
        point (NaN where none): continuous on the surface, unlike the closest vertex's.
        Sets :attr:`conflicts`: how many points one one-ring puts clearly (0.5 mm) inside
        and another clearly outside, the sign that the posed mesh intersects itself there.
        """
        self.conflicts = 0
        P = np.asarray(P, dtype=np.float64).reshape(-1, 3)
        n = len(P)
        d = np.full(n, np.inf)
        Cl = np.full((n, 3), np.nan)
        Nr = np.full((n, 3), np.nan)
        if values is not None:
            values = np.asarray(values, np.float64)
        Vl = None if values is None else np.full((n, *values.shape[1:]), np.nan)
        out = (d, Cl, Nr) if values is None else (d, Cl, Nr, Vl)
        if n == 0:
            return out
        if nearest is None:
            _, j = self.nearest(P, k, reach)
        else:
            j = nearest
        j = np.asarray(j).reshape(n, k)
        nv = len(self.points)
        near = np.flatnonzero(j[:, 0] < nv)
        if len(near) == 0:
            return out
        j = j[near]
        valid = j < nv
        j = np.where(valid, j, j[:, :1])
        m, deg = len(near), self.ring.shape[1]
        f = np.take(self.ring, j, axis=0).reshape(m, k * deg)
        # The constants of the searched triangles only (a few thousand of the body's).
        searched, at = np.unique(f, return_inverse=True)
        at = at.reshape(m, k * deg)
        K = _triangle_constants(self.points, np.take(self.faces, searched, axis=0))
        Q = np.take(P, near, axis=0)
        v, w, feature, dist2 = _closest_on_triangles(np.repeat(Q, k * deg, axis=0), at.ravel(), K)
        v, w, feature, dist2 = (x.reshape(m, k * deg) for x in (v, w, feature, dist2))
        # Per one-ring: its closest triangle and the sign of the pseudonormal there.
        best = np.argmin(dist2.reshape(m, k, deg), axis=2) + np.arange(k) * deg  # (m, k)
        rows = np.arange(m)[:, None]
        fb, vb, wb = f[rows, best], v[rows, best], w[rows, best]
        Kb = np.take(K, at[rows, best], axis=0)
        X = Kb[..., 0:3] + vb[..., None] * Kb[..., 3:6] + wb[..., None] * Kb[..., 6:9]
        pn = self._pseudonormal(fb.ravel(), feature[rows, best].ravel()).reshape(m, k, 3)
        side = np.einsum("nkc,nkc->nk", Q[:, None] - X, pn)
        dk = np.sqrt(dist2[rows, best])
        inside = np.any((side < 0) & valid, axis=1)
        clear = _CONFLICT_CM
        conflict = np.any((side < -clear) & valid, axis=1) & np.any((side > clear) & valid, 1)
        self.conflicts = int(np.count_nonzero(conflict))
        # The closest of all; inside where any ring says so (self-intersections).
        kb = np.argmin(np.where(valid, dk, np.inf), axis=1)
        r = np.arange(m)
        d[near] = np.where(inside, -1.0, 1.0) * dk[r, kb]
        Cl[near] = X[r, kb]
        nrm = pn[r, kb]
        Nr[near] = nrm / np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-300)
        if values is not None:
            vv, ww = vb[r, kb], wb[r, kb]
            corners = np.take(self.faces, fb[r, kb], axis=0)
            val = np.take(values, corners, axis=0)  # (m, 3, ...)
            bary = np.stack([1.0 - vv - ww, vv, ww], axis=1)
            Vl[near] = np.einsum("mc,mc...->m...", bary, val)
        return out
