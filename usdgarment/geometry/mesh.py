"""Triangle meshes as arrays: input validation, edges, areas and corner angles.

A mesh is ``V`` (n,d) float64 points (cm in 3D; any unit for a pattern in 2D) and ``F``
(m,3) int64 vertex indices. Every stage validates its inputs with :func:`validate_mesh`
(the options say what a stage needs beyond shapes and index range: distinct corners for
the developable approximation (Sec. 4.1) and the flattening (Sec. 4.4), no degenerate
triangle for the developable approximation, every vertex used for the flattening), so
the same fault raises the same ``ValueError``, naming the argument first, everywhere.
Plain numpy in and out.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "corner_angles",
    "degenerate_faces",
    "edge_keys",
    "face_edges",
    "face_normals",
    "signed_areas",
    "triangle_areas",
    "validate_faces",
    "validate_mesh",
    "validate_points",
]

#: A triangle whose doubled area is at most this fraction of its longest edge squared is
#: degenerate (:func:`degenerate_faces`).
DEGENERATE = 1e-12


def validate_points(P: ArrayLike, name: str = "P", dim: int = 3) -> NDArray[np.float64]:
    """``P`` as a finite (k,dim) float64 array; ``ValueError`` starting with ``name`` if not.

    Example
    -------
    >>> validate_points([[0, 1, 2]]).dtype
    dtype('float64')
    >>> validate_points([[0.0, 1.0]], "UV", dim=3)
    Traceback (most recent call last):
    ...
    ValueError: UV must be a (k,3) array of points, got shape (1, 2)
    """
    P = np.asarray(P, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != dim:
        raise ValueError(f"{name} must be a (k,{dim}) array of points, got shape {P.shape}")
    if not np.isfinite(P).all():
        raise ValueError(f"{name} holds NaN or infinite coordinates")
    return P


def validate_faces(
    F: ArrayLike, n: int | None = None, name: str = "F", *, integral_floats: bool = False
) -> NDArray[np.int64]:
    """``F`` as a non-empty (m,3) int64 array of indices into ``n`` vertices (any count when
    ``n`` is None); ``ValueError`` starting with ``name`` if not.

    Parameters
    ----------
    F : (m,3) vertex indices of the triangles.
    n : number of vertices, or None to check only that the indices are not negative.
    name : the argument's name for the messages.
    integral_floats : accept a float array holding whole numbers (a mesh read from a
        format that stores indices as floats); otherwise the dtype must be an integer one.

    Example
    -------
    >>> validate_faces([[0, 1, 2]], 3).tolist()
    [[0, 1, 2]]
    >>> validate_faces([[0, 1, 3]], 3)
    Traceback (most recent call last):
    ...
    ValueError: F indexes vertices outside [0, 3): range [0, 3]
    """
    F_in = np.asarray(F)
    if F_in.ndim != 2 or F_in.shape[1] != 3 or len(F_in) == 0:
        raise ValueError(
            f"{name} must be a non-empty (m,3) array of vertex indices, got shape {F_in.shape}"
        )
    if not np.issubdtype(F_in.dtype, np.integer):
        whole = (
            integral_floats
            and np.issubdtype(F_in.dtype, np.floating)
            and bool(np.all(np.isfinite(F_in)))
            and bool(np.all(F_in == np.round(F_in)))
        )
        if not whole:
            raise ValueError(f"{name} must hold integer vertex indices, got dtype {F_in.dtype}")
    F_out = F_in.astype(np.int64)
    lo, hi = int(F_out.min()), int(F_out.max())
    if lo < 0 or (n is not None and hi >= n):
        bound = "" if n is None else f"{n}"
        raise ValueError(f"{name} indexes vertices outside [0, {bound}): range [{lo}, {hi}]")
    return F_out


def validate_mesh(
    V: ArrayLike,
    F: ArrayLike,
    *,
    dim: int = 3,
    integral_floats: bool = False,
    distinct: bool = False,
    nondegenerate: bool = False,
    all_used: bool = False,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Coerce and check the mesh ``(V, F)``; ``ValueError`` starting with ``V`` or ``F``.

    Always checked: ``V`` a finite (n,dim) array, ``F`` a non-empty (m,3) integer array
    indexing ``V``. The options add:

    - ``integral_floats``: ``F`` may be a float array of whole numbers;
    - ``distinct``: no triangle repeats a vertex;
    - ``nondegenerate``: no triangle has a negligible area (:func:`degenerate_faces`);
    - ``all_used``: every vertex belongs to a triangle.

    Returns
    -------
    ``(V (n,dim) float64, F (m,3) int64)``.

    Example
    -------
    >>> V, F = validate_mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    >>> V.dtype, F.dtype
    (dtype('float64'), dtype('int64'))
    >>> validate_mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 1]], distinct=True)
    Traceback (most recent call last):
    ...
    ValueError: F has a triangle that repeats a vertex
    """
    V = validate_points(V, "V", dim)
    F = validate_faces(F, len(V), "F", integral_floats=integral_floats)
    if distinct and np.any((F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 2] == F[:, 0])):
        raise ValueError("F has a triangle that repeats a vertex")
    if nondegenerate:
        bad = degenerate_faces(V, F)
        if len(bad):
            raise ValueError(
                f"F has {len(bad)} degenerate (zero-area) triangles, e.g. face {bad[0]}"
            )
    if all_used:
        used = np.zeros(len(V), bool)
        used[F.ravel()] = True
        if not used.all():
            raise ValueError(f"V has {np.count_nonzero(~used)} vertices that F does not use")
    return V, F


def degenerate_faces(
    V: NDArray[np.float64], F: NDArray[np.int64], tolerance: float = DEGENERATE
) -> NDArray[np.int64]:
    """Indices (k,) of the triangles whose doubled area is at most ``tolerance`` times their
    longest edge squared (scale free; 2D or 3D points).

    Example
    -------
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]])
    >>> degenerate_faces(V, np.array([[0, 1, 3], [0, 1, 2]])).tolist()
    [1]
    """
    P = V[F]
    if P.shape[2] == 2:
        P = np.concatenate([P, np.zeros(P.shape[:2] + (1,))], axis=2)
    e = P[:, [1, 2, 0]] - P
    area2 = np.linalg.norm(np.cross(e[:, 0], -e[:, 2]), axis=1)
    longest2 = np.max(np.einsum("mki,mki->mk", e, e), axis=1)
    return np.flatnonzero(~(area2 > tolerance * longest2))


def face_edges(F: NDArray[np.int64]) -> NDArray[np.int64]:
    """(m,3,2) directed edges of the triangles: edge ``k`` of triangle ``t`` runs from
    ``F[t, k]`` to ``F[t, (k + 1) % 3]`` (reshape to (3m,2) for a list of half-edges).

    Example
    -------
    >>> face_edges(np.array([[0, 1, 2]])).tolist()
    [[[0, 1], [1, 2], [2, 0]]]
    """
    F = np.asarray(F)
    return np.stack([F, F[:, [1, 2, 0]]], axis=-1)


def face_normals(V: NDArray[np.float64], F: NDArray[np.int64]) -> NDArray[np.float64]:
    """(m,3) unit normals of the triangles of ``F`` over the 3D points ``V`` (right-hand rule
    on the vertex order: counter-clockwise seen from the normal's side).

    Example
    -------
    >>> face_normals(np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]]))
    array([[0., 0., 1.]])
    """
    P = V[F]
    c = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    return c / np.linalg.norm(c, axis=1, keepdims=True)


def edge_keys(E: NDArray[np.int64], n: int) -> NDArray[np.int64]:
    """One integer per undirected edge: ``min * n + max`` of the vertex pairs ``E`` (...,2)
    over ``n`` vertices, shape ``E.shape[:-1]``; the same key for both directions.

    Example
    -------
    >>> edge_keys(np.array([[2, 0], [0, 2], [1, 2]]), 3).tolist()
    [2, 2, 5]
    >>> edge_keys(face_edges(np.array([[0, 1, 2]])), 3).tolist()
    [[1, 5, 2]]
    """
    E = np.asarray(E)
    a, b = E[..., 0], E[..., 1]
    return np.minimum(a, b) * n + np.maximum(a, b)


def signed_areas(F: NDArray[np.int64], UV: NDArray[np.float64]) -> NDArray[np.float64]:
    """(m,) signed area of each triangle of ``F`` over the 2D points ``UV`` (n,2), positive
    counter-clockwise, in UV's units squared. The argument order is that of
    :func:`usdgarment.metrics.flipped` (faces, then the pattern).

    Example
    -------
    >>> signed_areas(np.array([[0, 1, 2], [0, 2, 1]]), np.array([[0.0, 0], [2, 0], [0, 1]]))
    array([ 1., -1.])
    """
    e1 = UV[F[:, 1]] - UV[F[:, 0]]
    e2 = UV[F[:, 2]] - UV[F[:, 0]]
    return 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])


def triangle_areas(V: NDArray[np.float64], F: NDArray[np.int64]) -> NDArray[np.float64]:
    """(m,) unsigned area of each triangle of ``F`` over the 3D points ``V`` (n,3), in V's
    units squared (cm² for a garment).

    Example
    -------
    >>> triangle_areas(np.array([[0.0, 0, 0], [2, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]]))
    array([1.])
    """
    return 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)


def corner_angles(P: NDArray[np.float64], F: NDArray[np.int64]) -> NDArray[np.float64]:
    """(m,3) interior angle at each corner of the triangles ``F`` over the points ``P``
    ((n,2) or (n,3)), radians (0 at a degenerate corner); row ``i``, column ``k`` is the
    angle at vertex ``F[i, k]``.

    Example
    -------
    >>> A = corner_angles(np.array([[0.0, 0], [1, 0], [0, 1]]), np.array([[0, 1, 2]]))
    >>> np.round(np.degrees(A), 6).tolist()
    [[90.0, 45.0, 45.0]]
    """
    out = np.empty(F.shape, dtype=np.float64)
    for k in range(3):
        u = P[F[:, (k + 1) % 3]] - P[F[:, k]]
        v = P[F[:, (k + 2) % 3]] - P[F[:, k]]
        if P.shape[1] == 2:
            cr = np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])
        else:
            cr = np.linalg.norm(np.cross(u, v), axis=1)
        out[:, k] = np.arctan2(cr, np.einsum("ij,ij->i", u, v))
    return out
