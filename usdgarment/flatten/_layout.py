"""Private 2D layout helpers: positions from angles (ABF++ Sec. 5), a Tutte fallback, and
the rigid placement of a finished pattern."""

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from usdgarment.flatten._mesh import DiskTopology, signed_areas
from usdgarment.flatten._solve import SPDSolver


def far_pair(V: NDArray[np.float64]) -> tuple[int, int]:
    """Two far-apart vertices (farthest from the centroid, then farthest from it)."""
    p = int(np.argmax(np.einsum("ij,ij->i", V - V.mean(0), V - V.mean(0))))
    q = int(np.argmax(np.einsum("ij,ij->i", V - V[p], V - V[p])))
    return p, q


def layout_from_angles(
    F: NDArray[np.int64], n: int, angles: NDArray[np.float64], pins: tuple[int, int]
) -> NDArray[np.float64]:
    """2D positions whose triangles best have the given angles (least squares).

    ABF++ (SLMB05) Sec. 5: in a triangle (i, j, k) with angles (a_i, a_j, a_k), the edge
    i->k is the edge i->j rotated by a_i and scaled by sin a_j / sin a_k (law of sines):
    ``u_k - u_i = (sin a_j / sin a_k) e^{i a_i} (u_j - u_i)`` in complex numbers. One such
    equation per corner (3 per triangle, so no corner is privileged) is solved in least
    squares with the two vertices ``pins`` fixed at 0 and 1, the minimum that removes
    the similarity; the caller rescales and places the result. With angles that satisfy
    the ABF constraints the equations are consistent and the solution is exact.
    """
    m = len(F)
    a = angles.reshape(m, 3)
    rows, cols, vals = [], [], []
    for k in range(3):
        i, j, l_ = F[:, k], F[:, (k + 1) % 3], F[:, (k + 2) % 3]
        c = np.sin(a[:, (k + 1) % 3]) / np.sin(a[:, (k + 2) % 3]) * np.exp(1j * a[:, k])
        r = k * m + np.arange(m)
        rows += [r, r, r]
        cols += [i, j, l_]
        vals += [c - 1.0, -c, np.ones(m, complex)]
    A = sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(3 * m, n)
    )
    fixed = np.array(pins, np.int64)
    ufix = np.array([0.0, 1.0], complex)
    free = np.setdiff1d(np.arange(n), fixed)
    Af = A[:, free]
    M = (Af.conj().T @ Af).tocsr()
    rhs = -(Af.conj().T @ (A[:, fixed] @ ufix))
    # The Hermitian normal equations as the real symmetric positive definite system
    # [Re M, -Im M; Im M, Re M] [x; y] = [Re r; Im r] (SuperLU's complex factorisation
    # is several times slower on the same pattern).
    Mr = sp.bmat([[M.real, -M.imag], [M.imag, M.real]], format="csr")
    xy = SPDSolver(Mr).solve(np.concatenate([rhs.real, rhs.imag]))
    u = np.empty(n, complex)
    u[fixed] = ufix
    u[free] = xy[: len(free)] + 1j * xy[len(free) :]
    return np.column_stack([u.real, u.imag])


def layout_by_propagation(
    F: NDArray[np.int64], n: int, angles: NDArray[np.float64], twin: NDArray[np.int64]
) -> NDArray[np.float64]:
    """2D positions that give every triangle the given angles, laid triangle by triangle.

    For angles that satisfy the ABF constraints (triangle sums, wheel sums and the sine
    condition at every interior vertex) a layout with exactly those angles exists and is
    unique up to a similarity; here it is built without a linear solve. Triangles are
    taken in breadth-first order of the face graph from a seed near its middle. In a
    triangle (x, y, z) entered across its edge x -> y, the law of sines gives the other
    edges as multiples of that one, ``z - x = (sin a_y / sin a_z) e^{i a_x} (y - x)`` and
    ``z - y = (that factor - 1) (y - x)`` (complex numbers), so every edge vector is the
    seed's edge times a product of per-triangle factors along the search tree; each new
    vertex is then an old one plus its edge vector. Errors only add up this way (a
    relative round-off and angle residual per triangle of the path), where laying a
    vertex from the positions of the two before it (``z = x + c (y - x)``) multiplies
    them: a mode of that recurrence grows geometrically with the depth.

    A violation of the constraints accumulates along the search tree (about the angle
    residual times the depth, relative to the panel size), where the least squares of
    ``layout_from_angles`` spread it: use this for converged angles only.

    F : (m,3) triangles; ``twin`` : (3m,) opposite half-edge of half-edge ``3 t + k``
    (``F[t, k] -> F[t, k+1]``) or -1 on the border (``DiskTopology.twin``); angles : (3m,)
    radians. Returns (n,2) float64 in an arbitrary similarity frame (the caller scales
    and places it).
    """
    m = len(F)
    half = np.flatnonzero(twin >= 0)
    G = sp.csr_matrix((np.ones(len(half)), (half // 3, twin[half] // 3)), shape=(m, m))
    # The middle of a long path (from face 0 to the face farthest from it) as the seed:
    # about half the depth of an arbitrary one, so half the accumulated error and fewer
    # levels.
    d0, p0 = sp.csgraph.shortest_path(G, unweighted=True, indices=0, return_predecessors=True)
    seed = int(np.argmax(d0))
    for _ in range(int(d0[seed]) // 2):
        seed = int(p0[seed])
    depth, pred = sp.csgraph.shortest_path(
        G, unweighted=True, indices=seed, return_predecessors=True
    )
    pred = pred.astype(np.int64)
    # Half-edge of each triangle t (but the seed) that it shares with its parent.
    across = np.where(twin >= 0, twin // 3, -1).reshape(m, 3)
    k0 = np.argmax(across == pred[:, None], axis=1)
    k0[seed] = 0
    rows = np.arange(m)
    k1, k2 = (k0 + 1) % 3, (k0 + 2) % 3
    x, z = F[rows, k0], F[rows, k2]
    ang = angles.reshape(m, 3)
    c = np.sin(ang[rows, k1]) / np.sin(ang[rows, k2]) * np.exp(1j * ang[rows, k0])
    # g[t, j]: half-edge j of t over the entry edge k0 of t.
    g = np.empty((m, 3), complex)
    g[rows, k0], g[rows, k1], g[rows, k2] = 1.0, c - 1.0, -c
    # Entering t across its parent's half-edge (reversed): the factor over the parent's.
    ok = rows != seed
    par = np.where(ok, pred, 0)
    shared = twin[3 * rows + k0] % 3
    step = np.where(ok, -g[par, shared], 1.0)
    edge = np.zeros(m, complex)
    edge[seed] = 1.0
    u = np.zeros(n, complex)
    placed = np.zeros(n, bool)
    u[F[seed, 1]] = 1.0
    u[F[seed, 2]] = c[seed]
    placed[F[seed]] = True
    order = np.argsort(depth, kind="stable")
    bounds = np.searchsorted(depth[order], np.arange(1, int(depth.max()) + 2))
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        t = order[lo:hi]
        edge[t] = edge[pred[t]] * step[t]
        t = t[~placed[z[t]]]
        u[z[t]] = u[x[t]] + c[t] * edge[t]
        placed[z[t]] = True
    return np.column_stack([u.real, u.imag])


def tutte(V: NDArray[np.float64], F: NDArray[np.int64], topo: DiskTopology) -> NDArray[np.float64]:
    """Tutte embedding: boundary on a circle by 3D arc length, interior vertices at the
    mean of their neighbours. Never flips a triangle (Tutte 1963, Floater 2003)."""
    n = len(V)
    loop = topo.boundary_loop()
    seg = np.linalg.norm(V[np.roll(loop, -1)] - V[loop], axis=1)
    t = 2 * np.pi * np.concatenate([[0.0], np.cumsum(seg)[:-1]]) / seg.sum()
    UV = np.zeros((n, 2))
    UV[loop] = np.column_stack([np.cos(t), np.sin(t)])
    e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    e = np.unique(np.sort(e, axis=1), axis=0)
    W = sp.coo_matrix((np.ones(2 * len(e)), (e.ravel(), e[:, ::-1].ravel())), shape=(n, n))
    W = W.tocsr()
    W.data[:] = 1.0
    L = sp.diags(np.asarray(W.sum(1)).ravel()) - W
    inner = topo.interior
    if len(inner):
        Lii = L[inner][:, inner].tocsc()
        rhs = -(L[inner][:, loop] @ UV[loop])
        UV[inner] = SPDSolver(Lii).solve(rhs)
    return UV


def place(
    V: NDArray[np.float64],
    F: NDArray[np.int64],
    UV: NDArray[np.float64],
    direction: NDArray[np.float64] | None,
    *,
    rescale: bool = True,
) -> NDArray[np.float64]:
    """Scale ``UV`` to the 3D area, centre its area centroid at the origin and rotate it.

    ``rescale=False`` keeps the scale of ``UV`` (a layout that is already true size).

    With ``direction`` (a 3D vector) the area-weighted mean image of that direction points
    along +y; otherwise the principal (long) axis of the pattern points along +y, its sign
    chosen so the pattern's third moment along +y is >= 0 (vertex 0 breaks near ties).
    """
    s2 = signed_areas(F, UV)
    A3 = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)
    if rescale:
        UV = UV * np.sqrt(A3.sum() / np.abs(s2).sum())
        s2 = signed_areas(F, UV)
    w = np.abs(s2)
    cen = (w[:, None] * UV[F].mean(1)).sum(0) / w.sum()
    UV = UV - cen
    axis = None
    if direction is not None:
        X1, X2 = V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]
        X = np.stack([X1, X2], axis=2)  # (m,3,2)
        E = np.stack([UV[F[:, 1]] - UV[F[:, 0]], UV[F[:, 2]] - UV[F[:, 0]]], axis=2)
        G = np.einsum("tai,taj->tij", X, X)
        det = G[:, 0, 0] * G[:, 1, 1] - G[:, 0, 1] ** 2
        ok = det > 0
        Xd = np.einsum("tai,a->ti", X, direction)[ok]
        Gi = G[ok]
        pq = (
            np.stack(
                [
                    Gi[:, 1, 1] * Xd[:, 0] - Gi[:, 0, 1] * Xd[:, 1],
                    Gi[:, 0, 0] * Xd[:, 1] - Gi[:, 0, 1] * Xd[:, 0],
                ],
                axis=1,
            )
            / det[ok][:, None]
        )
        img = np.einsum("tij,tj->ti", E[ok], pq)
        g = (A3[ok][:, None] * img).sum(0)
        if np.linalg.norm(g) > 1e-12 * np.sqrt(A3.sum()):
            axis = g / np.linalg.norm(g)
    if axis is None:
        cov = (w[:, None, None] * np.einsum("ti,tj->tij", UV[F].mean(1), UV[F].mean(1))).sum(0)
        evals, evecs = np.linalg.eigh(cov)
        axis = evecs[:, 1]
        proj = UV @ axis
        third = np.sum(proj**3)
        if abs(third) > 1e-9 * np.sum(np.abs(proj) ** 3):
            axis = axis if third > 0 else -axis
        elif proj[0] > 0:
            axis = -axis
    # Rotation taking ``axis`` to +y.
    R = np.array([[axis[1], -axis[0]], [axis[0], axis[1]]])
    return UV @ R.T
