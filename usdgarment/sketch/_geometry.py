"""Private 2D polyline and mesh helpers shared by the sketch modules (vectorised numpy)."""

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from usdgarment.geometry import arc_length as _arc_length
from usdgarment.geometry.mesh import edge_keys, face_edges

#: Grid in cm to which the points that drive the sketch's discrete decisions are rounded
#: (strokes, Triangle's input): float noise far below it (another CPU, a unit conversion,
#: float32 storage) leaves them bit for bit the same.
QUANTUM = 1e-4


def quantise(P: NDArray, quantum: float = QUANTUM) -> NDArray[np.float64]:
    """P (any shape, cm) rounded to the nearest multiple of ``quantum`` cm."""
    return np.round(np.asarray(P, dtype=np.float64) / quantum) * quantum


def _resample(P: NDArray, spacing: float) -> NDArray[np.float64]:
    """The polyline P (k,2) resampled at uniform arc length, ends kept, about ``spacing``."""
    s = _arc_length(P)
    n = max(1, int(np.ceil(s[-1] / max(spacing, 1e-9) - 1e-9)))
    t = np.linspace(0.0, s[-1], n + 1)
    return np.column_stack([np.interp(t, s, P[:, j]) for j in range(P.shape[1])])


def _resample_at(P: NDArray, s: NDArray, t: NDArray) -> NDArray[np.float64]:
    """Points of the polyline P at arc-length parameters t, given its parameters s."""
    return np.column_stack([np.interp(t, s, P[:, j]) for j in range(P.shape[1])])


def _segments_cross(A1: NDArray, B1: NDArray, A2: NDArray, B2: NDArray) -> NDArray[np.bool_]:
    """(s1,s2) True where segment A1->B1 properly crosses A2->B2 (touching excluded)."""

    def orient(P, Q, R):
        return (Q[..., 0] - P[..., 0]) * (R[..., 1] - P[..., 1]) - (Q[..., 1] - P[..., 1]) * (
            R[..., 0] - P[..., 0]
        )

    a1, b1 = A1[:, None], B1[:, None]
    a2, b2 = A2[None], B2[None]
    o1 = orient(a1, b1, a2)
    o2 = orient(a1, b1, b2)
    o3 = orient(a2, b2, a1)
    o4 = orient(a2, b2, b1)
    return (o1 * o2 < 0) & (o3 * o4 < 0)


def _self_crossings(P: NDArray, closed: bool = False) -> NDArray[np.int64]:
    """(c,2) pairs of segment indices of the polyline P that cross each other."""
    A = P if closed else P[:-1]
    B = np.roll(P, -1, axis=0) if closed else P[1:]
    X = _segments_cross(A, B, A, B)
    n = len(A)
    i, j = np.nonzero(np.triu(X, 2))
    keep = ~(closed & (i == 0) & (j == n - 1))
    return np.column_stack([i[keep], j[keep]])


def _inside_polygon(Q: NDArray, poly: NDArray) -> NDArray[np.bool_]:
    """(q,) True for points Q (q,2) inside the closed polygon poly (k,2) (even-odd rule)."""
    Q = np.atleast_2d(Q)
    A = poly
    B = np.roll(poly, -1, axis=0)
    y = Q[:, 1:2]
    cond = (A[None, :, 1] > y) != (B[None, :, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = A[None, :, 0] + (y - A[None, :, 1]) * (B[None, :, 0] - A[None, :, 0]) / (
            B[None, :, 1] - A[None, :, 1]
        )
    hit = cond & (Q[:, 0:1] < xc)
    return (np.count_nonzero(hit, axis=1) % 2) == 1


def _signed_area(poly: NDArray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _cotan_laplacian(V: NDArray, F: NDArray) -> sp.csr_matrix:
    """Cotangent Laplacian (n,n) (negative semi-definite) of a 2D or 3D triangle mesh."""
    n = len(V)
    W = np.zeros((0,))
    rows, cols = [], []
    vals = []
    for k in range(3):
        i, j, o = F[:, (k + 1) % 3], F[:, (k + 2) % 3], F[:, k]
        u, v = V[i] - V[o], V[j] - V[o]
        dot = np.einsum("ij,ij->i", u, v)
        if V.shape[1] == 2:
            cr = np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])
        else:
            cr = np.linalg.norm(np.cross(u, v), axis=1)
        cot = dot / np.maximum(cr, 1e-12)
        rows += [i, j]
        cols += [j, i]
        vals += [0.5 * cot, 0.5 * cot]
    W = sp.coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    ).tocsr()
    return W - sp.diags(np.asarray(W.sum(axis=1)).ravel())


def _harmonic_fill(L: sp.spmatrix, values: NDArray, known: NDArray[np.bool_]) -> NDArray:
    """Values at the unknown vertices solving ``L x = 0`` with the known ones fixed.

    This is the fixed point of the iterated smoothing mask (each unknown value replaced by
    the weighted average of its neighbours) that TCH04 uses to propagate; solved directly.
    Unknown vertices with no path to a known one keep the mean of the known values.
    """
    x = np.array(values, dtype=np.float64)
    unk = np.flatnonzero(~known)
    if len(unk) == 0 or not known.any():
        return x
    L = sp.csr_matrix(L)
    Luu = L[unk][:, unk]
    rhs = -(L[unk][:, np.flatnonzero(known)] @ x[known])
    # a tiny diagonal shift keeps isolated unknown islands solvable
    Luu = Luu - 1e-9 * sp.identity(len(unk))
    x[unk] = sp.linalg.spsolve(Luu.tocsc(), rhs)
    return x


def _boundary_loops(F: NDArray) -> int:
    """Number of boundary loops (components of the boundary-edge graph) of a mesh."""
    if len(F) == 0:
        return 0
    n = int(F.max()) + 1
    key = edge_keys(face_edges(F), n).reshape(-1)
    uniq, cnt = np.unique(key, return_counts=True)
    b = uniq[cnt == 1]
    if len(b) == 0:
        return 0
    a, c = b // n, b % n
    g = sp.coo_matrix((np.ones(len(b)), (a, c)), shape=(n, n))
    ncomp, lab = sp.csgraph.connected_components(g, directed=False)
    return len(np.unique(lab[np.concatenate([a, c])]))


def _euler(F: NDArray) -> int:
    """Euler characteristic V - E + F of the mesh F (vertices counted as used)."""
    if len(F) == 0:
        return 0
    n = int(F.max()) + 1
    nv = len(np.unique(F))
    ne = len(np.unique(edge_keys(face_edges(F), n)))
    return nv - ne + len(F)
