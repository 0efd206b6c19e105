"""Quality triangulation of the sketched 2D region with Shewchuk's Triangle (Sec. 3).

The region is the inside of the contour loop; seam and dart strokes are inserted as
constrained segments so that mesh edges follow them exactly (the mesh is later cut along
them). The contour keeps exactly the vertices given (Triangle's ``Y`` switch: no Steiner
points on the boundary) so that the front and back copies of a silhouette, and the
pre-computed distances on the contour, stay valid; interior segments may be split.
"""

from typing import NamedTuple

import numpy as np
import triangle as tr
from numpy.typing import ArrayLike, NDArray


class Region2D(NamedTuple):
    """A triangulated region: ``V`` (n,2) cm, ``F`` (m,3) counter-clockwise, the constrained
    ``segments`` (s,2) with one ``markers`` (s,) value per segment (the stroke's marker).
    The first vertices of ``V`` are the input vertices, in input order.

    Example
    -------
    >>> import numpy as np
    >>> square = np.array([[0.0, 0], [10, 0], [10, 10], [0, 10]])  # cm
    >>> loop = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
    >>> region = triangulate_region(square, loop, np.full(4, 2), max_area=5.0)
    >>> region.segments.shape[1], region.F.shape[1]
    (2, 3)
    """

    V: NDArray[np.float64]
    F: NDArray[np.int64]
    segments: NDArray[np.int64]
    markers: NDArray[np.int64]


def triangulate_region(
    vertices: ArrayLike,
    segments: ArrayLike,
    markers: ArrayLike,
    max_area: float | ArrayLike,
    *,
    refine: Region2D | None = None,
    min_angle: float = 28.0,
) -> Region2D:
    """Constrained quality Delaunay triangulation of a planar straight-line graph.

    Parameters
    ----------
    vertices : (n,2) cm, the contour loop's vertices and the seam and dart polylines'.
    segments : (s,2) vertex pairs: the closed contour loop and the interior polylines.
    markers : (s,) int >= 2, a marker per segment (which stroke it belongs to); kept on the
        sub-segments Triangle makes.
    max_area : largest triangle area in cm^2, a number; with ``refine``, one per face of
        ``refine`` (refinement of an existing triangulation, Triangle's ``r`` switch).
        No point is added on the segments (Triangle's ``Y`` switch), so the bound holds
        only where they are sampled finely enough for it.
    refine : a triangulation made by this function to refine, or None.
    min_angle : smallest angle in degrees (quality switch ``q``); Triangle guarantees it
        away from the fixed boundary.

    Returns
    -------
    Region2D.

    Example
    -------
    >>> import numpy as np
    >>> from usdgarment.geometry import signed_areas
    >>> t = np.arange(10.0)  # a 10 cm square, its border sampled every cm
    >>> square = np.vstack([np.c_[t, 0 * t], np.c_[10 + 0 * t, t], np.c_[10 - t, 10 + 0 * t],
    ...                     np.c_[0 * t, 10 - t]])
    >>> loop = np.c_[np.arange(40), (np.arange(40) + 1) % 40]
    >>> region = triangulate_region(square, loop, np.full(40, 2), max_area=1.0)
    >>> bool(np.array_equal(region.V[:40], square))  # the input vertices come first
    True
    >>> A = signed_areas(region.F, region.V)  # counter-clockwise, at most 1 cm2, 100 in all
    >>> bool(A.min() > 0), bool(A.max() <= 1.0), round(float(A.sum()), 9)
    (True, True, 100.0)
    """
    if refine is None:
        V = np.asarray(vertices, dtype=np.float64).reshape(-1, 2)
        S = np.asarray(segments, dtype=np.int64).reshape(-1, 2)
        M = np.asarray(markers, dtype=np.int64).reshape(-1)
        if len(M) != len(S):
            raise ValueError(f"markers has {len(M)} values for {len(S)} segments")
        a = float(max_area)
        if not a > 0:
            raise ValueError(f"max_area must be positive, got {max_area}")
        data = dict(vertices=V, segments=S, segment_markers=M[:, None])
        out = tr.triangulate(data, f"pq{min_angle:g}Ya{a:.10g}")
    else:
        A = np.asarray(max_area, dtype=np.float64).reshape(-1)
        if len(A) != len(refine.F):
            raise ValueError(f"max_area has {len(A)} values for {len(refine.F)} faces")
        data = dict(
            vertices=refine.V,
            triangles=refine.F,
            segments=refine.segments,
            segment_markers=refine.markers[:, None],
            triangle_max_area=A,
        )
        out = tr.triangulate(data, f"rpq{min_angle:g}Ya")
    Vo = np.asarray(out["vertices"], np.float64)
    Fo = np.asarray(out["triangles"], np.int64)
    So = np.asarray(out["segments"], np.int64)
    Mo = np.asarray(out["segment_markers"], np.int64).reshape(-1)
    e1, e2 = Vo[Fo[:, 1]] - Vo[Fo[:, 0]], Vo[Fo[:, 2]] - Vo[Fo[:, 0]]
    neg = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0
    Fo[neg] = Fo[neg][:, ::-1]
    return Region2D(Vo, Fo, So, Mo)
