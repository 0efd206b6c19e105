"""Seams of the garment: which border columns are one seam, and how a displacement of
the fold mesh crosses them (Sec. 6.2, the garment stays closed).

Two kinds of seam join the panels' fold meshes:

- *welds*: two border columns of the same number of rows that lie within ``weld_tol`` of
  each other at rest (a skirt's side seams, a tube's own seam) are one column; the weld
  matrix averages the welded vertices (:func:`seam_pairs`, :func:`weld_matrix`);
- *attachments*: a border vertex of a later panel near a border line of an earlier one
  (a sleeve's armhole on the torso, the shoulder seam) follows the closest point of that
  line (:func:`attach_matrix`), panels in :func:`torso_first` order.

:func:`seam_operator` composes both into one sparse matrix ``S`` (n, n) with ``S @ X``
the fold points (or displacements) as the seams carry them, and :func:`welded` applies
it to a displacement so that an attached vertex still gets all of its own push.
:func:`seam_falloff` spreads what the seams move a border by into its panel, so that
the pull of a seam does not stretch a single row of triangles.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from usdgarment.geometry import point_segment_distance

__all__ = [
    "SEAM_REACH",
    "attach_matrix",
    "border_polylines",
    "seam_falloff",
    "seam_operator",
    "seam_pairs",
    "torso_first",
    "weld_matrix",
    "welded",
]

# Times the attach tolerance, for border vertices sewn to that panel.
SEAM_REACH = 3.0

log = logging.getLogger(__name__)


def torso_first(parts: Sequence[str]) -> list[int]:
    """Panel order in which seams attach a panel to the earlier ones: the torso's panels
    first, then the others, each group in pattern order.

    Parameters
    ----------
    parts : per panel, the name of its body part.

    Returns
    -------
    list of the P panel indices, torso panels first.

    Examples
    --------
    >>> torso_first(["arm_l", "torso", "torso"])
    [1, 2, 0]
    """
    return sorted(range(len(parts)), key=lambda i: (parts[i] != "torso", i))


def seam_pairs(
    rest: Sequence[NDArray], tol: float, names: Sequence[str] | None = None
) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    """Border columns welded into one seam.

    Parameters
    ----------
    rest : per panel, its (nr, nc, 3) control points at rest (cm).
    tol : cm; two first or last columns of the same number of rows whose largest point
        distance is below ``tol`` are a seam (greedy, each column in at most one pair,
        the nearest partner first met).
    names : panel names, for the debug log only.

    Returns
    -------
    list of ``((p, c), (q, d))``: column c of panel p is welded to column d of panel q.

    Examples
    --------
    Two 3 x 4 grids of 1 cm cells side by side: the first one's last column is the
    second one's first:

    >>> u, v = np.meshgrid(np.arange(4.0), np.arange(3.0))
    >>> left = np.stack([u, v, 0 * u], axis=-1)
    >>> seam_pairs([left, left + [3, 0, 0]], tol=0.1)
    [((0, 3), (1, 0))]
    """
    cols = []
    for p, R in enumerate(rest):
        for c in (0, R.shape[1] - 1):
            cols.append((p, c))
    pairs, used = [], set()
    for i, (p, c) in enumerate(cols):
        if (p, c) in used:
            continue
        best, best_d = None, tol
        for q, d in cols[i + 1 :]:
            if (q, d) in used or (q == p and d == c) or rest[q].shape[0] != rest[p].shape[0]:
                continue
            dist = float(np.max(np.linalg.norm(rest[p][:, c] - rest[q][:, d], axis=1)))
            if dist < best_d:
                best, best_d = (q, d), dist
        if best is not None:
            pairs.append(((p, c), best))
            used.update({(p, c), best})
            if names is not None:
                log.debug(
                    "seam: %s col %d <-> %s col %d (%.2f cm)",
                    names[p],
                    c,
                    names[best[0]],
                    best[1],
                    best_d,
                )
    return pairs


def weld_matrix(
    pairs: Sequence[tuple[tuple[int, int], tuple[int, int]]],
    grid_shapes: Sequence[tuple[int, int]],
    vertex_offsets: NDArray[np.int64],
) -> sp.csr_matrix | None:
    """(n, n) averaging matrix of the fold vertices welded by ``pairs`` (:func:`seam_pairs`):
    row i holds ``1 / k`` for each of the k vertices welded with i (i included); None
    when there is no seam.

    Parameters
    ----------
    pairs : the welded control columns; the fold meshes' first / last columns follow them.
    grid_shapes : per panel, its fold mesh's (NR, NC) vertex grid.
    vertex_offsets : (P+1,) start of each panel's vertices; n = ``vertex_offsets[-1]``.

    Examples
    --------
    Two 3 x 4 vertex grids welded along the first one's last column: vertex 3 (row 0,
    column 3 of the first) and vertex 12 (row 0, column 0 of the second) average:

    >>> W = weld_matrix([((0, 3), (1, 0))], [(3, 4), (3, 4)], np.array([0, 12, 24]))
    >>> W.shape, W[3].nonzero()[1].tolist(), W[3].data.tolist()
    ((24, 24), [3, 12], [0.5, 0.5])
    """
    n = int(vertex_offsets[-1])
    rows, cols = [], []
    for (p, c), (q, d) in pairs:
        NRp, NCp = grid_shapes[p]
        NRq, NCq = grid_shapes[q]
        I = np.arange(NRp)
        Jp = 0 if c == 0 else NCp - 1
        Jq = 0 if d == 0 else NCq - 1
        a = vertex_offsets[p] + I * NCp + Jp
        b = vertex_offsets[q] + I * NCq + Jq
        rows += [a, b]
        cols += [b, a]
    if not rows:
        return None
    a = np.concatenate(rows)
    b = np.concatenate(cols)
    A = sp.coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n)).tocsr()
    A = A + sp.identity(n, format="csr")
    ncomp, lab = sp.csgraph.connected_components(A, directed=False)
    G = sp.csr_matrix((np.ones(n), (lab, np.arange(n))), shape=(ncomp, n))
    cnt = np.asarray(G.sum(axis=1)).ravel()
    return (G.T @ sp.diags(1.0 / cnt) @ G).tocsr()


def border_polylines(grid_shape: tuple[int, int], offset: int) -> list[NDArray[np.int64]]:
    """Vertex index sequences of the four border lines (first row, last row, first
    column, last column) of a (NR, NC) vertex grid whose vertices start at ``offset``.

    Examples
    --------
    >>> [line.tolist() for line in border_polylines((2, 3), 10)]
    [[10, 11, 12], [13, 14, 15], [10, 13], [12, 15]]
    """
    NR, NC = grid_shape
    g = offset + np.arange(NR * NC).reshape(NR, NC)
    return [g[0], g[-1], g[:, 0], g[:, -1]]


def attach_matrix(
    V0: NDArray[np.float64],
    tol: float,
    parts: Sequence[str],
    patterns: Sequence,
    grid_shapes: Sequence[tuple[int, int]],
    vertex_offsets: NDArray[np.int64],
    pattern_uv: NDArray[np.float64],
) -> sp.csr_matrix | None:
    """Seams that are not two matching border columns (a sleeve's armhole on the torso,
    the shoulder seam between the top rows of front and back): every border vertex of a
    panel sewn to a panel earlier in :func:`torso_first` order, or on no seam but within
    ``tol`` on the pattern of such a seam's end, follows the closest point of that
    panel's border lines if it lies within reach of them at rest, so the garment stays
    closed there. A free border elsewhere (a hem, a cuff) is never attached.

    Parameters
    ----------
    V0 : (n, 3) fold vertices at rest, cm.
    tol : cm; the reach at rest of a vertex on no seam (and its distance on the pattern
        to the seam's end); a vertex on a seam to an earlier panel
        (``Pattern.border_partner``) looks ``SEAM_REACH`` times as far.
    parts : per panel, its body part's name; patterns : per panel, its ``Pattern``.
    grid_shapes, vertex_offsets : as in :func:`weld_matrix`.
    pattern_uv : (n, 2) pattern coordinates of the fold vertices, cm.

    Returns
    -------
    (n, n) csr matrix whose row of an attached vertex holds the two weights of its line
    segment's ends, and 1 on the diagonal for every other vertex; None when no vertex
    is attached.

    Examples
    --------
    A 3 x 3 "torso" grid (1 cm cells) and an "arm" grid whose first row, sewn to the
    torso, lies 0.05 cm above the torso's last row: that row follows the torso's.

    >>> from types import SimpleNamespace as NS
    >>> u, v = np.meshgrid(np.arange(3.0), np.arange(3.0))
    >>> torso = np.stack([u, v, 0 * u], axis=-1).reshape(-1, 3)
    >>> V0 = np.concatenate([torso, torso + [0, 2.05, 0]])
    >>> uv = np.concatenate([torso[:, :2], torso[:, :2]])
    >>> patterns = [
    ...     NS(name="torso", border_partner=lambda q: np.full(len(q), "")),
    ...     NS(name="arm", border_partner=lambda q: np.where(q[:, 1] == 0, "torso", "")),
    ... ]
    >>> A = attach_matrix(V0, 0.5, ["torso", "arm"], patterns, [(3, 3), (3, 3)],
    ...                   np.array([0, 9, 18]), uv)
    >>> A[9].nonzero()[1].tolist(), (A @ V0)[9:12, 1].round(3).tolist()
    ([6], [2.0, 2.0, 2.0])
    """
    order = torso_first(parts)
    name_of = [pt.name for pt in patterns]
    rows, cols, vals = [], [], []

    def lines_of(i):
        return border_polylines(grid_shapes[i], vertex_offsets[i])

    for pos, i in enumerate(order[1:], start=1):
        earlier = order[:pos]
        q = np.unique(np.concatenate(lines_of(i)))
        partner = patterns[i].border_partner(pattern_uv[q])
        # A vertex on a seam to an earlier panel looks for that panel's border only,
        # and farther (the armhole's middle stands a few cm off the torso's at rest).
        groups = [(q[partner == name_of[j]], [j], SEAM_REACH * tol) for j in earlier]
        # A vertex on no seam joins an earlier panel's border that close only at the end
        # of a seam to that panel (within ``tol`` of it on the pattern, where the seam's
        # last stitch is). Elsewhere a free border (a hem, a cuff) stays free even where
        # it lies along an earlier border at rest: a short sleeve's cuff hangs against
        # the torso's side, and sewn there it would stay there as the arm rises (a
        # blade of cloth from the armpit down the side). One sewn to a later panel does
        # not join either (a sleeve's underarm seam along the torso's side).
        uv_q = pattern_uv[q]
        free = np.flatnonzero(partner == "")
        for j in earlier:
            sewn = np.flatnonzero(partner == name_of[j])
            if len(free) == 0 or len(sewn) == 0:
                continue
            gap = np.linalg.norm(uv_q[free][:, None] - uv_q[sewn][None], axis=2).min(axis=1)
            groups.append((q[free[gap < tol]], [j], tol))
        for qq, panels, reach in groups:
            if len(qq) == 0:
                continue
            lines = [ln for j in panels for ln in lines_of(j)]
            A = np.concatenate([ln[:-1] for ln in lines])
            B = np.concatenate([ln[1:] for ln in lines])
            d, t = point_segment_distance(V0[qq], V0[A], V0[B])
            k = np.argmin(d, axis=1)
            near = d[np.arange(len(qq)), k] < reach
            qq, k = qq[near], k[near]
            tk = t[np.flatnonzero(near), k]
            rows += [qq, qq]
            cols += [A[k], B[k]]
            vals += [1.0 - tk, tk]
    if not rows:
        return None
    r = np.concatenate(rows)
    n = len(V0)
    # A free vertex at the ends of seams to two earlier panels (where a sleeve's armhole
    # meets the torso's side and shoulder seams) follows the mean of its two lines.
    A = sp.csr_matrix((np.concatenate(vals), (r, np.concatenate(cols))), shape=(n, n))
    total = np.asarray(A.sum(axis=1)).ravel()
    held = total > 0.0
    A = sp.diags(np.where(held, 1.0 / np.where(held, total, 1.0), 0.0)) @ A
    keep = np.flatnonzero(~held)
    S = (A + sp.csr_matrix((np.ones(len(keep)), (keep, keep)), shape=(n, n))).tocsr()
    log.debug("attached %d border vertices to earlier panels", len(np.unique(r)))
    return S


def seam_operator(
    weld: sp.csr_matrix | None, attach: sp.csr_matrix | None, n: int
) -> tuple[sp.csr_matrix | None, NDArray[np.bool_], NDArray[np.float64]]:
    """The welds and attachments as one operator.

    Parameters
    ----------
    weld : :func:`weld_matrix` (or None); attach : :func:`attach_matrix` (or None).
    n : number of fold vertices.

    Returns
    -------
    S : (n, n) csr, ``attach^3 @ weld`` (chains: a sleeve back on a sleeve front on the
        torso), or None when there is no seam.
    attached : (n,) bool, the border vertices that follow another panel's border.
    w2 : (n,) float64, the sum of the squared weights of each row of S (1 without S).

    Examples
    --------
    Welds only (no attachment): S is the weld matrix, two welded vertices have w2 0.5:

    >>> W = weld_matrix([((0, 3), (1, 0))], [(3, 4), (3, 4)], np.array([0, 12, 24]))
    >>> S, attached, w2 = seam_operator(W, None, 24)
    >>> S is W, bool(attached.any()), w2[[0, 3, 12]].tolist()
    (True, False, [1.0, 0.5, 0.5])
    """
    attached = np.zeros(n, bool) if attach is None else attach.diagonal() != 1.0
    if attach is not None:
        attach = (attach @ attach @ attach).tocsr()
        weld = attach if weld is None else (attach @ weld).tocsr()
    sq = weld.multiply(weld) if weld is not None else None
    w2 = np.ones(n) if sq is None else np.asarray(sq.sum(axis=1)).ravel()
    return weld, attached, w2


def welded(
    D: NDArray[np.float64],
    S: sp.csr_matrix | None,
    attached: NDArray[np.bool_],
    w2: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Displacements D (n, 3) as the seams carry them (S, attached, w2: :func:`seam_operator`):
    a welded or attached vertex moves as the vertices it follows, so the garment stays
    closed. What that leaves an attached vertex short of its own push (an armhole vertex
    on the chord between two torso vertices can be inside where they are not) is handed
    to the vertices it follows, in proportion to its weights on them and scaled by
    1 / sum(w^2) so that it gets all of it back (0 where its own push is 0: the result
    is a continuous function of D).

    Parameters
    ----------
    D : (n, 3) float, displacements of the fold vertices, cm.
    S, attached, w2 : :func:`seam_operator`.

    Returns
    -------
    (n, 3) float64, cm (D itself when S is None).

    Examples
    --------
    A push of 1 cm on one of two welded vertices moves both by half of it:

    >>> W = weld_matrix([((0, 3), (1, 0))], [(3, 4), (3, 4)], np.array([0, 12, 24]))
    >>> D = np.zeros((24, 3))
    >>> D[3] = [1.0, 0, 0]
    >>> welded(D, *seam_operator(W, None, 24))[[3, 12]].tolist()
    [[0.5, 0.0, 0.0], [0.5, 0.0, 0.0]]
    >>> welded(D, None, np.zeros(24, bool), np.ones(24)) is D
    True
    """
    if S is None:
        return D
    W = S @ D
    n = np.sqrt(np.einsum("ij,ij->i", D, D))
    rows = np.flatnonzero((n > 0.0) & attached)
    if len(rows) == 0:
        return W
    u = D[rows] / n[rows, None]
    short = np.maximum(n[rows] - np.einsum("ij,ij->i", W[rows], u), 0.0)
    if not short.any():
        return W
    R = np.zeros_like(D)
    R[rows] = (short / w2[rows])[:, None] * u
    return S @ (D + S.T @ R)


def seam_falloff(
    grid_shapes: Sequence[tuple[int, int]], vertex_offsets: NDArray[np.int64], reach: float
) -> sp.csr_matrix:
    """The fall-off of a seam's displacement into its panel.

    Where a seam moves a panel's border (an armhole row attached to the torso's border
    line, two welded columns averaged), moving the border vertices alone stretches the
    first row of triangles by the whole displacement (a sleeve's cap row over a raised
    arm). ``E @ (S @ V - V)`` gives every vertex of a panel a share of what its nearby
    border vertices are moved by: the mean of their displacements weighted by
    ``(1 - d / reach)^2``, scaled by ``1 - d_min / reach`` (d in refined grid steps, d_min
    that of the nearest border vertex), so the share is the border's own at the border
    and fades to 0 ``reach`` steps inside. Linear in the displacement: a Lipschitz map.

    Parameters
    ----------
    grid_shapes : per panel, its refined (NR, NC) vertex grid; vertex_offsets : (P+1,)
        start of each panel's vertices.
    reach : grid steps (> 0); one buckling patch is ``2 subdiv`` steps.

    Returns
    -------
    (n, n) csr matrix, n = ``vertex_offsets[-1]``; rows sum to at most 1.

    Examples
    --------
    On a 3 x 3 grid with reach 2, the centre vertex (one step from the border) gets half
    of its border's displacement over the eight border vertices (edge neighbours weigh
    (1 - 1/2)^2, corners (1 - sqrt(2)/2)^2); a border vertex gets all of its own:

    >>> E = seam_falloff([(3, 3)], np.array([0, 9]), 2.0)
    >>> round(float(E[4].sum()), 3), round(float(E[0].sum()), 3), E[4].nnz
    (0.5, 1.0, 8)
    """
    if not reach > 0:
        raise ValueError(f"reach must be > 0 grid steps, got {reach!r}")
    n = int(vertex_offsets[-1])
    rows, cols, vals = [], [], []
    for (NR, NC), o in zip(grid_shapes, vertex_offsets[:-1], strict=True):
        I, J = np.divmod(np.arange(NR * NC), NC)
        IJ = np.stack([I, J], axis=1).astype(np.float64)
        border = np.flatnonzero((I == 0) | (I == NR - 1) | (J == 0) | (J == NC - 1))
        # Every (vertex, border vertex) pair closer than reach, a border vertex with itself
        # included (distance 0).
        pairs = cKDTree(IJ).sparse_distance_matrix(
            cKDTree(IJ[border]), reach * (1.0 - 1e-9), output_type="ndarray"
        )
        r, c, d = pairs["i"].astype(np.int64), pairs["j"].astype(np.int64), pairs["v"]
        k = (1.0 - d / reach) ** 2
        ksum = np.bincount(r, k, NR * NC)
        dmin = np.full(NR * NC, np.inf)
        np.minimum.at(dmin, r, d)
        f = np.clip(1.0 - dmin / reach, 0.0, 1.0)
        w = k * f[r] / np.maximum(ksum[r], 1e-300)
        rows.append(o + r)
        cols.append(o + border[c])
        vals.append(w)
    E = sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    )
    E.sort_indices()
    return E
