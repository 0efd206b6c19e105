"""Pack all patterns into the unit square at one scale, for the ``st`` texture coordinates.

Paper Sec. 4.4 / Fig. 4: the patterns give distortion-free texture mapping; packing them at
one uniform scale keeps the texel density equal on every panel, so a checker texture shows
squares of one size all over the garment.
"""

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from usdgarment.patterns.pattern import Pattern


@dataclass(frozen=True, eq=False)
class Packing:
    """Placement of patterns in texture space: ``st = scale * UV + offsets[i]``.

    Attributes
    ----------
    scale : st units per cm, the same for every pattern (uniform texel density).
    offsets : (k,2) float64, translation in st units of pattern ``i``.
    padding : the gap (st units) kept between pieces and to the square's border.

    Examples
    --------
    Two flat 10 x 30 cm panels, mirror images through x = 0 sewn along it (their own
    xy is an exact flattening):

    >>> import numpy as np
    >>> from usdgarment.patterns import make_pattern
    >>> from usdgarment.sketch import GarmentMesh, Seam
    >>> V = np.array([[-10.0, 0, 0], [0, 0, 0], [10, 0, 0], [-10, 30, 0], [0, 30, 0], [10, 30, 0]])
    >>> F = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
    >>> side = Seam("side", "seam", (0, 1), np.array([[1, 4]]))
    >>> g = GarmentMesh(V, F, np.array([0, 0, 1, 1]), ("left", "right"), (side,))
    >>> left, right = (make_pattern(g, p, g.split_panel(p).V[:, :2]) for p in (0, 1))
    >>> from usdgarment.patterns import pack
    >>> packing = pack([left, right])
    >>> packing.offsets.shape, packing.padding
    ((2, 2), 0.0078125)
    >>> st = packing.scale * right.UV + packing.offsets[1]
    >>> bool(((st >= 0) & (st <= 1)).all())
    True
    """

    scale: float
    offsets: NDArray[np.float64]
    padding: float

    def st(self, i: int, pattern: Pattern) -> NDArray[np.float64]:
        """(n,2) st coordinates of the vertices of ``pattern`` (the i-th packed one)."""
        return self.scale * pattern.UV + self.offsets[i]


def pack(patterns: Sequence[Pattern], *, padding: float = 1.0 / 128.0) -> Packing:
    """Shelf-pack the patterns' bounding boxes into [0,1]^2 at the largest common scale.

    Pieces keep their orientation (grain along +t, as the print of a real fabric follows
    the grain). They are sorted by height (tallest first, ties by input order) and placed
    left to right on shelves; the scale is the largest (bisection to 1e-9 relative) for
    which the shelves fit in the unit square with ``padding`` around every piece.
    Deterministic: the same patterns give the same packing.

    Parameters
    ----------
    patterns : the patterns (UV in cm).
    padding : gap in st units between pieces and to the border, in [0, 0.25).

    Returns
    -------
    Packing with the scale (st per cm) and one offset per pattern.

    Examples
    --------
    Two flat 10 x 30 cm panels, mirror images through x = 0 sewn along it (their own
    xy is an exact flattening): both shelve side by side in the unit square, at one
    scale (st per cm).

    >>> import numpy as np
    >>> from usdgarment.patterns import make_pattern
    >>> from usdgarment.sketch import GarmentMesh, Seam
    >>> V = np.array([[-10.0, 0, 0], [0, 0, 0], [10, 0, 0], [-10, 30, 0], [0, 30, 0], [10, 30, 0]])
    >>> F = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
    >>> side = Seam("side", "seam", (0, 1), np.array([[1, 4]]))
    >>> g = GarmentMesh(V, F, np.array([0, 0, 1, 1]), ("left", "right"), (side,))
    >>> left, right = (make_pattern(g, p, g.split_panel(p).V[:, :2]) for p in (0, 1))
    >>> packing = pack([left, right])
    >>> st = [packing.scale * p.UV + o for p, o in zip([left, right], packing.offsets)]
    >>> [bool(((s >= 0) & (s <= 1)).all()) for s in st]
    [True, True]
    >>> bool(st[0][:, 0].max() < st[1][:, 0].min())  # no overlap
    True
    """
    if len(patterns) == 0:
        raise ValueError("patterns is empty")
    if not 0.0 <= padding < 0.25:
        raise ValueError(f"padding must be in [0, 0.25), got {padding}")
    lo = np.array([pt.UV.min(axis=0) for pt in patterns])
    size = np.array([pt.UV.max(axis=0) for pt in patterns]) - lo
    if not (np.isfinite(size).all() and (size > 0).all()):
        raise ValueError("every pattern must have a positive, finite width and height")
    order = np.lexsort((np.arange(len(patterns)), -size[:, 1]))
    room = 1.0 - 2.0 * padding
    hi = room / size.max()
    scale, corner = _shelves(size, order, padding, _largest(size, order, padding, hi))
    return Packing(scale=scale, offsets=corner - scale * lo, padding=padding)


def _largest(size: NDArray, order: NDArray, padding: float, hi: float) -> float:
    """Largest scale in (0, hi] for which the shelves fit (bisection)."""
    if _shelves(size, order, padding, hi) is not None:
        return hi
    lo = 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _shelves(size, order, padding, mid) is not None:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-9 * hi:
            break
    return lo


def _shelves(
    size: NDArray, order: NDArray, padding: float, scale: float
) -> tuple[float, NDArray[np.float64]] | None:
    """Lower-left corners (k,2) of the pieces on shelves at ``scale``, or None if too big."""
    corner = np.zeros((len(size), 2))
    x = y = padding
    shelf_h = 0.0
    for i in order:
        w, h = size[i] * scale
        if x + w + padding > 1.0 + 1e-12 and x > padding:
            y += shelf_h + padding
            x, shelf_h = padding, 0.0
        if x + w + padding > 1.0 + 1e-12 or y + h + padding > 1.0 + 1e-12:
            return None
        corner[i] = x, y
        x += w + padding
        shelf_h = max(shelf_h, h)
    return scale, corner
