"""Height of the garment above (front) or below (back) the medial surface P (Sec. 3, [TCH04]).

[TCH04] infer the garment from the *distance* it keeps to the body: each point of the 2D
region gets a target distance ``d(x, y)`` (silhouette lines: their distance to the body
measured in P; boundary lines: interpolated between their end points; the interior:
propagated by a smoothing mask), and the garment point is placed along the view ray at
that distance from the body. :func:`height_field` does the placement: along the ray
through ``(x, y)`` it walks from far in front of the body back towards P and stops at the
first depth whose signed distance is ``d`` -- the outermost crossing, so the garment wraps
over the body instead of dipping between the legs. Points whose ray never comes that
close to the body (off to the side of it, or over a gap wider than ``2 d``) have no such
depth and are reported as ``nan``; :func:`usdgarment.sketch.sketch_garment` fills them by
the same harmonic propagation from their neighbours.
"""

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usdgarment.sketch.body_view import BodyView

if TYPE_CHECKING:
    from usdgarment.body import DistanceField


def height_field(
    field: "DistanceField", view: BodyView, P2: ArrayLike, d: ArrayLike, *, side: str = "front"
) -> NDArray[np.float64]:
    """Height ``h >= 0`` of the garment above (front) or below (back) P at the points P2.

    Parameters
    ----------
    field : signed distance field of the body (``sample((k,3)) -> (k,)`` cm).
    view : the body's front view (its medial surface ``z_m`` and depth range).
    P2 : (k,2) points in the view plane, cm.
    d : (k,) target distance of the garment to the body at each point, cm.
    side : ``"front"`` (the garment point is ``z_m + h``) or ``"back"`` (``z_m - h``).

    Returns
    -------
    (k,) float64 height in cm; ``nan`` where the ray never comes within ``d`` of the body.
    The crossing is found on samples one grid step apart along the ray, then located by
    linear interpolation and two secant steps.

    Example
    -------
    >>> import numpy as np
    >>> from usdgarment.body import DistanceField, capsule_body
    >>> body = capsule_body()
    >>> field = DistanceField.from_mesh(body.points, body.faces, voxel=2.0)
    >>> from usdgarment.sketch import body_view
    >>> view = body_view(field, [-40.0, 60.0], [40.0, 140.0], spacing=2.0)  # hips to chest
    >>> P2 = np.array([[0.0, 100.0]])
    >>> h = height_field(field, view, P2, np.array([2.0]))  # 2 cm in front of the belly
    >>> X = np.column_stack([P2, view.medial(P2) + h])
    >>> round(float(field.sample(X)[0]), 6)
    2.0
    """
    P2 = np.asarray(P2, dtype=np.float64).reshape(-1, 2)
    d = np.asarray(d, dtype=np.float64).reshape(-1)
    if side not in ("front", "back"):
        raise ValueError(f"side must be 'front' or 'back', got {side!r}")
    if len(d) != len(P2):
        raise ValueError(f"d has {len(d)} values for {len(P2)} points")
    k = len(P2)
    if k == 0:
        return np.zeros(0)
    zm = view.medial(P2)
    sgn = 1.0 if side == "front" else -1.0
    # search from P out to just beyond the body's extreme depth plus d, inside the field's
    # box along z (outside it a field may extrapolate at a much higher cost)
    if side == "front":
        reach = min(float(np.nanmax(view.z_front)) + float(np.max(d)), view.z_hi) - zm
    else:
        reach = zm - max(float(np.nanmin(view.z_back)) - float(np.max(d)), view.z_lo)
    top = max(float(np.max(reach)), 0.0) + 2.0 * view.h
    step = view.h
    n = int(np.ceil(top / step)) + 1
    t = step * np.arange(n)
    Q = np.empty((k, n, 3))
    Q[..., 0] = P2[:, 0:1]
    Q[..., 1] = P2[:, 1:2]
    Q[..., 2] = np.clip(zm[:, None] + sgn * t[None, :], view.z_lo, view.z_hi)
    S = field.sample(Q.reshape(-1, 3)).reshape(k, n)
    close = S <= d[:, None]
    has = close.any(axis=1)
    last = n - 1 - np.argmax(close[:, ::-1], axis=1)  # outermost sample within d
    last = np.minimum(last, n - 2)
    r = np.arange(k)
    s0 = S[r, last] - d
    s1 = S[r, last + 1] - d
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.clip(np.where(s1 - s0 > 1e-12, -s0 / (s1 - s0), 0.0), 0.0, 1.0)
    a = t[last]
    b = t[last + 1]
    h = a + f * (b - a)
    # two secant (regula falsi) refinements inside the bracket [a, b]
    for _ in range(2):
        P = np.column_stack([P2, zm + sgn * h])
        s = field.sample(P) - d
        lo = s <= 0
        a = np.where(lo, h, a)
        s0 = np.where(lo, s, s0)
        b = np.where(lo, b, h)
        s1 = np.where(lo, s1, s)
        with np.errstate(divide="ignore", invalid="ignore"):
            f = np.clip(np.where(s1 - s0 > 1e-12, -s0 / (s1 - s0), 0.5), 0.0, 1.0)
        h = a + f * (b - a)
    h = np.maximum(h, 0.0)
    h[~has] = np.nan
    return h
