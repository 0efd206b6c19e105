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
from scipy import ndimage
from scipy.spatial import cKDTree

from usdgarment.geometry.triangles import EDGE_AB as _EDGE_AB
from usdgarment.geometry.triangles import VERT_A as _VERT_A
from usdgarment.geometry.triangles import VERT_C as _VERT_C
from usdgarment.geometry.triangles import closest_on_triangles as _closest_on_triangles
from usdgarment.geometry.triangles import closest_points as _closest_points
from usdgarment.geometry.triangles import triangle_constants as _triangle_constants
from usdgarment.geometry.triangles import validate_mesh as _validate_mesh
from usdgarment.geometry.triangles import validate_points as _validate_points

logger = logging.getLogger(__name__)

# Point-triangle pairs evaluated at once while rasterising the narrow band (memory bound).
_CHUNK_PAIRS = 1 << 20
# Samples up to this far (cm) beyond the exact band get neighbour sweeps (step 2a), and how
# many; farther out only the coarse lattice does (step 2b), and a sample between lattice
# samples is interpolated when the lattice's second differences around it stay under
# _SMOOTH voxels (step 2c).
_FINE = 10.0
_SWEEPS = 3
_SMOOTH = 0.4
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
    """

    points: NDArray[np.float64]
    triangles: NDArray[np.int64]
    barycentric: NDArray[np.float64]
    distance: NDArray[np.float64]


def _flat_index(ijk: NDArray[np.int64], strides: NDArray[np.int64]) -> NDArray[np.int64]:
    """Flat grid index of (k,3) integer sample coordinates (an integer matmul is slow)."""
    return ijk[:, 0] * int(strides[0]) + ijk[:, 1] * int(strides[1]) + ijk[:, 2] * int(strides[2])


def _in_box(P: NDArray[np.float64], lo: NDArray[np.float64], hi: NDArray[np.float64]) -> bool:
    """Whether every point of P (k,3) lies in the box [lo, hi]. Reduced along the rows of
    P's transpose: numpy's min over axis 0 of a (k,3) array is 15 times slower."""
    T = np.ascontiguousarray(P.T)
    return bool(np.all(T.min(axis=1) >= lo) and np.all(T.max(axis=1) <= hi))


def _pseudonormals(
    V: NDArray[np.float64], F: NDArray[np.int64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Angle-weighted pseudonormals (Baerentzen & Aanaes 2005) of faces, edges and vertices.

    Returns ``(face (m,3), edge (m,3,3), vertex (n,3))``; ``edge[t, e]`` is the pseudonormal of
    edge e of triangle t (AB, BC, CA), the sum of the unit normals of the faces sharing it.
    """
    A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    n = np.cross(B - A, C - A)
    length = np.linalg.norm(n, axis=1, keepdims=True)
    face = np.divide(n, length, out=np.zeros_like(n), where=length > 0)

    edges = np.stack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]], axis=1).reshape(-1, 2)
    _, edge_id = np.unique(np.sort(edges, axis=1), axis=0, return_inverse=True)
    edge_id = edge_id.reshape(-1)
    edge_sum = np.zeros((edge_id.max() + 1, 3))
    np.add.at(edge_sum, edge_id, np.repeat(face, 3, axis=0))
    edge = edge_sum[edge_id].reshape(-1, 3, 3)

    vertex = np.zeros((V.shape[0], 3))
    corners = [(A, B, C), (B, C, A), (C, A, B)]
    for i, (p, q, r) in enumerate(corners):
        u = q - p
        w = r - p
        cos = np.einsum("ij,ij->i", u, w) / np.maximum(
            np.linalg.norm(u, axis=1) * np.linalg.norm(w, axis=1), 1e-300
        )
        angle = np.arccos(np.clip(cos, -1.0, 1.0))
        np.add.at(vertex, F[:, i], face * angle[:, None])
    return face, edge, vertex


class _TriangleSearch:
    """Exact closest triangle of a mesh for arbitrary points (k-d trees over centroids).

    The triangles are split by size (the distance R from centroid to farthest corner) into
    a few groups, each with a k-d tree over its centroids. Per group the ``k`` nearest
    centroids are tested exactly, ``k`` doubling until the k-th centroid is farther than
    ``u + R_group`` (``u`` the best distance found over all groups): no untested triangle of
    the group can then be closer. Ties go to the lowest triangle index.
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


class DistanceField:
    """Signed distance to a triangle mesh sampled on a regular grid (Sec. 3, Sec. 6.2).

    Build it with :meth:`from_mesh`. Grid sample ``(i, j, k)`` sits at
    ``origin + voxel * (i, j, k)`` and holds the signed distance in cm (negative inside) from
    that point to the surface.

    Construction (vectorised; see ``benchmarks/bench_body.py`` for the time on the
    27k-triangle mannequin at 1 cm with the default 10 cm margin, a 121 x 188 x 64 grid).
    Every sample's distance is computed once, as the distance to one triangle:

    1. *Narrow band, exact.* Every triangle visits the grid samples in its bounding box
       dilated by ``band`` voxels that lie within ``band`` voxels of its plane and of its
       bounding sphere (two cheap lower bounds of the distance: a third of the pairs go)
       and computes exact point-triangle distances (Ericson's closest-point walk), keeping
       the minimum and the triangle per sample. Samples up to ``band`` voxels (1.5 by
       default) from the surface are then exact.
    2. *Propagation.* ``scipy.ndimage.distance_transform_edt`` with ``return_indices`` gives
       every other sample the triangle of its nearest band sample (its *seed*; an upper
       bound of the distance). The nearest band sample is not always the one whose
       triangle is nearest (up to 0.9 cm too far on the mannequin), so

       a) samples up to 10 cm beyond the band run three sweeps in which each adopts a face
          neighbour's triangle where that one is closer (only differing triangles are
          tested, which keeps it cheap);
       b) farther out only the *coarse lattice* (every other sample along each axis, a
          2-voxel grid) does, among its lattice neighbours;
       c) a sample between lattice samples is interpolated trilinearly from its lattice
          cell where the lattice's largest second difference along an axis, over the
          cell's corners, is at most 0.4 voxel (trilinear interpolation errs by about an
          eighth of it where the field is smooth, half of it across a kink: the distance
          to a surface is 1-Lipschitz and its level sets flatten with distance, about
          ``h**2 / (8 d)`` at distance d for a cell of size h);
       d) the others (kinks, the lattice's last plane) take the closer of their seed's
          and their lattice cell's lowest and highest corners' triangles.

       The garments' sketch samples the field up to 10 cm from the body and more, and
       its developability figures (Table 1) react to small changes there: hence a)
       reaches as far, and the band is 1.5 voxels wide.
       Measured against libigl's exact distances at every grid sample of the mannequin:
       p95 0.049, max 0.36 cm (with every sample beyond 10 cm on its seed instead of b-d:
       p95 0.111, max 0.745 cm); exact in the band.
    3. *Sign*, robust to holes (a body mesh may be open at the eyes, mouth or neck) and to
       self-intersections (posed limbs, triangle soups):
       a) each band sample gets the sign of ``(x - q) . n`` where ``q`` is its closest
          surface point and ``n`` the angle-weighted pseudonormal of the closest feature
          (face, edge or vertex; Baerentzen & Aanaes 2005) -- exact for a closed,
          consistently oriented mesh, also in thin parts (fingers, ears) narrower than a
          voxel, and right for most samples near a hole (behind a hole the closest rim
          point still faces away); every other sample takes the sign of the band sample
          its triangle came from in step 2 (its nearest band sample: the segment to it
          stays on one side of the surface), the same sign on the mannequin at a twentieth
          of the work;
       b) samples farther than ``seal`` cm from every triangle form 6-connected regions
          (``scipy.ndimage.label``); the surface dilated by ``seal`` closes holes narrower
          than ``2 * seal``. A region that does not reach the grid border is enclosed: all
          its samples take the majority sign of step a) over the region. This repairs the
          interior of self-intersecting meshes, where samples near a buried surface see it
          from "outside" (two overlapping spheres: 219 of 539 deep interior test points
          wrong without it, none with it). Regions that reach the border keep the per-sample
          sign, since a hole wider than the seal joins the body's inside to them. If those
          regions vote mostly "inside", the mesh is oriented inward and every sign is
          flipped (logged).
       On the mannequin, cutting 3 cm holes at the eyes and mouth or a 12 cm hole at the
       crown changes only samples within the hole's radius of it.
       Generalised winding numbers (Jacobson et al. 2013) would also be robust but cost
       O(samples x triangles) without a hierarchical evaluation, which numpy/scipy do not
       provide; a flood fill alone cannot sign thin parts or the samples near the surface.

    Why not a library for the exact distances: ``trimesh.proximity.closest_point`` (an
    r-tree and a Python loop per point) managed about 540 points/s on the mannequin grid's
    points, some 45 minutes for its 1.46 M samples; libigl's AABB tree
    (``igl.point_mesh_squared_distance``) took 18 s for them and 0.5 s for the 23k samples
    of a 4 cm lattice alone (queries far from the surface are its slow ones), more than
    this whole construction on the same loaded machine.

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
        self._search: _TriangleSearch | None = None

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
        V, F = _validate_mesh(V, F)
        for name, value in (("voxel", voxel), ("margin", margin), ("band", band), ("seal", seal)):
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"{name} must be a finite non-negative number, got {value}")
        if voxel <= 0:
            raise ValueError(f"voxel must be positive, got {voxel}")
        band = max(float(band), 1.0)
        seal = max(float(seal), float(voxel))
        margin = max(float(margin), seal + 2.0 * voxel)

        lo = V.min(axis=0) - margin
        shape = np.ceil((V.max(axis=0) + margin - lo) / voxel).astype(np.int64) + 1
        origin = lo
        n_samples = int(np.prod(shape))
        logger.debug("distance field grid %s (%d samples) at %.3g cm", shape, n_samples, voxel)

        best_d, best_t = _rasterise_band(V, F, origin, voxel, shape, band)

        # Propagate the nearest triangle out of the exact band (step 2).
        # Widened by the rounding of the distances: a sample exactly ``band`` voxels away
        # (grid-aligned faces) must not take its sign from a sample on the surface.
        exact = best_d <= band * voxel * (1.0 + 1e-9)
        gap, nearest = ndimage.distance_transform_edt(
            ~exact.reshape(shape), return_distances=True, return_indices=True
        )
        nearest_flat = np.ravel_multi_index(tuple(nearest.reshape(3, -1)), tuple(shape))
        tri = best_t[nearest_flat]
        seed = nearest_flat  # the band sample each sample took its triangle from
        del nearest
        gap = gap.reshape(-1) * voxel  # cm from the band
        K = _triangle_constants(V, F)
        dist = np.full(n_samples, np.nan)
        # Step 2a: every sample up to _FINE cm from the band, refined among its neighbours.
        fine = max(_FINE, 2.0 * voxel)
        rows = np.flatnonzero((gap > 0) & (gap <= fine))
        dist[rows] = _refine(K, origin, voxel, shape, tri, rows, _SWEEPS)
        # Step 2b: farther out, only every other sample along each axis (the coarse lattice),
        # refined among its lattice neighbours; step 2c: the samples between them
        # interpolated where the field is smooth enough.
        on_lattice = np.zeros(tuple(shape), dtype=bool)
        on_lattice[::2, ::2, ::2] = True
        on_lattice = on_lattice.reshape(-1)
        rows = np.flatnonzero(on_lattice & (gap > fine))
        dist[rows] = _refine(K, origin, voxel, shape, tri, rows, _SWEEPS, step=2)
        interpolated = _interpolate_lattice(dist, tuple(shape), _SMOOTH * voxel)
        todo = ~on_lattice & (gap > fine)
        take = todo & ~np.isnan(interpolated)
        dist[take] = interpolated[take]
        # Step 2d: the rest (kinks, curved parts, the lattice's last planes) from the lattice.
        rows = np.flatnonzero(todo & ~take)
        logger.debug(
            "distance field: %d band, %d interpolated, %d from lattice corners",
            int(exact.sum()),
            int(take.sum()),
            rows.size,
        )
        del gap, todo, take, interpolated, on_lattice
        dist[rows] = _adopt_lattice(K, origin, voxel, shape, tri, rows)

        # Step 3a on the band (and its distances from the closest points: exactly 0 on the
        # surface); every other sample is on its seed's side (the segment to its nearest
        # band sample does not cross the surface).
        band_rows = np.flatnonzero(exact)
        outside = np.empty(n_samples, dtype=bool)
        dist[band_rows], outside[band_rows] = _band_side(
            V, F, origin, voxel, shape, band_rows, tri[band_rows]
        )
        outside = outside[seed]
        outside = _repair_sign(outside, dist > seal, tuple(shape))
        grid = np.where(outside, dist, -dist).reshape(shape)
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
        P = _validate_points(P)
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
        P = _validate_points(P)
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
        P = _validate_points(P)
        tri, bary, dist = self._searcher().query(P)
        Q = np.einsum("kc,kcj->kj", bary, self._V[self._F[tri]])
        return SurfacePoints(Q, tri, bary, dist)

    def _searcher(self) -> _TriangleSearch:
        if self._V is None or self._F is None:
            raise ValueError("this DistanceField was built without its mesh (use from_mesh)")
        if self._search is None:
            self._search = _TriangleSearch(self._V, self._F)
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
        P = _validate_points(P).copy()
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
        base = _flat_index(i0, self._strides)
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


def _rasterise_band(
    V: NDArray[np.float64],
    F: NDArray[np.int64],
    origin: NDArray[np.float64],
    voxel: float,
    shape: NDArray[np.int64],
    band: float,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Exact distance and closest triangle over each triangle's dilated box (step 1).

    Returns ``(best_d (N,), best_t (N,))`` over the flattened grid; samples no box reaches
    keep ``inf`` and triangle 0.
    """
    T = V[F]  # (m,3,3)
    K = _triangle_constants(V, F)
    lo = np.ceil((T.min(axis=1) - origin) / voxel - band).astype(np.int64)
    hi = np.floor((T.max(axis=1) - origin) / voxel + band).astype(np.int64)
    lo = np.clip(lo, 0, shape - 1)
    hi = np.clip(hi, 0, shape - 1)
    dims = hi - lo + 1
    counts = dims.prod(axis=1)
    strides = np.array([shape[1] * shape[2], shape[2], 1])

    n_samples = int(np.prod(shape))
    best_d = np.full(n_samples, np.inf)
    best_t = np.zeros(n_samples, dtype=np.int64)
    reach = band * voxel
    normal = np.cross(K[:, 3:6], K[:, 6:9])
    length = np.linalg.norm(normal, axis=1, keepdims=True)
    unit = np.divide(normal, length, out=np.zeros_like(normal), where=length > 0)
    centre = T.mean(axis=1)
    # Slightly widened so that rounding never drops a pair at the band's edge.
    sphere = np.linalg.norm(T - centre[:, None, :], axis=2).max(axis=1) + reach + 1e-9 * voxel
    reach = reach + 1e-9 * voxel

    ends = np.cumsum(counts)
    # Chunk boundaries so that each chunk holds about _CHUNK_PAIRS pairs.
    cuts = np.searchsorted(ends, np.arange(_CHUNK_PAIRS, ends[-1], _CHUNK_PAIRS))
    starts_chunk = np.unique(np.concatenate([[0], cuts + 1, [F.shape[0]]]))
    for a, b in zip(starts_chunk[:-1], starts_chunk[1:], strict=True):
        c = counts[a:b]
        tri = np.repeat(np.arange(a, b), c)
        first = np.repeat(np.cumsum(c) - c, c)
        local = np.arange(tri.size) - first
        d = np.take(dims, tri, axis=0)
        iz = local % d[:, 2]
        rest = local // d[:, 2]
        iy = rest % d[:, 1]
        ix = rest // d[:, 1]
        ijk = np.take(lo, tri, axis=0) + np.stack([ix, iy, iz], axis=1)
        X = origin + voxel * ijk
        # Only pairs that can be within the band: no farther than ``reach`` from the
        # triangle's plane nor from its bounding sphere (both lower bounds of the distance).
        h = np.einsum("ij,ij->i", X - np.take(K[:, 0:3], tri, axis=0), np.take(unit, tri, axis=0))
        C = X - np.take(centre, tri, axis=0)
        keep = np.flatnonzero(
            (np.abs(h) <= reach) & (np.einsum("ij,ij->i", C, C) <= np.take(sphere, tri) ** 2)
        )
        tri, ijk, X = tri[keep], ijk[keep], X[keep]
        dist = np.sqrt(_closest_on_triangles(X, tri, K)[3])
        lin = _flat_index(ijk, strides)
        np.minimum.at(best_d, lin, dist)
        win = dist == best_d[lin]
        best_t[lin[win]] = tri[win]
    return best_d, best_t


def _refine(
    K: NDArray[np.float64],
    origin: NDArray[np.float64],
    voxel: float,
    shape: NDArray[np.int64],
    tri: NDArray[np.int64],
    rows: NDArray[np.int64],
    sweeps: int,
    step: int = 1,
) -> NDArray[np.float64]:
    """Let the samples ``rows`` adopt a 6-neighbour's triangle where it is closer (in place);
    returns the distances (k,) of the rows to their final triangles (:func:`_distances`).

    Removes most of the seed bias of the distance-transform propagation (step 2) near the
    band: each sweep tests the triangles of the six face neighbours, in place, so a better
    triangle travels several samples per sweep along the sweep direction.
    """
    if rows.size == 0:
        return np.zeros(0)
    strides = np.array([shape[1] * shape[2], shape[2], 1])
    ijk = np.stack(np.unravel_index(rows, tuple(shape)), axis=1)
    X = origin + voxel * ijk
    v, w, _, best = _closest_on_triangles(X, tri[rows], K)
    neighbours = []
    for axis in range(3):
        for sign in (-1, 1):
            nb = ijk.copy()
            nb[:, axis] = np.clip(nb[:, axis] + sign * step, 0, shape[axis] - 1)
            neighbours.append(_flat_index(nb, strides))
    # A pair (own triangle, neighbour's triangle) that lost once loses again: test it only
    # when either side has changed since (the same result, without most of the tests).
    tested = np.full((len(neighbours), 2, rows.size), -1, np.int64)
    for _ in range(sweeps):
        for d, nb in enumerate(neighbours):
            cand = tri[nb]
            own = tri[rows]
            test = np.flatnonzero((cand != own) & ((cand != tested[d, 1]) | (own != tested[d, 0])))
            tested[d, 0], tested[d, 1] = own, cand
            tv, tw, _, d2 = _closest_on_triangles(X[test], cand[test], K)
            better = d2 < best[test]
            test = test[better]
            best[test] = d2[better]
            v[test], w[test] = tv[better], tw[better]
            tri[rows[test]] = cand[test]
    return _distances(K, X, tri[rows], v, w)


def _adopt_lattice(
    K: NDArray[np.float64],
    origin: NDArray[np.float64],
    voxel: float,
    shape: NDArray[np.int64],
    tri: NDArray[np.int64],
    rows: NDArray[np.int64],
) -> NDArray[np.float64]:
    """Let the samples ``rows`` adopt the triangle of the coarse lattice sample at the lower
    or the upper corner of their lattice cell where it is closer (in place); returns their
    distances (k,) to their final triangles. The lattice samples were refined (step 2c),
    their triangles are better than the seeds of the distance-transform propagation."""
    if rows.size == 0:
        return np.zeros(0)
    strides = np.array([shape[1] * shape[2], shape[2], 1])
    ijk = np.stack(np.unravel_index(rows, tuple(shape)), axis=1)
    X = origin + voxel * ijk
    v, w, _, best = _closest_on_triangles(X, tri[rows], K)
    own = tri[rows]
    last = (np.asarray(shape) - 1) // 2 * 2  # the last lattice index along each axis
    for corner in (ijk // 2 * 2, np.minimum((ijk + 1) // 2 * 2, last)):
        cand = tri[_flat_index(corner, strides)]
        test = np.flatnonzero(cand != own)
        tv, tw, _, d2 = _closest_on_triangles(X[test], cand[test], K)
        better = d2 < best[test]
        test = test[better]
        best[test] = d2[better]
        v[test], w[test] = tv[better], tw[better]
        own[test] = cand[test]
    tri[rows] = own
    return _distances(K, X, own, v, w)


def _interpolate_lattice(
    dist: NDArray[np.float64], shape: tuple[int, int, int], smooth: float
) -> NDArray[np.float64]:
    """Trilinear interpolation (N,) of the coarse lattice (every other sample along each
    axis) of ``dist`` (N,) at every sample, NaN where it is not trusted (step 2d).

    A value is kept where all the lattice samples it interpolates are known (not NaN) and
    their largest second difference along an axis (over the lattice, a curvature or kink
    estimate: trilinear interpolation errs by about an eighth of it on a smooth part and
    half of it across a kink) is at most ``smooth`` cm.
    """
    coarse = dist.reshape(shape)[::2, ::2, ::2]
    second = np.zeros_like(coarse)
    for axis in range(3):
        lo = [slice(None)] * 3
        mid = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[axis], mid[axis], hi[axis] = slice(0, -2), slice(1, -1), slice(2, None)
        d2 = np.abs(coarse[tuple(lo)] + coarse[tuple(hi)] - 2.0 * coarse[tuple(mid)])
        inner = second[tuple(mid)]
        np.maximum(inner, d2, out=inner)  # NaN where a neighbour is unknown
        # At the lattice's border, the second difference of the next node inwards.
        for end, inward in ((0, 0), (-1, -1)):
            edge = [slice(None)] * 3
            edge[axis] = end
            near = [slice(None)] * 3
            near[axis] = inward
            border = second[tuple(edge)]
            np.maximum(border, d2[tuple(near)], out=border)
    value = np.where(second <= smooth, coarse, np.nan)
    for axis in range(3):
        n = value.shape[axis]
        up = list(value.shape)
        up[axis] = 2 * n - 1
        out = np.empty(up)
        even = [slice(None)] * 3
        odd = [slice(None)] * 3
        a = [slice(None)] * 3
        b = [slice(None)] * 3
        even[axis], odd[axis] = slice(0, None, 2), slice(1, None, 2)
        a[axis], b[axis] = slice(0, -1), slice(1, None)
        out[tuple(even)] = value
        out[tuple(odd)] = 0.5 * (value[tuple(a)] + value[tuple(b)])
        value = out
    full = np.full(shape, np.nan)
    full[: value.shape[0], : value.shape[1], : value.shape[2]] = value
    return full.reshape(-1)


def _distances(
    K: NDArray[np.float64],
    X: NDArray[np.float64],
    tri: NDArray[np.int64],
    v: NDArray[np.float64],
    w: NDArray[np.float64],
) -> NDArray[np.float64]:
    """``|X - Q|`` for the closest points ``Q = A + v (B - A) + w (C - A)`` of the triangles
    ``tri`` (:func:`_closest_pairs`' coordinates), summed as :func:`_closest_points` sums
    them: exactly 0 on the surface, where the squared-distance expansion is not."""
    k = np.take(K, tri, axis=0)
    D = X - (k[:, 0:3] + v[:, None] * k[:, 3:6] + w[:, None] * k[:, 6:9])
    return np.sqrt((D[:, 0] * D[:, 0] + D[:, 1] * D[:, 1]) + D[:, 2] * D[:, 2])


def _band_side(
    V: NDArray[np.float64],
    F: NDArray[np.int64],
    origin: NDArray[np.float64],
    voxel: float,
    shape: NDArray[np.int64],
    rows: NDArray[np.int64],
    tri: NDArray[np.int64],
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Distance of the samples ``rows`` to their triangles ``tri`` (as ``|x - q|``) and
    whether they lie on the outer side of the angle-weighted pseudonormal of the closest
    feature (step 3a): ``(dist (k,), outside (k,))``."""
    face_n, edge_n, vert_n = _pseudonormals(V, F)
    X = origin + voxel * np.stack(np.unravel_index(rows, tuple(shape)), axis=1)
    Q, dist, _, feature = _closest_points(V, F, X, tri)
    normal = np.take(face_n, tri, axis=0)
    is_edge = feature >= _EDGE_AB
    normal[is_edge] = edge_n[tri[is_edge], feature[is_edge] - _EDGE_AB]
    is_vert = (feature >= _VERT_A) & (feature <= _VERT_C)
    normal[is_vert] = vert_n[F[tri[is_vert], feature[is_vert] - _VERT_A]]
    return dist, np.einsum("ij,ij->i", X - Q, normal) >= 0.0


def _repair_sign(
    outside: NDArray[np.bool_], far: NDArray[np.bool_], shape: tuple[int, int, int]
) -> NDArray[np.bool_]:
    """Sign repair by regions farther than the seal radius (step 3b of DistanceField)."""
    labels, n = ndimage.label(far.reshape(shape))
    if n == 0:
        return outside
    labels = labels.reshape(-1)
    border = np.zeros(shape, dtype=bool)
    border[[0, -1], :, :] = True
    border[:, [0, -1], :] = True
    border[:, :, [0, -1]] = True
    border_labels = np.unique(labels[border.reshape(-1)])
    border_labels = border_labels[border_labels > 0]
    size = np.bincount(labels, minlength=n + 1).astype(np.float64)
    votes = np.bincount(labels, weights=outside.astype(np.float64), minlength=n + 1)
    if border_labels.size and votes[border_labels].sum() < 0.5 * size[border_labels].sum():
        logger.warning("distance field: the mesh looks oriented inward; flipping its sign")
        outside = ~outside
        votes = size - votes
    region_outside = votes > 0.5 * size
    in_region = labels > 0
    # Regions reaching the border keep the per-sample sign: a hole wider than the seal
    # joins the body's inside to them, and there the pseudonormal sign is the right one.
    in_region[np.isin(labels, border_labels)] = False
    result = outside.copy()
    result[in_region] = region_outside[labels[in_region]]
    return result
