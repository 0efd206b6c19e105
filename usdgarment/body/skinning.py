"""Linear blend skinning and skin-weight transfer to garment points (Sec. 6.2).

Sec. 6.2 poses the garment "by moving the positions of the control points of the buckling
mesh according to the pose of the mannequin's skeleton, using a standard skinning
technique": :func:`transfer_weights` gives every control point the skin weights of the
nearest body surface point and :func:`linear_blend_skin` moves it with the skeleton.
"""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usdgarment.geometry.mesh import validate_mesh, validate_points
from usdgarment.geometry.triangles import closest_points as _closest_points


def _validate_influences(
    joint_indices: ArrayLike, joint_weights: ArrayLike, n: int, n_joints: int | None
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    idx = np.asarray(joint_indices)
    w = np.asarray(joint_weights, dtype=np.float64)
    if idx.ndim == 1:
        idx = idx[:, None]
    if w.ndim == 1:
        w = w[:, None]
    if idx.ndim != 2 or idx.shape[0] != n:
        raise ValueError(f"joint_indices must be an ({n},k) array, got shape {idx.shape}")
    if w.shape != idx.shape:
        raise ValueError(
            f"joint_weights must have the shape of joint_indices {idx.shape}, got {w.shape}"
        )
    if idx.size and not np.issubdtype(idx.dtype, np.integer):
        raise ValueError(f"joint_indices must hold integers, got dtype {idx.dtype}")
    idx = idx.astype(np.int64)
    if not np.isfinite(w).all():
        raise ValueError("joint_weights holds NaN or infinite values")
    if idx.size and idx.min() < 0:
        raise ValueError("joint_indices holds negative joint indices")
    if n_joints is not None and idx.size and idx.max() >= n_joints:
        raise ValueError(f"joint_indices refers to joint {idx.max()} but there are {n_joints}")
    return idx, w


def linear_blend_skin(
    P: ArrayLike, joint_indices: ArrayLike, joint_weights: ArrayLike, transforms: ArrayLike
) -> NDArray[np.float64]:
    """Linear blend skinning: ``p' = sum_i w_i [p, 1] @ M_i`` (Sec. 6.2).

    Row-vector convention as in USD (translation in the last row of each 4x4 matrix); the
    homogeneous coordinate is not divided (the weights are expected to sum to 1; they are
    used as given).

    Parameters
    ----------
    P : (n,3) float, rest positions in cm.
    joint_indices : (n,k) int, influencing joints per point.
    joint_weights : (n,k) float, the weights.
    transforms : (J,4,4) float, per joint the matrix taking a rest point to its posed place
        (``Body.skinning_transforms[t]``), or (T,J,4,4) for T poses at once.

    Returns
    -------
    (n,3) float64 posed positions in cm, or (T,n,3) for a stack of poses.

    Example
    -------
    >>> from usdgarment.body import capsule_body
    >>> body = capsule_body()
    >>> M = np.tile(np.eye(4), (len(body.joint_names), 1, 1))
    >>> M[:, 3, :3] = [0.0, 10.0, 0.0]  # every joint 10 cm up (row vectors: translation last)
    >>> X = linear_blend_skin(body.points, body.joint_indices, body.joint_weights, M)
    >>> bool(np.allclose(X - body.points, [0.0, 10.0, 0.0]))
    True
    """
    P = validate_points(P)
    M = np.asarray(transforms, dtype=np.float64)
    if M.ndim not in (3, 4) or M.shape[-2:] != (4, 4):
        raise ValueError(f"transforms must be (J,4,4) or (T,J,4,4), got shape {M.shape}")
    if not np.isfinite(M).all():
        raise ValueError("transforms holds NaN or infinite values")
    idx, w = _validate_influences(joint_indices, joint_weights, P.shape[0], M.shape[-3])
    single = M.ndim == 3
    if single:
        M = M[None]
    # Blend the affine rows (3x4 part) per point, then apply: p' = p @ A + t.
    blended = np.einsum("nk,tnkij->tnij", w, M[:, idx][..., :, :3])  # (T,n,4,3)
    out = np.einsum("nj,tnjc->tnc", P, blended[:, :, :3, :]) + blended[:, :, 3, :]
    return out[0] if single else out


def transfer_weights(
    P: ArrayLike,
    body_points: ArrayLike,
    body_faces: ArrayLike,
    joint_indices: ArrayLike,
    joint_weights: ArrayLike,
    *,
    k: int = 4,
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Skin weights for arbitrary points from the nearest body surface point (Sec. 6.2).

    Each point takes the closest point of the body surface (exact, over all triangles:
    libigl's AABB tree), blends the weights of that triangle's three vertices with its
    barycentric coordinates, keeps the ``k`` largest joint weights and renormalises them to
    sum to 1. Where the closest point is on an edge or a vertex, the triangles sharing it
    give the same blend.

    Parameters
    ----------
    P : (p,3) float, the points to skin (garment control points) in cm, rest pose.
    body_points : (n,3) float, body rest points in cm.
    body_faces : (m,3) int, body triangles.
    joint_indices : (n,kb) int, the body's influences per vertex.
    joint_weights : (n,kb) float, the body's weights per vertex.
    k : number of influences per output point.

    Returns
    -------
    indices : (p,k) int64, joints ordered by decreasing weight (ties: lower joint first);
        unused slots hold joint 0 with weight 0.
    weights : (p,k) float64, each row sums to 1.

    Example
    -------
    >>> from usdgarment.body import capsule_body
    >>> body = capsule_body()
    >>> P = body.points[:5] * 1.01  # points just off the body
    >>> B = (body.points, body.faces, body.joint_indices, body.joint_weights)
    >>> idx, w = transfer_weights(P, *B)
    >>> idx.shape, w.shape, bool(np.allclose(w.sum(axis=1), 1.0))
    ((5, 4), (5, 4), True)
    """
    P = validate_points(P)
    V, F = validate_mesh(body_points, body_faces)
    idx, w = _validate_influences(joint_indices, joint_weights, V.shape[0], None)
    if not isinstance(k, (int, np.integer)) or k < 1:
        raise ValueError(f"k must be a positive integer, got {k!r}")
    n_joints = int(idx.max()) + 1 if idx.size else 1
    if P.shape[0] == 0:
        return np.zeros((0, k), dtype=np.int64), np.zeros((0, k))

    tri = _closest_triangles(P, V, F)
    corners = F[tri]  # (p,3)
    _, _, bary, _ = _closest_points(V, corners, P, np.arange(len(tri)))
    joints = idx[corners].reshape(P.shape[0], -1)  # (p, 3 kb)
    amounts = (w[corners] * bary[:, :, None]).reshape(P.shape[0], -1)
    dense = np.zeros((P.shape[0], n_joints))
    rows = np.repeat(np.arange(P.shape[0]), joints.shape[1])
    np.add.at(dense, (rows, joints.reshape(-1)), amounts.reshape(-1))

    kk = min(k, n_joints)
    # Stable sort on (-weight, joint) so equal weights keep the lower joint first.
    top = np.argsort(-dense, axis=1, kind="stable")[:, :kk]
    top_w = np.take_along_axis(dense, top, axis=1)
    top_w = np.where(top_w > 0, top_w, 0.0)
    total = top_w.sum(axis=1, keepdims=True)
    if (total <= 0).any():
        raise ValueError("the body's joint_weights are zero around some points; cannot transfer")
    top_w /= total
    top = np.where(top_w > 0, top, 0)
    indices = np.zeros((P.shape[0], k), dtype=np.int64)
    weights = np.zeros((P.shape[0], k))
    indices[:, :kk] = top
    weights[:, :kk] = top_w
    return indices, weights


def _closest_triangles(
    P: NDArray[np.float64], V: NDArray[np.float64], F: NDArray[np.int64]
) -> NDArray[np.int64]:
    """(p,) index of a triangle holding the closest surface point of each point (libigl's
    AABB tree, kept for the next call on the same mesh: a dressing transfers weights twice
    per body part)."""
    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    _, tri, _ = _tree(V, F).squared_distance(V, F, np.ascontiguousarray(P, dtype=np.float64))
    return np.asarray(tri, dtype=np.int64).reshape(-1)


_TREES: OrderedDict[bytes, Any] = OrderedDict()
_TREES_LOCK = threading.Lock()
_TREES_KEPT = 8


def _tree(V: NDArray[np.float64], F: NDArray[np.int64]) -> Any:
    """libigl's AABB tree of the mesh, from a small cache keyed by its bytes."""
    import igl

    key = hashlib.sha1(V.tobytes() + b"|" + F.tobytes() + repr(V.shape).encode()).digest()
    with _TREES_LOCK:
        tree = _TREES.get(key)
        if tree is not None:
            _TREES.move_to_end(key)
            return tree
    tree = igl.AABB()
    tree.init(V, F)
    with _TREES_LOCK:
        _TREES[key] = tree
        while len(_TREES) > _TREES_KEPT:
            _TREES.popitem(last=False)
    return tree
