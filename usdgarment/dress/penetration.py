"""Independent check: how deep garment points are inside a (posed) body mesh (Sec. 6.2).

Used to verify the collision handling of :class:`usdgarment.dress.Dressing` and for the
``poses`` rows of ``report.json``. It never uses the rest-pose distance field or the
skinning: exact distances to the given (posed) body mesh, signed by the generalised winding
number, so it is right inside the self-intersections of a posed body and for a union of
overlapping closed meshes such as the capsule test body
(:func:`usdgarment.body.signed_distance`).
"""

import numpy as np
from numpy.typing import ArrayLike

from usdgarment.body.signed_distance import signed_distance

__all__ = ["penetration"]


def penetration(
    points: ArrayLike, body_V: ArrayLike, body_F: ArrayLike, *, eps: float = 0.3
) -> tuple[int, float]:
    """Count the points more than ``eps`` inside the body and the smallest signed distance.

    Parameters
    ----------
    points : (k,3) float, garment points in cm (e.g. the posed folds mesh).
    body_V : (n,3) float, the body's points in the same pose, cm.
    body_F : (m,3) int, the body's triangles (outward).
    eps : tolerance in cm: a point counts when its signed distance is below ``-eps``
        (0.3 cm = the 3 mm of the acceptance test).

    Returns
    -------
    (count, min_distance_cm): the number of points with signed distance < -eps, and the
    smallest signed distance over all points (negative inside).

    Raises
    ------
    ValueError for malformed arrays or a negative eps.

    Examples
    --------
    A 10 cm cube: its centre is 5 cm inside, a point 0.1 cm under a face is within the
    tolerance, one outside does not count:

    >>> V = [[x, y, z] for x in (0, 10) for y in (0, 10) for z in (0, 10)]
    >>> F = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
    ...      [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    >>> count, deepest = penetration([[5, 5, 5], [5, 5, 9.9], [5, 5, 12]], V, F)
    >>> count, round(deepest, 3)
    (1, -5.0)
    """
    P = np.asarray(points, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 3 or len(P) == 0 or not np.isfinite(P).all():
        raise ValueError(f"points must be a finite, non-empty (k,3) array, got {P.shape}")
    if not (np.isfinite(eps) and eps >= 0):
        raise ValueError(f"eps must be >= 0 cm, got {eps!r}")
    d = signed_distance(P, body_V, body_F)
    return int(np.count_nonzero(d < -eps)), float(d.min())
