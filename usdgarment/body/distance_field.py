"""Signed distance field around the mannequin, stored in an axis-aligned grid (Sec. 3, Sec. 6.2).

Sec. 3 of the paper accelerates "all the computations involving distances to the mannequin
surface" with "a precomputed distance field around the body, stored in a 3D grid aligned
with the axes"; Sec. 6.2 moves penetrating garment points out "along a direction defined by
the gradient of the distance field". :class:`DistanceField` is that grid.
"""

from __future__ import annotations

import logging
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usdgarment.body.field_build import build_field, flat_index
from usdgarment.body.triangle_search import TriangleSearch
from usdgarment.geometry.mesh import validate_mesh, validate_points

logger = logging.getLogger(__name__)

# Query points interpolated at once.
_CHUNK_POINTS = 1 << 16


class SurfacePoints(NamedTuple):
    """Closest points on the body surface (see :meth:`DistanceField.closest_surface_point`).

    Attributes
    ----------
    points : (k,3) float64, the closest surface points in cm.
    triangles : (k,) int64, the triangle holding each point.
    barycentric : (k,3) float64, the point's barycentric coordinates in that triangle.
    distance : (k,) float64, unsigned distance from the query point in cm.

    Example
    -------
    >>> import numpy as np
    >>> from usdgarment.body import capsule_body
    >>> body = capsule_body()
    >>> field = DistanceField.from_mesh(body.points, body.faces, voxel=4.0)
    >>> s = field.closest_surface_point(np.array([[0.0, 200, 0]]))
    >>> s.points.tolist(), s.distance.tolist()  # the top of the head
    ([[0.0, 170.0, 0.0]], [30.0])
    """

    points: NDArray[np.float64]
    triangles: NDArray[np.int64]
    barycentric: NDArray[np.float64]
    distance: NDArray[np.float64]


def _in_box(P: NDArray[np.float64], lo: NDArray[np.float64], hi: NDArray[np.float64]) -> bool:
    """Whether every point of P (k,3) lies in the box [lo, hi]. Reduced along the rows of
    P's transpose: numpy's min over axis 0 of a (k,3) array is 15 times slower."""
    T = np.ascontiguousarray(P.T)
    return bool(np.all(T.min(axis=1) >= lo) and np.all(T.max(axis=1) <= hi))


class DistanceField:
    """Signed distance to a triangle mesh sampled on a regular grid (Sec. 3, Sec. 6.2).

    Build it with :meth:`from_mesh`. Grid sample ``(i, j, k)`` sits at
    ``origin + voxel * (i, j, k)`` and holds the signed distance in cm (negative inside) from
    that point to the surface.

    Construction: :func:`usdgarment.body.field_build.build_field` (exact in a narrow
    band, propagated beyond it, signed robustly to holes and self-intersections).

    Sampling: :meth:`sample` interpolates the grid trilinearly, which adds up to about half a
    voxel where the distance has a kink (medial surfaces: between the legs, between arm and
    torso, inside thin parts); on the mannequin at 1 cm the sampled error at random points is
    p50 0.01, p95 0.1, max 0.5 cm. Outside the grid box the
    field is *extrapolated* (always positive there, the border is outside):
    ``d(P) = d(c) + D(P) - D(c)`` where ``c`` is P clamped to the box and ``D`` the distance
    to the closest of the triangles owning the 4 surface samples (vertices, centroids)
    nearest to the point (a k-d tree; over-estimates the exact distance by about
    ``r**2 / (2 D)`` for sample spacing r, under 0.05 cm beyond the margin of the mannequin):
    continuous at the box, about as accurate as the grid at ``c``. A field made without its
    mesh uses ``d(c) + |P - c|``.

    Example
    -------
    >>> import numpy as np
    >>> from usdgarment.body import capsule_body
    >>> body = capsule_body()
    >>> field = DistanceField.from_mesh(body.points, body.faces, voxel=2.0)
    >>> field.voxel, field.shape
    (2.0, (78, 96, 25))
    >>> P = np.array([[0.0, 100, 0], [0, 200, 0]])  # in the torso; 30 cm above the head
    >>> d = field.sample(P)
    >>> bool(d[0] < 0), round(float(d[1]), 1)
    (True, 30.0)
    >>> field.gradient(P[1:]).round(6).tolist()
    [[0.0, 1.0, 0.0]]
    >>> bool(field.sample(field.push_out(P[:1], clearance=1.0))[0] >= 1.0)
    True
    """

    def __init__(
        self,
        grid: ArrayLike,
        origin: ArrayLike,
        voxel: float,
        *,
        vertices: ArrayLike | None = None,
        faces: ArrayLike | None = None,
    ) -> None:
        """Wrap an existing grid; use :meth:`from_mesh` to compute one.

        Parameters
        ----------
        grid : (nx,ny,nz) signed distances in cm, every axis at least 2 samples.
        origin : (3,) position of sample (0, 0, 0) in cm.
        voxel : grid spacing in cm.
        vertices, faces : the mesh (n,3) and (m,3); used by :meth:`closest_surface_point`
            and to extrapolate outside the grid box.
        """
        grid = np.asarray(grid, dtype=np.float64)
        if grid.ndim != 3 or min(grid.shape) < 2:
            raise ValueError(f"grid must be 3D with at least 2 samples per axis, got {grid.shape}")
        origin = np.asarray(origin, dtype=np.float64).reshape(-1)
        if origin.shape != (3,) or not np.isfinite(origin).all():
            raise ValueError("origin must be a finite (3,) vector")
        if not (np.isfinite(voxel) and voxel > 0):
            raise ValueError(f"voxel must be a positive size in cm, got {voxel}")
        self._grid = grid
        self._origin = origin
        self._voxel = float(voxel)
        self._flat = grid.reshape(-1)
        self._strides = np.array([grid.shape[1] * grid.shape[2], grid.shape[2], 1])
        self._cells = np.array(grid.shape) - 1  # cells per axis (int64)
        self._last = self._cells.astype(np.float64)  # the highest sample index, as a float
        self._hi = origin + self._voxel * self._last  # the last sample (origin: the first)
        self._V = None if vertices is None else np.asarray(vertices, dtype=np.float64)
        self._F = None if faces is None else np.asarray(faces, dtype=np.int64)
        self._search: TriangleSearch | None = None

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_mesh(
        cls,
        V: ArrayLike,
        F: ArrayLike,
        voxel: float = 1.0,
        *,
        margin: float = 10.0,
        band: float = 1.5,
        seal: float = 1.5,
    ) -> DistanceField:
        """Signed distance field of the triangle mesh (V, F), sampled every ``voxel`` cm.

        Parameters
        ----------
        V : (n,3) float, vertex positions in cm.
        F : (m,3) int, triangles, consistently oriented (outward normals preferred; an inward
            mesh is detected and handled). Holes narrower than ``2 * seal`` are tolerated.
        voxel : grid spacing in cm.
        margin : space in cm kept around the mesh bounding box (raised to ``seal + 2 voxel``
            so the grid border lies outside).
        band : half width of the exactly computed narrow band, in voxels (>= 1).
        seal : radius in cm of the shell that closes holes for the sign (see the class doc).

        Returns
        -------
        DistanceField
        """
        V, F = validate_mesh(V, F)
        for name, value in (("voxel", voxel), ("margin", margin), ("band", band), ("seal", seal)):
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"{name} must be a finite non-negative number, got {value}")
        if voxel <= 0:
            raise ValueError(f"voxel must be positive, got {voxel}")
        grid, origin = build_field(V, F, voxel, margin=margin, band=band, seal=seal)
        return cls(grid, origin, voxel, vertices=V, faces=F)

    # ------------------------------------------------------------------ properties
    @property
    def grid(self) -> NDArray[np.float64]:
        """(nx,ny,nz) float64, the signed distances in cm at the grid samples."""
        return self._grid

    @property
    def origin(self) -> NDArray[np.float64]:
        """(3,) float64, position of sample (0, 0, 0) in cm."""
        return self._origin

    @property
    def voxel(self) -> float:
        """Grid spacing in cm."""
        return self._voxel

    @property
    def shape(self) -> tuple[int, int, int]:
        """Number of samples along x, y and z."""
        return tuple(int(s) for s in self._grid.shape)

    @property
    def bounds(self) -> NDArray[np.float64]:
        """(2,3) float64, the first and the last sample positions in cm."""
        return np.stack([self._origin, self._hi])

    # ------------------------------------------------------------------ queries
    def sample(self, P: ArrayLike) -> NDArray[np.float64]:
        """Signed distance in cm (negative inside) at the points P, by trilinear interpolation.

        Parameters
        ----------
        P : (k,3) float, query points in cm.

        Returns
        -------
        (k,) float64. Outside the grid box the value is extrapolated from the point ``c``
        clamped to the box (see the class docstring).
        """
        P = validate_points(P)
        return self._sample(P)

    def gradient(self, P: ArrayLike) -> NDArray[np.float64]:
        """Unit gradient of the signed distance at the points P (pointing away from the body).

        Inside the grid box: central differences of the interpolated field with a step of one
        voxel along each axis (shortened at the box faces so the stencil stays inside),
        normalised to unit length; a point where the differences vanish (an exact medial
        point) gets the zero vector. Outside the box: the direction away from the closest
        surface point (found as for the extrapolation in :meth:`sample`).

        Parameters
        ----------
        P : (k,3) float, query points in cm.

        Returns
        -------
        (k,3) float64.
        """
        P = validate_points(P)
        return self._gradient(P)

    def closest_surface_point(self, P: ArrayLike) -> SurfacePoints:
        """Closest point on the mesh to each point P.

        Exact, over all triangles (k-d trees over the triangle centroids with a distance
        certificate, built on first use); independent of the grid.

        Parameters
        ----------
        P : (k,3) float, query points in cm.

        Returns
        -------
        SurfacePoints (points, triangles, barycentric, distance).
        """
        P = validate_points(P)
        tri, bary, dist = self._searcher().query(P)
        Q = np.einsum("kc,kcj->kj", bary, self._V[self._F[tri]])
        return SurfacePoints(Q, tri, bary, dist)

    def _searcher(self) -> TriangleSearch:
        if self._V is None or self._F is None:
            raise ValueError("this DistanceField was built without its mesh (use from_mesh)")
        if self._search is None:
            self._search = TriangleSearch(self._V, self._F)
        return self._search

    def push_out(
        self, P: ArrayLike, clearance: float = 0.0, *, max_iter: int = 32
    ) -> NDArray[np.float64]:
        """Move the points closer than ``clearance`` to the body out along the gradient (Sec. 6.2).

        Points with ``sample(P) < clearance`` step by ``clearance - d`` (plus a hundredth of a
        voxel) along :meth:`gradient`, repeated until every point has
        ``sample(P) >= clearance``. Where the gradient vanishes the direction from the
        closest surface point is used instead. Other points are returned unchanged.

        Parameters
        ----------
        P : (k,3) float, points in cm.
        clearance : the smallest signed distance to the body allowed, in cm (0 removes only
            penetrations; the garment offset for a minimum gap).
        max_iter : iteration cap; points still short of the clearance after it are marched
            out in voxel steps.

        Returns
        -------
        (k,3) float64, the moved points, each with ``sample >= clearance``.
        """
        P = validate_points(P).copy()
        if not np.isfinite(clearance):
            raise ValueError(f"clearance must be finite, got {clearance}")
        eps = 0.01 * self._voxel
        d = self._sample(P)
        active = np.flatnonzero(d < clearance)
        d = d[active]
        for i in range(max_iter):
            if active.size == 0:
                return P
            X = P[active]
            if i > 0:
                d = self._sample(X)
            keep = d < clearance
            active, X, d = active[keep], X[keep], d[keep]
            if active.size == 0:
                return P
            P[active] = X + (clearance - d + eps)[:, None] * self._direction(X)
        # Fallback: march the stubborn points in whole voxels until they clear.
        for _ in range(int(np.ceil(np.ptp(self.bounds, axis=0).max() / self._voxel)) + 8):
            if active.size == 0:
                break
            X = P[active]
            keep = self._sample(X) < clearance
            active, X = active[keep], X[keep]
            P[active] = X + self._voxel * self._direction(X)
        if active.size:
            logger.warning("push_out: %d points did not reach the clearance", active.size)
        return P

    # ------------------------------------------------------------------ internals
    def _sample(self, P: NDArray[np.float64]) -> NDArray[np.float64]:
        if P.shape[0] > _CHUNK_POINTS:  # bounded temporaries, cache-friendly gathers
            return np.concatenate(
                [
                    self._sample(P[a : a + _CHUNK_POINTS])
                    for a in range(0, P.shape[0], _CHUNK_POINTS)
                ]
            )
        # Trilinear in the cell around P (clamped to the box), x first, then y, then z.
        u = np.minimum(np.maximum((P - self._origin) / self._voxel, 0.0), self._last)  # np.clip
        i0 = np.minimum(np.floor(u).astype(np.int64), self._cells - 1)
        t = u - i0
        s0, s1 = int(self._strides[0]), int(self._strides[1])
        base = flat_index(i0, self._strides)
        tx, ty, tz = t[:, 0], t[:, 1], t[:, 2]
        ux, uy = 1.0 - tx, 1.0 - ty
        # Corner (a, b, c) is v[4a + 2b + c].
        v = [
            self._flat[base + (a * s0 + b * s1 + c)]
            for a in (0, 1)
            for b in (0, 1)
            for c in (0, 1)
        ]
        z0 = (v[0] * ux + v[4] * tx) * uy + (v[2] * ux + v[6] * tx) * ty
        z1 = (v[1] * ux + v[5] * tx) * uy + (v[3] * ux + v[7] * tx) * ty
        d = z0 * (1.0 - tz) + z1 * tz
        lo, hi = self._origin, self._hi
        if _in_box(P, lo, hi):
            return d  # all in the box (the usual case): no per-point test
        out = np.flatnonzero(np.any((P < lo) | (P > hi), axis=1))
        if out.size == 0:
            return d
        C = np.clip(P, lo, hi)
        off = np.linalg.norm(P - C, axis=1)
        if self._V is None:
            d[out] += off[out]
            return d
        # Outside the box: d(c) + D(P) - D(c) with D the exact distance to the mesh;
        # continuous at the box and never above d(c) + |P - c|.
        _, _, dist = self._searcher().approx(np.concatenate([P[out], C[out]]))
        d[out] += dist[: out.size] - dist[out.size :]
        return d

    def _gradient(self, P: NDArray[np.float64]) -> NDArray[np.float64]:
        if P.shape[0] > _CHUNK_POINTS:
            return np.concatenate(
                [
                    self._gradient(P[a : a + _CHUNK_POINTS])
                    for a in range(0, P.shape[0], _CHUNK_POINTS)
                ]
            )
        h = self._voxel
        lo, hi = self._origin, self._hi
        g = np.zeros_like(P)
        if _in_box(P, lo, hi):
            inside = np.ones(len(P), bool)  # all in the box (the usual case)
            X = P
        else:
            inside = np.all((P >= lo) & (P <= hi), axis=1)
            X = P[inside]
        k = X.shape[0]
        if k:
            # Central differences, the stencil shortened at the box faces to stay inside.
            plus = np.minimum(X + h, hi)
            minus = np.maximum(X - h, lo)
            stencil = np.repeat(X[:, None, :], 6, axis=1)
            for axis in range(3):
                stencil[:, axis, axis] = plus[:, axis]
                stencil[:, axis + 3, axis] = minus[:, axis]
            values = self._sample(stencil.reshape(-1, 3)).reshape(k, 6)
            g[inside] = (values[:, :3] - values[:, 3:]) / (plus - minus)
        out = np.flatnonzero(~inside)
        if out.size:
            if self._V is None:
                g[out] = P[out] - np.clip(P[out], lo, hi)
            else:  # exact: away from the closest surface point
                tri, bary, _ = self._searcher().approx(P[out])
                g[out] = P[out] - np.einsum("kc,kcj->kj", bary, self._V[self._F[tri]])
        norm = np.linalg.norm(g, axis=1, keepdims=True)
        return np.divide(g, norm, out=np.zeros_like(g), where=norm > 1e-9)

    def _direction(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        """Outward direction for push_out: the gradient, else away from/towards the surface."""
        g = self._gradient(X)
        flat = np.linalg.norm(g, axis=1) == 0
        if flat.any() and self._V is not None:
            Xf = X[flat]
            s = self.closest_surface_point(Xf)
            away = Xf - s.points
            away *= np.where(self._sample(Xf) < 0, -1.0, 1.0)[:, None]
            n = np.linalg.norm(away, axis=1, keepdims=True)
            g[flat] = np.divide(away, n, out=np.zeros_like(away), where=n > 0)
        still = np.linalg.norm(g, axis=1) == 0
        g[still] = (0.0, 1.0, 0.0)  # a point exactly on a medial point of a degenerate case
        return g
