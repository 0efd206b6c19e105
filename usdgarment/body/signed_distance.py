"""Exact signed distance from points to a posed body mesh, without a grid.

Used to check a posed garment against the posed body (Sec. 6.2, collisions) independently
of the distance field that the collision step pushes points with. A posed body
self-intersects (a squat pushes the thigh into the calf), so the sign comes from the
generalised winding number (Jacobson et al. 2013; its fast approximation, Barill et al.
2018), not from the nearest face's normal, which is wrong inside such overlaps. libigl does
the exact distance (AABB tree) and the winding number in C++, far cheaper per pose than a
distance field of the posed body (docs/body/distance_field.md).
"""

import numpy as np
from numpy.typing import ArrayLike, NDArray


def signed_distance(
    P: ArrayLike, V: ArrayLike, F: ArrayLike, *, closest: bool = False
) -> NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(p,) signed distance in cm from each point of ``P`` to the mesh (negative inside).

    Parameters
    ----------
    P : (p,3) points, cm.
    V : (n,3) mesh vertices, cm.
    F : (m,3) triangles, oriented outward (a closed mesh; it may self-intersect).
    closest : also return the (p,3) closest surface points.

    Example
    -------
    >>> from usdgarment.body import capsule_body
    >>> body = capsule_body()
    >>> d = signed_distance(np.array([[0.0, 100, 0], [0, 1000, 0]]), body.points, body.faces)
    >>> bool(d[0] < 0), round(float(d[1]), 6)  # inside the torso; 830 cm above the head
    (True, 830.0)
    """
    import igl

    P = np.ascontiguousarray(P, dtype=np.float64).reshape(-1, 3)
    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    if V.ndim != 2 or V.shape[1] != 3 or F.ndim != 2 or F.shape[1] != 3 or len(F) == 0:
        raise ValueError(f"V must be (n,3) and F (m,3), got {V.shape} and {F.shape}")
    if F.min() < 0 or F.max() >= len(V):
        raise ValueError("F indexes vertices outside V")
    if not (np.isfinite(P).all() and np.isfinite(V).all()):
        raise ValueError("P and V must be finite")
    if len(P) == 0:
        return (np.zeros(0), np.zeros((0, 3))) if closest else np.zeros(0)
    d2, _, C = igl.point_mesh_squared_distance(P, V, F)
    unsigned = np.sqrt(np.maximum(d2, 0.0))
    inside = igl.fast_winding_number(V, F, P) >= 0.5
    d = np.where(inside, -unsigned, unsigned).astype(np.float64)
    return (d, np.asarray(C, dtype=np.float64)) if closest else d
