"""Private mesh helpers shared by the developable-approximation steps (Sec. 4.1-4.3)."""

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from usdgarment.geometry.mesh import edge_keys, face_edges, validate_mesh
from usdgarment.geometry.mesh import face_normals as face_normals  # used across develop/
from usdgarment.sketch.garment_mesh import cut_mesh


def check_mesh(V: ArrayLike, F: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Coerce and validate ``(V, F)``; raise ``ValueError`` naming the argument."""
    return validate_mesh(V, F, integral_floats=True, distinct=True, nondegenerate=True)


def check_panels(panels: ArrayLike | None, m: int) -> NDArray[np.int64]:
    """Panel id per face, (m,) int64; ``None`` means one panel."""
    if panels is None:
        return np.zeros(m, np.int64)
    p = np.asarray(panels)
    if p.shape != (m,):
        raise ValueError(f"panels must have one id per face, shape ({m},), got {p.shape}")
    if not np.issubdtype(p.dtype, np.integer):
        raise ValueError("panels must hold integer panel ids")
    return p.astype(np.int64)


def check_edges(edges: ArrayLike | None, n: int, name: str) -> NDArray[np.int64]:
    """(k,2) int64 vertex pairs, each sorted; ``None`` means none."""
    if edges is None:
        return np.zeros((0, 2), np.int64)
    e = np.asarray(edges)
    if e.size == 0:
        return np.zeros((0, 2), np.int64)
    if e.ndim != 2 or e.shape[1] != 2 or not np.issubdtype(e.dtype, np.integer):
        raise ValueError(f"{name} must be a (k,2) integer array of vertex pairs")
    if e.min() < 0 or e.max() >= n:
        raise ValueError(f"{name} indexes vertices outside 0..{n - 1}")
    return np.sort(e.astype(np.int64), axis=1)


def seam_edges(F: NDArray[np.int64], panels: NDArray[np.int64], n: int) -> NDArray[np.int64]:
    """(k,2) sorted vertex pairs of the edges where faces of different panels meet."""
    key = edge_keys(face_edges(F), n).ravel()
    face = np.repeat(np.arange(len(F)), 3)
    order = np.argsort(key, kind="stable")
    ks = key[order]
    same = np.flatnonzero(ks[1:] == ks[:-1])
    differ = panels[face[order[same]]] != panels[face[order[same + 1]]]
    seam = np.unique(ks[same][differ])
    return np.stack([seam // n, seam % n], axis=1)


def ring_matrix(
    F: NDArray[np.int64],
    panels: NDArray[np.int64],
    cut_edges: NDArray[np.int64],
    n: int,
    rings: int | NDArray[np.int64],
) -> sp.csr_matrix:
    """(m,m) 0/1 matrix: row t marks the triangles of the neighbourhood of triangle t.

    Ring 1 of a set of triangles is every triangle sharing a vertex with it; ``rings``
    rings are taken (one count for all triangles, or an (m,) array with a count per
    triangle), within the panel of t: the mesh is first cut open along the seams (edges
    between panels) and ``cut_edges`` (darts) with ``cut_mesh``, so a ring never reaches
    over a seam or a dart, not even through a shared vertex.
    """
    cut = np.concatenate([seam_edges(F, panels, n), cut_edges])
    _, F2, _ = cut_mesh(np.zeros((n, 3)), F, cut)
    m = len(F)
    B = sp.csr_matrix(
        (np.ones(3 * m), (np.repeat(np.arange(m), 3), F2.ravel())), shape=(m, int(F2.max()) + 1)
    )
    step = (B @ B.T).tocsr()
    step.data[:] = 1.0
    per_face = np.broadcast_to(np.asarray(rings, dtype=np.int64), (m,))
    R = step
    out = sp.diags((per_face == 1).astype(np.float64)) @ step
    for k in range(2, int(per_face.max()) + 1):
        # Only the rows that still grow are multiplied.
        R = (sp.diags((per_face >= k).astype(np.float64)) @ R @ step).tocsr()
        R.data[:] = 1.0
        R.eliminate_zeros()
        out = out + sp.diags((per_face == k).astype(np.float64)) @ R
    out = out.tocsr()
    out.eliminate_zeros()
    out.data[:] = 1.0
    out.sort_indices()
    return out


def panel_rings(panels: NDArray[np.int64], per_ring: float, lo: int, hi: int) -> NDArray[np.int64]:
    """(m,) ring count per face from its panel's size: ``clip(round(√m_p / per_ring))``.

    m_p is the number of faces of the panel, so √m_p is about the panel's width in edges
    and the neighbourhood is a fixed share of the panel, whatever the mesh resolution,
    until the bounds ``lo``..``hi`` clamp it.
    """
    ids, inverse, counts = np.unique(panels, return_inverse=True, return_counts=True)
    per_panel = np.clip(np.round(np.sqrt(counts) / per_ring), lo, hi).astype(np.int64)
    return per_panel[inverse.ravel()]


def interior_vertices(
    F: NDArray[np.int64], panels: NDArray[np.int64], cut_edges: NDArray[np.int64], n: int
) -> NDArray[np.bool_]:
    """(n,) mask of vertices inside one panel: not on a mesh border, seam or dart.

    A vertex is excluded when a face of another panel touches it, when an edge at it has
    a number of faces other than two, when an edge at it is in ``cut_edges``, or when no
    face uses it.
    """
    key = edge_keys(face_edges(F), n).ravel()
    uniq, count = np.unique(key, return_counts=True)
    bad_edges = uniq[count != 2]
    if len(cut_edges):
        bad_edges = np.union1d(bad_edges, cut_edges[:, 0] * n + cut_edges[:, 1])
    mask = np.zeros(n, bool)
    used = np.zeros(n, bool)
    used[F.ravel()] = True
    mask[bad_edges // n] = True
    mask[bad_edges % n] = True
    pmin = np.full(n, np.iinfo(np.int64).max)
    pmax = np.full(n, np.iinfo(np.int64).min)
    corner_panel = np.repeat(panels, 3)
    np.minimum.at(pmin, F.ravel(), corner_panel)
    np.maximum.at(pmax, F.ravel(), corner_panel)
    mask |= pmin != pmax
    return used & ~mask


def angle_defects(V: NDArray[np.float64], F: NDArray[np.int64]) -> NDArray[np.float64]:
    """(n,) 2π minus the sum of the triangle angles at each vertex, radians."""
    P = V[F]
    angles = np.empty((len(F), 3))
    for k in range(3):
        a = P[:, (k + 1) % 3] - P[:, k]
        b = P[:, (k + 2) % 3] - P[:, k]
        angles[:, k] = np.arctan2(
            np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ij,ij->i", a, b)
        )
    total = np.bincount(F.ravel(), weights=angles.ravel(), minlength=len(V))
    return 2.0 * np.pi - total
