"""Nest the pieces of a garment together on one marker (the strip of paper or fabric they
are printed or cut on), for printing at 1:1 (paper Sec. 7: "print the corresponding 2D
patterns").

Pieces keep their orientation (the grain line stays along the marker's length, as it
must on fabric) and are placed by their bounding boxes, bottom-left first on a skyline,
tallest (or largest, or widest) first.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray


@dataclass(frozen=True)
class Marker:
    """Placement of rectangles on a strip ``width`` wide (mm, y down the strip).

    Attributes
    ----------
    width : strip width in mm.
    length : used length of the strip in mm (lowest edge of any rectangle plus the gap).
    corners : (k,2) float64, top-left corner of each rectangle, mm.
    """

    width: float
    length: float
    corners: NDArray[np.float64]


ORDERS = ("height", "area", "width")


def nest(sizes: ArrayLike, width: float, gap: float = 5.0, order: str = "height") -> Marker:
    """Place rectangles ``sizes`` (k,2: width, height in mm) on a strip ``width`` mm wide.

    Skyline bottom-left packing: rectangles by decreasing ``order`` ("height", "area" or
    "width"; ties by index), each at the lowest position on the skyline where it fits
    (ties: leftmost), ``gap`` mm from each other and from the strip's edges.
    Deterministic.

    Raises
    ------
    ValueError
        if a rectangle is wider than the strip (less the gaps) or sizes are not positive.
    """
    S = np.asarray(sizes, dtype=np.float64).reshape(-1, 2)
    if len(S) == 0:
        raise ValueError("sizes is empty")
    if not (np.isfinite(S).all() and (S > 0).all()):
        raise ValueError("every size must be positive and finite")
    room = float(width) - 2 * gap
    if S[:, 0].max() > room + 1e-9:
        raise ValueError(
            f"a piece {S[:, 0].max():.0f} mm wide does not fit a strip {width:.0f} mm wide"
        )
    # Skyline: contiguous segments (x0, x1, y) covering the strip, y the lowest free y.
    sky = [(gap, gap + room, gap)]
    corners = np.zeros_like(S)
    if order not in ORDERS:
        raise ValueError(f"order must be one of {ORDERS}, got {order!r}")
    key = {"height": S[:, 1], "area": S[:, 0] * S[:, 1], "width": S[:, 0]}[order]
    for i in np.lexsort((np.arange(len(S)), -key)):
        w, h = S[i]
        best = None
        for j, (x, _, _) in enumerate(sky):
            if x + w > gap + room + 1e-9:
                break
            # (the gap on its right too: a taller neighbour there keeps its distance)
            top = max(y for x0, x1, y in sky[j:] if x0 < x + w + gap - 1e-9)
            if best is None or top < best[1] - 1e-9:
                best = (x, top)
        x, top = best
        corners[i] = x, top
        sky = _raise(sky, x, min(x + w + gap, gap + room), top + h + gap)
    length = float((corners[:, 1] + S[:, 1]).max() + gap)
    return Marker(float(width), length, corners)


def _raise(sky: list, a: float, b: float, y: float) -> list:
    """The skyline with [a, b) set to ``y``, equal neighbours merged."""
    out = []
    for x0, x1, h in sky:
        if x0 < a:
            out.append((x0, min(x1, a), h))
        if x1 > b:
            out.append((max(x0, b), x1, h))
    out.append((a, b, y))
    out = sorted((s for s in out if s[1] - s[0] > 1e-9), key=lambda s: s[0])
    merged = [out[0]]
    for s in out[1:]:
        if abs(s[2] - merged[-1][2]) <= 1e-9:
            merged[-1] = (merged[-1][0], s[1], s[2])
        else:
            merged.append(s)
    return merged
