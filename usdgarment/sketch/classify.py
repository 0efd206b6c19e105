"""Classify contour pieces into boundary and silhouette lines (Sec. 3, [TCH04]).

"The lines are classified as boundary lines if they cross the mannequin's body or
silhouette lines if they do not cross it." A stroke drawn by hand may graze the body's
outline at its ends (a skirt's side line starts at the waist, right at the hip) or here
and there along it, while a boundary line may cross gaps (a skirt's hem crosses both legs
and the gap between them), so the test is on length away from the ends: a contour stroke
is a boundary line when more than ``threshold`` of its arc length, leaving out
``end_margin`` cm at each end, lies over the body in the front view.
"""

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import distance_transform_edt

from usdgarment.sketch._geometry import _resample
from usdgarment.sketch.body_view import BodyView
from usdgarment.sketch.contour import ContourPiece


def classify_contour(
    pieces: tuple[ContourPiece, ...],
    view: BodyView,
    *,
    threshold: float = 0.15,
    end_margin: float = 3.0,
) -> NDArray[np.bool_]:
    """(p,) True for the contour pieces that are silhouette lines, False for boundary lines.

    Parameters
    ----------
    pieces : the contour loop (see ``chain_contour``).
    view : the body's front view (which view-plane points the body covers).
    threshold : fraction of a piece's length over the body above which it is a boundary.
    end_margin : length in cm left out at each end (at most a quarter of the piece).

    Example
    -------
    >>> import numpy as np
    >>> from usdgarment.body import DistanceField, capsule_body
    >>> body = capsule_body()
    >>> field = DistanceField.from_mesh(body.points, body.faces, voxel=2.0)
    >>> from usdgarment.sketch import body_view, chain_contour
    >>> view = body_view(field, [-40.0, 60.0], [40.0, 140.0], spacing=2.0)  # hips to chest
    >>> corners = np.array([[-20.0, 90], [20, 90], [15, 110], [-15, 110]])  # a skirt, cm
    >>> import usdgarment as ug
    >>> sketch = ug.Sketch.from_arrays(
    ...     "skirt", [("contour", "front", corners[[i, (i + 1) % 4]]) for i in range(4)]
    ... )
    >>> classify_contour(chain_contour(sketch), view).tolist()  # the sides are silhouettes
    [False, True, False, True]
    """
    out = np.zeros(len(pieces), bool)
    for k, piece in enumerate(pieces):
        Q = _resample(piece.points, 0.25 * view.h)
        mid = 0.5 * (Q[1:] + Q[:-1])
        w = np.linalg.norm(np.diff(Q, axis=0), axis=1)
        s = np.cumsum(w) - 0.5 * w
        m = min(end_margin, 0.25 * s[-1])
        w = w * ((s >= m) & (s <= s[-1] - m))
        frac = float(np.sum(w * view.covers(mid)) / max(np.sum(w), 1e-12))
        out[k] = frac <= threshold
    return out


def inside_depth(P2: NDArray, view: BodyView) -> NDArray[np.float64]:
    """(k,) how far in cm each view-plane point P2 (k,2) lies inside the body's outline in
    the front view (0 outside it): the distance from its grid cell to the nearest cell the
    body does not cover, to the grid's spacing."""
    depth = distance_transform_edt(view.over) * view.h
    P2 = np.asarray(P2, float)
    ny, nx = view.over.shape
    i = np.clip(np.rint((P2[:, 0] - view.x0) / view.h).astype(np.int64), 0, nx - 1)
    j = np.clip(np.rint((P2[:, 1] - view.y0) / view.h).astype(np.int64), 0, ny - 1)
    return np.where(view.covers(P2), depth[j, i], 0.0)
