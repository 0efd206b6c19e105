"""Construction of the signed distance grid of :class:`usdgarment.body.DistanceField`
(Sec. 3: "a precomputed distance field around the body, stored in a 3D grid aligned with
the axes").

Construction (vectorised numpy and scipy; ``benchmarks/bench_body.py`` measures it).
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
   Exact in the band; the errors beyond it, against libigl's exact distances, are in
   docs/body/distance_field.md.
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

Why not a library for the exact distances, and the accuracy and speed measured:
docs/body/distance_field.md.
"""

from __future__ import annotations

import logging

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from usdgarment.geometry.triangles import EDGE_AB as _EDGE_AB
from usdgarment.geometry.triangles import VERT_A as _VERT_A
from usdgarment.geometry.triangles import VERT_C as _VERT_C
from usdgarment.geometry.triangles import closest_on_triangles as _closest_on_triangles
from usdgarment.geometry.triangles import closest_points as _closest_points
from usdgarment.geometry.triangles import triangle_constants as _triangle_constants

__all__ = ["build_field", "flat_index", "pseudonormals"]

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


def build_field(
    V: NDArray[np.float64],
    F: NDArray[np.int64],
    voxel: float,
    *,
    margin: float,
    band: float,
    seal: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Signed distance grid of the mesh (V, F) sampled every ``voxel`` cm (steps 1-3 above).

    Parameters
    ----------
    V : (n,3) float64, vertex positions in cm; F : (m,3) int64 triangles (validated).
    voxel : grid spacing in cm, positive.
    margin : space in cm kept around the mesh bounding box (raised to ``seal + 2 voxel``).
    band : half width of the exact narrow band in voxels (raised to 1).
    seal : radius in cm of the shell that closes holes for the sign (raised to ``voxel``).

    Returns
    -------
    ``(grid (nx,ny,nz) float64, origin (3,) float64)``: signed distances in cm (negative
    inside) at ``origin + voxel * (i, j, k)``.

    Example
    -------
    >>> from usdgarment.body import capsule_body
    >>> body = capsule_body()
    >>> grid, origin = build_field(body.points, body.faces, 4.0, margin=10.0, band=1.5, seal=1.5)
    >>> grid.shape, bool(grid.min() < 0 < grid.max())  # 4 cm samples, inside and outside
    ((41, 50, 14), True)
    """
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
    grid = np.where(outside, dist, -dist).reshape(shape)
    return grid, origin


def flat_index(ijk: NDArray[np.int64], strides: NDArray[np.int64]) -> NDArray[np.int64]:
    """Flat grid index of (k,3) integer sample coordinates (an integer matmul is slow).

    Example
    -------
    >>> flat_index(np.array([[1, 2, 3]]), np.array([20, 5, 1])).tolist()  # 20 + 10 + 3
    [33]
    """
    return ijk[:, 0] * int(strides[0]) + ijk[:, 1] * int(strides[1]) + ijk[:, 2] * int(strides[2])


def pseudonormals(
    V: NDArray[np.float64], F: NDArray[np.int64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Angle-weighted pseudonormals (Baerentzen & Aanaes 2005) of faces, edges and vertices.

    Returns ``(face (m,3), edge (m,3,3), vertex (n,3))``; ``edge[t, e]`` is the pseudonormal of
    edge e of triangle t (AB, BC, CA), the sum of the unit normals of the faces sharing it.

    Example
    -------
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])  # a tetrahedron
    >>> F = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    >>> face, edge, vertex = pseudonormals(V, F)
    >>> face.round(3).tolist()
    [[0.0, 0.0, -1.0], [0.0, -1.0, 0.0], [0.577, 0.577, 0.577], [-1.0, 0.0, 0.0]]
    >>> edge.shape, vertex.shape
    ((4, 3, 3), (4, 3))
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
        lin = flat_index(ijk, strides)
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
            neighbours.append(flat_index(nb, strides))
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
        cand = tri[flat_index(corner, strides)]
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
    face_n, edge_n, vert_n = pseudonormals(V, F)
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
    """Sign repair by regions farther than the seal radius (step 3b above)."""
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
