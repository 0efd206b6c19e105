"""Map a control grid from the pattern onto the 3D developable panel (Sec. 6.1).

"This control mesh is converted into 3D, using the mapping between the pattern and the
developable surface panel": each node is located in the pattern's triangles and takes the
barycentric combination of the triangle's 3D corners (``Pattern.V``). Nodes outside the
pattern (over a dart's opening, or outside a concave outline) are first snapped to the
closest point of the pattern border. Rest lengths of the buckling mesh are then measured
on these 3D points, so two nodes on either side of a dart are as close as the sewn dart
makes them (Fig. 10) and darts need no special case.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usdgarment.geometry import locate_in_triangles
from usdgarment.patterns.pattern import Pattern

__all__ = ["lift_control_grid"]


def _border_edges(pt: Pattern) -> NDArray[np.int64]:
    E = [np.stack([lp, np.roll(lp, -1)], axis=1) for lp in pt.loops]
    return np.concatenate(E).astype(np.int64)


def lift_control_grid(pattern: Pattern, uv: ArrayLike) -> NDArray[np.float64]:
    """3D positions on the developable panel of points given in the pattern (Sec. 6.1).

    Parameters
    ----------
    pattern : the panel's pattern (UV cm, F, V the 3D developable surface, cm).
    uv : (..., 2) float, points in the pattern's coordinates (cm), e.g. a control grid
        (nr, nc, 2).

    Returns
    -------
    (..., 3) float64, cm: the barycentric image of each point in the pattern triangle
    holding it; points outside the pattern map to the image of the closest border point.

    Raises
    ------
    ValueError if ``uv`` is not finite or its last axis is not 2.

    Examples
    --------
    A 2 x 1 cm strip folded at right angles along u = 1: the second square stands up in
    +z. A point past the strip's end maps to its border:

    >>> from usdgarment.patterns.pattern import Pattern
    >>> UV = np.array([[0.0, 0], [1, 0], [2, 0], [0, 1], [1, 1], [2, 1]])
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 0, 1], [0, 1, 0], [1, 1, 0], [1, 1, 1]])
    >>> F = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
    >>> strip = Pattern("strip", 0, UV, F, V, np.arange(6), np.arange(4),
    ...                 (np.array([0, 1, 2, 5, 4, 3]),), ())
    >>> lift_control_grid(strip, [[0.5, 0.5], [1.5, 0.5], [2.5, 0.5]]).round(3).tolist()
    [[0.5, 0.5, 0.0], [1.0, 0.5, 0.5], [1.0, 0.5, 1.0]]
    >>> lift_control_grid(strip, np.full((3, 4, 2), 0.5)).shape
    (3, 4, 3)
    """
    Q = np.asarray(uv, dtype=np.float64)
    if Q.ndim < 1 or Q.shape[-1] != 2 or not np.isfinite(Q).all():
        raise ValueError(f"uv must be a finite (..., 2) array, got shape {Q.shape}")
    shape = Q.shape[:-1]
    Q = Q.reshape(-1, 2)
    UV, F, V = pattern.UV, pattern.F, pattern.V
    tri, bary = locate_in_triangles(UV, F, Q)
    out = np.flatnonzero(tri < 0)
    if len(out):
        E = _border_edges(pattern)
        P0, P1 = UV[E[:, 0]], UV[E[:, 1]]
        D = P1 - P0
        L2 = np.maximum((D * D).sum(1), 1e-300)
        q = Q[out]
        t = np.clip(((q[:, None] - P0[None]) * D[None]).sum(-1) / L2[None], 0.0, 1.0)
        X = P0[None] + t[..., None] * D[None]
        k = np.argmin(((X - q[:, None]) ** 2).sum(-1), axis=1)
        tk = t[np.arange(len(out)), k]
        X3 = (1.0 - tk)[:, None] * V[E[k, 0]] + tk[:, None] * V[E[k, 1]]
        res = np.einsum("kc,kcj->kj", bary, V[F[np.maximum(tri, 0)]])
        res[out] = X3
        return res.reshape(*shape, 3)
    return np.einsum("kc,kcj->kj", bary, V[F[tri]]).reshape(*shape, 3)
