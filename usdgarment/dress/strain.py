"""Strain limiting of the skinned control mesh (Sec. 5.2, 6.2: cloth keeps its threads;
step 2b of :class:`usdgarment.dress.Dressing`).

:func:`strain_constraints` gathers, once per garment, the pairs of control points whose
distance is limited: every control-grid edge (a thread of the weave; shear stays free, as
in woven cloth) to ``stretch_limit`` times its pattern length, the two columns of a seam
together, and a border node held by an earlier panel's border no farther from it than at
rest. Per pose :func:`limit_strain` runs a few local / global steps (projective dynamics):
each stretched constraint's vector shortened to its limit (compressed ones keep theirs,
so compressed cloth still buckles), then one sparse solve, factorised once, for the
nearest points, lightly pulled (``ANCHOR``) towards the skinned ones; the caller's push
out of the body follows the last ``PUSH_STEPS`` of them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from usdgarment.dress.seams import SEAM_REACH, torso_first

__all__ = ["ANCHOR", "PUSH_STEPS", "StrainConstraints", "limit_strain", "strain_constraints"]

# Weight of the pull towards the skinned control points against one constraint. Small:
# where skinning would stretch the cloth, the cloth slides instead. The pull of a whole
# sleeve (hundreds of points) is held by the few constraints across its armhole, so
# each of those is stretched by about ANCHOR times the sleeve's points times how far
# they slid.
ANCHOR = 0.0002
# The push out of the body follows only the last PUSH_STEPS local / global steps: an
# earlier push, along the field gradient at each point's rest place, undoes the sliding
# that the next steps would make; too few pushes leave cloth inside the body where the
# last steps pull it in (a squatting skirt's hem into the thighs).
PUSH_STEPS = 3


class StrainConstraints(NamedTuple):
    """Step 2b's constraints: ``|X[a[e]] - X[b[e]]| <= limit[e]`` for E constraints on
    n control points; ``inc`` (n, E) their signed incidence, ``matrix`` (n, n) csc the
    global step's ``inc inc^T + ANCHOR I``.

    Examples
    --------
    One 3 x 3 grid of 2 cm cells: its 12 threads may stretch to 2.2 cm:

    >>> from types import SimpleNamespace as NS
    >>> u, v = np.meshgrid([0.0, 2, 4], [0.0, 2, 4])
    >>> uv = np.stack([u, v], axis=-1)
    >>> C0 = np.c_[uv.reshape(-1, 2), np.zeros(9)]
    >>> grid = NS(shape=(3, 3), uv=uv, part="torso")
    >>> K = strain_constraints(C0, [grid], [NS(name="front")], np.array([0, 9]), [], 0.5, 1.1)
    >>> len(K.a), float(K.limit.max()), K.inc.shape, K.matrix.shape
    (12, 2.2, (9, 12), (9, 9))
    """

    a: NDArray[np.int64]
    b: NDArray[np.int64]
    limit: NDArray[np.float64]
    inc: sp.csr_matrix
    matrix: sp.csc_matrix


def strain_constraints(
    C0: NDArray[np.float64],
    grids: Sequence,
    patterns: Sequence,
    control_offsets: NDArray[np.int64],
    pairs: Sequence[tuple[tuple[int, int], tuple[int, int]]],
    weld_tol: float,
    stretch_limit: float,
) -> StrainConstraints:
    """Step 2b's constraints on the control points.

    Parameters
    ----------
    C0 : (n, 3) control points at rest after the rest push-out, cm.
    grids : per panel, its ``ControlGrid`` (``shape``, ``uv`` (nr, nc, 2) cm, ``part``).
    patterns : per panel, its ``Pattern`` (``name``, ``border_partner``).
    control_offsets : (P+1,) start of each panel's control points (row-major grids).
    pairs : the welded columns (:func:`usdgarment.dress.seams.seam_pairs`).
    weld_tol : cm; a border node is held by an earlier panel's border node within
        ``SEAM_REACH * 2 * weld_tol`` of it at rest.
    stretch_limit : times the pattern length (or the rest length, where the rest
        push-out already made the edge longer) a grid edge may reach.

    Returns
    -------
    :class:`StrainConstraints` over the n = ``len(C0)`` control points.

    Examples
    --------
    One panel, no seam: a constraint per grid edge, limited to 1.1 times its length:

    >>> from types import SimpleNamespace as NS
    >>> u, v = np.meshgrid([0.0, 2, 4], [0.0, 2, 4])
    >>> uv = np.stack([u, v], axis=-1)
    >>> C0 = np.c_[uv.reshape(-1, 2), np.zeros(9)]
    >>> grid = NS(shape=(3, 3), uv=uv, part="torso")
    >>> K = strain_constraints(C0, [grid], [NS(name="front")], np.array([0, 9]), [], 0.5, 1.1)
    >>> sorted(set(K.limit.round(3).tolist()))
    [2.2]
    """
    a_list, b_list, lim = [], [], []
    grid_idx = []
    for i, g in enumerate(grids):
        nr, nc = g.shape
        ids = control_offsets[i] + np.arange(nr * nc).reshape(nr, nc)
        grid_idx.append(ids)
        uv = g.uv
        for sa, sb in (
            ((slice(None), slice(0, -1)), (slice(None), slice(1, None))),
            ((slice(0, -1), slice(None)), (slice(1, None), slice(None))),
        ):
            a, b = ids[sa].ravel(), ids[sb].ravel()
            l_uv = np.linalg.norm(uv[sa] - uv[sb], axis=-1).ravel()
            l_0 = np.linalg.norm(C0[a] - C0[b], axis=1)
            a_list.append(a)
            b_list.append(b)
            lim.append(stretch_limit * np.maximum(l_uv, l_0))
    held = set()
    for (p, c), (q, d) in pairs:
        a, b = grid_idx[p][:, c], grid_idx[q][:, d]
        a_list.append(a)
        b_list.append(b)
        lim.append(np.zeros(len(a)))
        held.update(a.tolist())
        held.update(b.tolist())
    order = torso_first([g.part for g in grids])
    name_of = [pt.name for pt in patterns]

    def border(i):
        ids = grid_idx[i]
        return np.unique(np.concatenate([ids[0], ids[-1], ids[:, 0], ids[:, -1]]))

    for pos, i in enumerate(order[1:], start=1):
        q = np.array([v for v in border(i) if v not in held], np.int64)
        if len(q) == 0:
            continue
        o = control_offsets[i]
        uvq = grids[i].uv.reshape(-1, 2)[q - o]
        partner = patterns[i].border_partner(uvq)
        for j in order[:pos]:
            qq = q[partner == name_of[j]]
            if len(qq) == 0:
                continue
            t = border(j)
            D = np.linalg.norm(C0[qq][:, None] - C0[t][None], axis=2)
            k = np.argmin(D, axis=1)
            dist = D[np.arange(len(qq)), k]
            near = dist < SEAM_REACH * 2.0 * weld_tol
            a_list.append(qq[near])
            b_list.append(t[k[near]])
            lim.append(dist[near])
    a = np.concatenate(a_list).astype(np.int64)
    b = np.concatenate(b_list).astype(np.int64)
    n = len(C0)
    E = len(a)
    ends = np.concatenate([a, b])
    signs = np.concatenate([np.ones(E), -np.ones(E)])
    inc = sp.csr_matrix((signs, (ends, np.tile(np.arange(E), 2))), shape=(n, E))
    matrix = (inc @ inc.T + ANCHOR * sp.identity(n)).tocsc()
    return StrainConstraints(a, b, np.concatenate(lim), inc, matrix)


def limit_strain(
    C: NDArray[np.float64],
    L: NDArray[np.float64],
    t: NDArray[np.float64],
    Linv: NDArray[np.float64],
    constraints: StrainConstraints,
    solve: Callable[[NDArray], NDArray],
    iterations: int,
    push: Callable[[NDArray], NDArray],
) -> NDArray[np.float64]:
    """Step 2b, strain limiting coupled with the collisions: ``iterations`` local / global
    steps (projective dynamics).

    Parameters
    ----------
    C : (n, 3) skinned control points, cm.
    L, t, Linv : (n, 3, 3), (n, 3), (n, 3, 3) each point's blended skinning transform
        (row vectors: ``p @ L + t``) and the inverse of its linear part.
    constraints : :func:`strain_constraints`; solve : the factorised
        ``constraints.matrix`` (``splu(...).solve``).
    push : (n, 3) rest-space points -> (n, 3) rest-space push-out displacements (the
        collisions' smooth ramp along the field gradient).

    Local: every constraint's current vector, shortened to its limit where it is longer.
    Global: the points nearest to those vectors, pulled lightly (``ANCHOR``) towards C.
    After each of the last ``PUSH_STEPS`` steps, the push out of the body, in rest space
    through each point's own transform. A fixed number of Lipschitz maps: the result is
    a Lipschitz function of the pose, with no threshold that switches.

    Returns
    -------
    (n, 3) float64, the strain-limited control points, cm.

    Examples
    --------
    A 3 x 3 grid of 2 cm cells skinned to twice its width (identity transforms, no push)
    is pulled back to about the limit, 1.1 times its threads' length; a compressed one
    is left as it is:

    >>> from scipy.sparse.linalg import splu
    >>> from types import SimpleNamespace as NS
    >>> u, v = np.meshgrid([0.0, 2, 4], [0.0, 2, 4])
    >>> uv = np.stack([u, v], axis=-1)
    >>> C0 = np.c_[uv.reshape(-1, 2), np.zeros(9)]
    >>> grid = NS(shape=(3, 3), uv=uv, part="torso")
    >>> K = strain_constraints(C0, [grid], [NS(name="front")], np.array([0, 9]), [], 0.5, 1.1)
    >>> L, t = np.tile(np.eye(3), (9, 1, 1)), np.zeros((9, 3))
    >>> solve, no_push = splu(K.matrix).solve, np.zeros_like
    >>> X = limit_strain(C0 * [2, 1, 1], L, t, L, K, solve, 20, no_push)
    >>> round(float(np.linalg.norm(X[K.a] - X[K.b], axis=1).max() / 2), 2)
    1.1
    >>> X = limit_strain(C0 * [0.8, 1, 1], L, t, L, K, solve, 5, no_push)
    >>> bool(np.allclose(X, C0 * [0.8, 1, 1]))
    True
    """
    a, b, lim, inc = constraints.a, constraints.b, constraints.limit, constraints.inc
    anchor = ANCHOR * C
    X = C
    for step in range(iterations):
        d = X[a] - X[b]
        ln = np.sqrt(np.einsum("ij,ij->i", d, d))
        r = d * np.minimum(1.0, lim / np.maximum(ln, 1e-12))[:, None]
        X = solve(inc @ r + anchor)
        if step >= iterations - PUSH_STEPS:
            q = np.einsum("nj,nji->ni", X - t, Linv)
            X = X + np.einsum("nj,nji->ni", push(q), L)
    return X
