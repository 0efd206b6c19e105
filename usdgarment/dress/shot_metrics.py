"""Measures of a posed garment over a shot: continuity in time, stretch against the pattern.

What a film pipeline asks of baked folds (paper Sec. 6.2 gives the folds for one pose; a
shot strings many together):

- :func:`frame_steps`: how far each fold vertex moves from one frame to the next beyond
  the motion of the body point it lies over (a fold that pops shows as a large step
  while the body under it barely moves). The body points are fixed once, on the rest
  pose (:func:`body_anchors`), and posed with the body (:func:`anchor_points`).
- :func:`area_ratios`: per panel, 3D area of the posed fold mesh over its pattern area
  (cloth neither stretches nor shrinks much: 0.95-1.05).
- :func:`edge_ratios`: per triangle edge, posed 3D length over its length on the pattern
  (a thread longer than 1.1 times its pattern length is stretched cloth; a triangle
  whose longest edge is 3 times its pattern length is a "blade").

All take and return numpy arrays, in cm; none reads USD.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usdgarment.geometry import signed_areas, triangle_areas, validate_faces, validate_points

__all__ = [
    "anchor_points",
    "area_ratios",
    "body_anchors",
    "fold_anchors",
    "edge_ratios",
    "frame_steps",
    "step_summary",
]


def _frames(P: ArrayLike, name: str) -> NDArray[np.float64]:
    """``P`` as a finite (T,k,3) float64 array of T frames of k points."""
    A = np.asarray(P, dtype=np.float64)
    if A.ndim != 3 or A.shape[-1] != 3:
        raise ValueError(f"{name} must be a (T,k,3) array of frames, got shape {A.shape}")
    validate_points(A.reshape(-1, 3), name)
    return A


def body_anchors(
    points: ArrayLike,
    body_V: ArrayLike,
    body_F: ArrayLike,
    *,
    groups: Sequence[tuple[ArrayLike, ArrayLike]] | None = None,
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """The body point each garment point lies over: its closest point on the body mesh.

    Parameters
    ----------
    points : (k,3) float, garment points (cm), e.g. the rest-pose fold mesh.
    body_V : (n,3) float, the body's points in the same pose (cm).
    body_F : (m,3) int, the body's triangles.
    groups : optional (point indices, body triangle indices) pairs: those points look for
        their closest point on those triangles only (a sleeve on the arm, not on the
        torso it hangs beside at rest); the other points on all triangles.

    Returns
    -------
    (tri, bary): (k,) int64 the closest triangle of each point (an index into body_F),
    (k,3) float64 the barycentric coordinates of the closest point in it (non-negative,
    summing to 1).

    Examples
    --------
    >>> BV = np.array([[0.0, 0, 0], [4, 0, 0], [0, 4, 0]])
    >>> BF = np.array([[0, 1, 2]])
    >>> tri, bary = body_anchors([[1.0, 1, 2], [3, 0, -1]], BV, BF)
    >>> tri.tolist(), bary.round(3).tolist()
    ([0, 0], [[0.5, 0.25, 0.25], [0.25, 0.75, 0.0]])
    """
    import igl

    P = validate_points(points, "points")
    B = validate_points(body_V, "body_V")
    F = validate_faces(body_F, len(B), "body_F")
    tri = np.zeros(len(P), np.int64)
    C = np.zeros_like(P)
    rest = np.ones(len(P), bool)
    for rows, faces in groups or ():
        r = np.asarray(rows, np.int64)
        f = np.asarray(faces, np.int64)
        if len(r) == 0:
            continue
        if len(f) == 0 or f.min() < 0 or f.max() >= len(F):
            raise ValueError("groups: triangle indices must be non-empty and index body_F")
        _, t, c = igl.point_mesh_squared_distance(P[r], B, np.ascontiguousarray(F[f]))
        tri[r] = f[np.asarray(t, np.int64).ravel()]
        C[r] = c
        rest[r] = False
    if rest.any():
        r = np.flatnonzero(rest)
        _, t, c = igl.point_mesh_squared_distance(P[r], B, F)
        tri[r] = np.asarray(t, np.int64).ravel()
        C[r] = c
    A, Bp, Cp = (B[F[tri, i]] for i in range(3))
    # Barycentric coordinates of C in its triangle (least squares on the two edges).
    e1, e2, d = Bp - A, Cp - A, np.asarray(C) - A
    d11 = np.einsum("ij,ij->i", e1, e1)
    d12 = np.einsum("ij,ij->i", e1, e2)
    d22 = np.einsum("ij,ij->i", e2, e2)
    r1 = np.einsum("ij,ij->i", d, e1)
    r2 = np.einsum("ij,ij->i", d, e2)
    det = d11 * d22 - d12 * d12
    det = np.where(np.abs(det) > 1e-300, det, 1.0)
    v = (d22 * r1 - d12 * r2) / det
    w = (d11 * r2 - d12 * r1) / det
    bary = np.clip(np.stack([1.0 - v - w, v, w], axis=1), 0.0, 1.0)
    bary /= np.maximum(bary.sum(axis=1, keepdims=True), 1e-300)
    return tri, bary


def fold_anchors(dressing) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """:func:`body_anchors` of a :class:`usdgarment.dress.Dressing`'s fold vertices at
    rest (``rest_points``), each panel's on the body triangles its part is skinned to
    (``BodyPart.skin_faces``): the body point under a fold vertex is on its own limb.

    Parameters
    ----------
    dressing : a :class:`usdgarment.dress.Dressing` (``rest_points``, ``body``, ``parts``,
        ``patterns``, ``vertex_offsets`` are read).

    Returns
    -------
    (tri, bary) as :func:`body_anchors`, one row per fold vertex.

    Examples
    --------
    A stand-in with one panel and no body part falls back to all body triangles:

    >>> from types import SimpleNamespace as NS
    >>> body = NS(points=np.array([[0.0, 0, 0], [4, 0, 0], [0, 4, 0]]), faces=[[0, 1, 2]])
    >>> d = NS(body=body, parts=[], patterns=[NS(panel="front")], vertex_offsets=[0, 1],
    ...        rest_points=np.array([[1.0, 1, 3]]))
    >>> tri, bary = fold_anchors(d)
    >>> tri.tolist(), bary.round(3).tolist()
    ([0], [[0.5, 0.25, 0.25]])"""
    body = dressing.body
    part_of = {p: part for part in dressing.parts for p in part.panels}
    groups = []
    for i, pt in enumerate(dressing.patterns):
        part = part_of.get(pt.panel)
        if part is not None and part.skin_faces is not None:
            o = dressing.vertex_offsets
            groups.append((np.arange(o[i], o[i + 1]), part.skin_faces))
    return body_anchors(dressing.rest_points, body.points, body.faces, groups=groups)


def anchor_points(
    body_V: ArrayLike, body_F: ArrayLike, tri: ArrayLike, bary: ArrayLike
) -> NDArray[np.float64]:
    """The anchors of :func:`body_anchors` on a posed body.

    Parameters
    ----------
    body_V : (n,3) or (T,n,3) float, the posed body points (one pose or T poses), cm.
    body_F : (m,3) int, the body's triangles.
    tri, bary : from :func:`body_anchors`.

    Returns
    -------
    (k,3) or (T,k,3) float64, cm.

    Examples
    --------
    The anchors follow the triangle when it moves (here 5 cm up, then 3 poses in x):

    >>> BV = np.array([[0.0, 0, 0], [4, 0, 0], [0, 4, 0]])
    >>> BF = np.array([[0, 1, 2]])
    >>> tri, bary = body_anchors([[1.0, 1, 2]], BV, BF)
    >>> anchor_points(BV + [0, 0, 5], BF, tri, bary).round(3).tolist()
    [[1.0, 1.0, 5.0]]
    >>> anchor_points(np.stack([BV, BV + [1, 0, 0], BV + [2, 0, 0]]), BF, tri, bary).shape
    (3, 1, 3)
    """
    B = np.asarray(body_V, dtype=np.float64)
    if B.ndim not in (2, 3) or B.shape[-1] != 3:
        raise ValueError(f"body_V must be an (n,3) or (T,n,3) array, got shape {B.shape}")
    F = validate_faces(body_F, B.shape[-2], "body_F")
    t = np.asarray(tri, np.int64)
    w = np.asarray(bary, np.float64)
    if t.ndim != 1 or w.shape != (len(t), 3):
        raise ValueError(f"tri must be (k,) and bary (k,3), got {t.shape} and {w.shape}")
    corners = B[..., F[t], :]  # (..., k, 3 corners, 3)
    return np.einsum("...kcj,kc->...kj", corners, w)


def frame_steps(folds: ArrayLike, anchors: ArrayLike) -> NDArray[np.float64]:
    """Per frame pair and vertex, the length of the fold vertex's step beyond its body
    point's: ``|(V[t+1] - V[t]) - (B[t+1] - B[t])|`` (cm).

    Parameters
    ----------
    folds : (T,k,3) float, the posed fold mesh of T consecutive frames, cm.
    anchors : (T,k,3) float, the body point under each fold vertex in the same frames
        (:func:`anchor_points`), cm.

    Returns
    -------
    (T-1,k) float64, cm. A garment that is a Lipschitz function of the pose has steps
    that halve when the shot is sampled twice as finely.

    Examples
    --------
    Three frames of two vertices over a body sliding 1 cm a frame in x; the second vertex
    also slides 0.5 cm a frame in y:

    >>> B = np.array([[[t, 0.0, 0], [t, 1, 0]] for t in range(3)])
    >>> V = B + np.array([[[0, 0, 1.0], [0, 0.5 * t, 1]] for t in range(3)])
    >>> frame_steps(V, B).round(3).tolist()
    [[0.0, 0.5], [0.0, 0.5]]
    """
    V = _frames(folds, "folds")
    B = _frames(anchors, "anchors")
    if V.shape != B.shape or len(V) < 2:
        raise ValueError(
            f"folds and anchors must be the same (T>=2,k,3), got {V.shape}, {B.shape}"
        )
    D = np.diff(V, axis=0) - np.diff(B, axis=0)
    return np.sqrt(np.einsum("tkj,tkj->tk", D, D))


def step_summary(steps: ArrayLike, q: float = 99.0) -> dict[str, float]:
    """``max_cm`` (over all vertices and frame pairs), ``p<q>_cm`` (the largest, over frame
    pairs, of the q-th percentile over vertices), and the frame pair index of the maximum
    (``worst_pair``) of a :func:`frame_steps` array.

    Examples
    --------
    >>> step_summary([[0.0, 0.5], [0.0, 2.0]], q=50)
    {'max_cm': 2.0, 'p50_cm': 1.0, 'worst_pair': 1}"""
    S = np.asarray(steps, dtype=np.float64)
    if S.ndim != 2 or S.size == 0:
        raise ValueError(f"steps must be a non-empty (T-1,k) array, got shape {S.shape}")
    per_pair = np.percentile(S, q, axis=1)
    return {
        "max_cm": float(S.max()),
        f"p{q:g}_cm": float(per_pair.max()),
        "worst_pair": int(np.argmax(S.max(axis=1))),
    }


def area_ratios(
    V: ArrayLike, F: ArrayLike, UV: ArrayLike, panel_of_face: ArrayLike
) -> NDArray[np.float64]:
    """Per panel, the 3D area of the mesh over its area in the pattern.

    Parameters
    ----------
    V : (n,3) float, posed points (cm), e.g. ``Dressing.pose(k)``.
    F : (m,3) int, triangles (``Dressing.faces``).
    UV : (n,2) float, pattern coordinates (cm) per vertex (``Dressing.pattern_uv``).
    panel_of_face : (m,) int, panel id per triangle (``Dressing.panel_of_face``).

    Returns
    -------
    (P,) float64, one ratio per panel id in ``np.unique(panel_of_face)`` order (1: the
    panel has its pattern's area; above 1 stretched, below 1 shrunk).

    Examples
    --------
    A unit square pattern in two triangles, one panel per triangle, the posed square
    stretched 1.5 times in x:

    >>> UV = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]])
    >>> F = np.array([[0, 1, 2], [0, 2, 3]])
    >>> V = np.c_[UV * [1.5, 1.0], np.zeros(4)]
    >>> area_ratios(V, F, UV, [0, 1]).tolist()
    [1.5, 1.5]
    """
    X = validate_points(V, "V")
    T = validate_faces(F, len(X), "F")
    U = np.asarray(UV, dtype=np.float64)
    if U.shape != (len(X), 2) or not np.isfinite(U).all():
        raise ValueError(f"UV must be a finite ({len(X)},2) array, got shape {U.shape}")
    pid = np.asarray(panel_of_face)
    if pid.shape != (len(T),):
        raise ValueError(f"panel_of_face must have shape ({len(T)},), got {pid.shape}")
    ids, inv = np.unique(pid, return_inverse=True)
    a3 = np.bincount(inv, triangle_areas(X, T), len(ids))
    a2 = np.bincount(inv, np.abs(signed_areas(T, U)), len(ids))
    return a3 / np.maximum(a2, 1e-300)


def edge_ratios(V: ArrayLike, F: ArrayLike, UV: ArrayLike) -> NDArray[np.float64]:
    """Per triangle edge, posed 3D length over pattern length.

    Parameters
    ----------
    V : (n,3) float, posed points (cm); F : (m,3) int triangles; UV : (n,2) float pattern
    coordinates (cm) per vertex (the vertices of one triangle lie on one pattern).

    Returns
    -------
    (m,3) float64: column e is the edge from corner e to corner e + 1 (mod 3). The row
    maximum is the triangle's longest edge in pattern units (a blade: above 3).

    Examples
    --------
    The same square stretched 1.5 times in x: the x edge 1.5, the y edge 1, the diagonal
    sqrt(3.25 / 2):

    >>> UV = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]])
    >>> V = np.c_[UV * [1.5, 1.0], np.zeros(4)]
    >>> edge_ratios(V, [[0, 1, 2]], UV).round(3).tolist()
    [[1.5, 1.0, 1.275]]
    """
    X = validate_points(V, "V")
    T = validate_faces(F, len(X), "F")
    U = np.asarray(UV, dtype=np.float64)
    if U.shape != (len(X), 2) or not np.isfinite(U).all():
        raise ValueError(f"UV must be a finite ({len(X)},2) array, got shape {U.shape}")
    nxt = T[:, [1, 2, 0]]
    l3 = np.linalg.norm(X[nxt] - X[T], axis=2)
    l2 = np.linalg.norm(U[nxt] - U[T], axis=2)
    return l3 / np.maximum(l2, 1e-12)
