"""Skin weights of the garment (Sec. 6.2, step 2 of :class:`usdgarment.dress.Dressing`).

Each control point and each fold vertex is bound, in the bind (rest) pose, to the skin
weights of the nearest body surface point of its own body part (:func:`transfer_to_parts`);
the control points' weights are then averaged along the limbs (:func:`spread_along_limbs`)
and across the seams (:func:`blend_across_seams`). Per pose, :func:`blend` gives every
point its linear-blend-skinning transform (what UsdSkel does to the body) and
:func:`inv3_rows` the inverses of their linear parts (step 4 maps fold vertices back to
rest space with them).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from usdgarment.body.body import Body
from usdgarment.body.skinning import transfer_weights

__all__ = [
    "blend",
    "blend_across_seams",
    "inv3_rows",
    "spread_along_limbs",
    "top_weights",
    "transfer_to_parts",
    "weight_matrix",
]


def weight_matrix(idx: NDArray, w: NDArray, n_joints: int) -> sp.csr_matrix:
    """(n, J) sparse skin-weight matrix from k influences per point: idx (n, k) joint
    indices, w (n, k) weights.

    Examples
    --------
    >>> weight_matrix(np.array([[1]]), np.array([[1.0]]), 3).toarray().tolist()
    [[0.0, 1.0, 0.0]]
    """
    n, k = idx.shape
    rows = np.repeat(np.arange(n), k)
    return sp.csr_matrix((w.ravel(), (rows, idx.ravel())), shape=(n, n_joints))


def blend(W: sp.csr_matrix, M: NDArray) -> NDArray[np.float64]:
    """(n, 4, 3) blended affine parts of the skinning matrices M (J, 4, 4) (row-vector
    convention: a point p maps to ``p @ A[:3] + A[3]``) with the weights W (n, J).

    Examples
    --------
    A point weighted half on a still joint and half on one moved 10 cm up moves 5 cm:

    >>> M = np.stack([np.eye(4), np.eye(4)])
    >>> M[1, 3, :3] = [0, 10, 0]
    >>> A = blend(weight_matrix(np.array([[0, 1]]), np.array([[0.5, 0.5]]), 2), M)
    >>> A.shape, (np.array([1.0, 2, 3]) @ A[0, :3] + A[0, 3]).tolist()
    ((1, 4, 3), [1.0, 7.0, 3.0])
    """
    return (W @ M[:, :, :3].reshape(len(M), 12)).reshape(-1, 4, 3)


def inv3_rows(T: NDArray) -> NDArray[np.float64]:
    """Inverses of n 3x3 matrices given as rows (9, n) (row-major entries), by the
    adjugate; (9, n) rows again (contiguous rows: faster than strided (n, 3, 3) slices).

    Examples
    --------
    >>> inv3_rows(2 * np.eye(3).reshape(9, 1)).ravel().tolist()
    [0.5, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.5]
    """
    a, b, c, d, e, f, g, h, i = T[:9]
    A, B, C = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * A + b * B + c * C
    out = np.empty((9, T.shape[1]))
    out[0], out[3], out[6] = A, B, C
    out[1], out[4], out[7] = c * h - b * i, a * i - c * g, b * g - a * h
    out[2], out[5], out[8] = b * f - c * e, c * d - a * f, a * e - b * d
    out /= det
    return out


def top_weights(W: NDArray[np.float64], k: int = 8) -> tuple[NDArray[np.int64], NDArray]:
    """The k largest weights of every row of a dense (n, J) weight matrix, renormalised:
    (n, min(k, J)) joint indices and weights.

    Examples
    --------
    >>> idx, w = top_weights(np.array([[0.1, 0.6, 0.3]]), k=2)
    >>> idx.tolist(), w.round(3).tolist()
    ([[1, 2]], [[0.667, 0.333]])
    """
    k = min(k, W.shape[1])
    idx = np.argsort(-W, axis=1, kind="stable")[:, :k]
    w = np.take_along_axis(W, idx, axis=1)
    w /= w.sum(axis=1, keepdims=True)
    return idx.astype(np.int64), w


def transfer_to_parts(
    body: Body,
    parts: Sequence,
    patterns: Sequence,
    P: NDArray[np.float64],
    offsets: NDArray[np.int64],
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Skin weights of points P (n, 3) cm, pattern i owning rows ``offsets[i]:offsets[i+1]``,
    from the body triangles of each pattern's part (``BodyPart.skin_faces``; a pattern of
    no part, or a part without its own faces, takes the whole body's): (n, 4) joint
    indices and weights (:func:`usdgarment.body.transfer_weights`).

    Examples
    --------
    A body of two parallel triangles, z = 0 skinned to joint 0 and z = 10 to joint 1.
    Two points at z = 4: the first panel has no part and takes the nearer triangle's
    joint; the second's part is skinned to the far triangle only:

    >>> from types import SimpleNamespace as NS
    >>> tri = np.array([[0.0, 0, 0], [4, 0, 0], [0, 4, 0]])
    >>> body = NS(
    ...     points=np.concatenate([tri, tri + [0, 0, 10]]),
    ...     faces=np.array([[0, 1, 2], [3, 4, 5]]),
    ...     joint_indices=np.array([[0], [0], [0], [1], [1], [1]]),
    ...     joint_weights=np.ones((6, 1)),
    ... )
    >>> parts = [NS(panels=[1], skin_faces=np.array([1]))]
    >>> P = np.array([[1.0, 1, 4], [1, 1, 4]])
    >>> idx, w = transfer_to_parts(body, parts, [NS(panel=0), NS(panel=1)], P, np.array([0, 1, 2]))
    >>> idx[:, 0].tolist(), w[:, 0].tolist()
    ([0, 1], [1.0, 1.0])
    """
    idx = np.zeros((len(P), 4), np.int64)
    w = np.zeros((len(P), 4))
    part_of = {p: part for part in parts for p in part.panels}
    groups: dict[int, list[int]] = {}
    for i, pt in enumerate(patterns):
        part = part_of.get(pt.panel)
        groups.setdefault(-1 if part is None else parts.index(part), []).append(i)
    for g, members in sorted(groups.items()):
        rows = np.concatenate([np.arange(offsets[i], offsets[i + 1]) for i in members])
        skin = None if g < 0 else parts[g].skin_faces
        F = body.faces if skin is None else body.faces[skin]
        idx[rows], w[rows] = transfer_weights(
            P[rows], body.points, F, body.joint_indices, body.joint_weights
        )
    return idx, w


def spread_along_limbs(
    idx: NDArray[np.int64],
    w: NDArray[np.float64],
    n_joints: int,
    rest_controls: Sequence[NDArray],
    part_names: Sequence[str],
    control_offsets: NDArray[np.int64],
    sigma: float,
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Step 2's ``bend_spread``: on arm and leg panels, every control point's skin weights
    become the Gaussian-weighted mean (``sigma`` cm of rest arc length along its control
    column) of its column's, so a loose sleeve bends over a length of the order of its
    width; the 8 largest kept, renormalised (:func:`top_weights`).

    Parameters
    ----------
    idx, w : (Nc, k) the control points' joint indices and weights.
    rest_controls : per panel, its (nr, nc, 3) control points at rest (cm).
    part_names : per panel, its body part's name (``"arm..."`` and ``"leg..."`` spread).
    control_offsets : (P+1,) start of each panel's control points (row-major grids).
    n_joints : J; sigma : cm.

    Returns
    -------
    (Nc, min(8, J)) joint indices and weights, rows summing to 1.

    Examples
    --------
    A sleeve's control column of three points 1 cm apart, the top one on joint 1: with
    sigma 1 cm the change of joint spreads along the column (a torso panel keeps its):

    >>> R = np.zeros((3, 1, 3))
    >>> R[:, 0, 1] = [0, 1, 2]
    >>> idx, w = np.array([[0], [0], [1]]), np.ones((3, 1))
    >>> i, ww = spread_along_limbs(idx, w, 2, [R], ["arm_l"], np.array([0, 3]), 1.0)
    >>> weight_matrix(i, ww, 2).toarray().round(2).tolist()
    [[0.92, 0.08], [0.73, 0.27], [0.43, 0.57]]
    >>> i, ww = spread_along_limbs(idx, w, 2, [R], ["torso"], np.array([0, 3]), 1.0)
    >>> weight_matrix(i, ww, 2).toarray().round(2).tolist()
    [[1.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
    """
    W = weight_matrix(idx, w, n_joints).toarray()
    J = n_joints
    for i, (R, part) in enumerate(zip(rest_controls, part_names, strict=True)):
        if not part.startswith(("arm", "leg")):
            continue
        nr, nc = R.shape[:2]
        o = control_offsets[i]
        G = W[o : o + nr * nc].reshape(nr, nc, J)
        seg = np.linalg.norm(np.diff(R, axis=0), axis=2)
        s = np.concatenate([np.zeros((1, nc)), np.cumsum(seg, axis=0)])
        d = (s[:, None, :] - s[None, :, :]) / sigma  # (nr, nr, nc)
        K = np.exp(-0.5 * d * d)
        K /= K.sum(axis=1, keepdims=True)
        W[o : o + nr * nc] = np.einsum("ijc,jcq->icq", K, G).reshape(-1, J)
    return top_weights(W)


def blend_across_seams(
    idx: NDArray[np.int64],
    w: NDArray[np.float64],
    n_joints: int,
    a: NDArray[np.int64],
    b: NDArray[np.int64],
    steps: int,
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Step 2's skin weights made continuous across the seams: ``steps`` rounds of
    averaging every control point's weights (idx, w: (Nc, k)) with the mean of its
    neighbours in the graph of edges ``a[e] - b[e]`` (grid edges, seams, border nodes
    held by another panel: step 2b's constraints), so that an armhole's two sides
    (torso and sleeve) move with one blended transform and the cloth between does not
    tear into blades as the arm rises; the 8 largest kept, renormalised.

    Parameters
    ----------
    idx, w : (Nc, k) the control points' joint indices and weights; n_joints : J.
    a, b : (E,) int, the edges' ends; steps : rounds of averaging (>= 0).

    Returns
    -------
    (Nc, min(8, J)) joint indices and weights, rows summing to 1.

    Examples
    --------
    Two points across a seam, one on joint 0, the other on joint 1, meet half way:

    >>> i, w = blend_across_seams(np.array([[0], [1]]), np.ones((2, 1)), 2, np.array([0]),
    ...                           np.array([1]), 1)
    >>> weight_matrix(i, w, 2).toarray().round(3).tolist()
    [[0.5, 0.5], [0.5, 0.5]]
    """
    W = weight_matrix(idx, w, n_joints).toarray()
    n = len(W)
    A = sp.csr_matrix((np.ones(2 * len(a)), (np.r_[a, b], np.r_[b, a])), shape=(n, n))
    deg = np.maximum(np.asarray(A.sum(axis=1)).ravel(), 1.0)
    avg = (sp.diags(0.5 / deg) @ A).tocsr()
    for _ in range(steps):
        W = 0.5 * W + avg @ W
    return top_weights(W)
