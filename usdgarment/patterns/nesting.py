"""Nest the pieces of a garment together on one marker (the strip of paper or fabric they
are printed or cut on), for printing at 1:1 (paper Sec. 7: "print the corresponding 2D
patterns").

Pieces keep their orientation (the grain line stays along the marker's length, as it
must on fabric). ``nest`` places their bounding boxes, bottom-left first on a skyline,
tallest (or largest, or widest) first; ``nest_outlines`` places their outlines on a grid,
so a sleeve's point can sit in the hollow of a bodice.
"""

from collections.abc import Sequence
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

    Examples
    --------
    >>> from usdgarment.patterns import nest
    >>> marker = nest([[100, 300], [50, 50]], 400)
    >>> marker.width, marker.length, marker.corners.tolist()
    (400.0, 310.0, [[5.0, 5.0], [110.0, 5.0]])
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

    Examples
    --------
    Two 100 x 300 mm pieces and a 50 x 50 mm one fit side by side on a 40 cm strip,
    5 mm apart: the marker is 300 mm plus the two gaps long.

    >>> marker = nest([[100, 300], [100, 300], [50, 50]], 400)
    >>> marker.length, marker.corners.tolist()
    (310.0, [[5.0, 5.0], [110.0, 5.0], [215.0, 5.0]])
    >>> nest([[100, 300], [100, 300]], 150).length  # too narrow for two: one below the other
    615.0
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


def nest_outlines(
    shapes: Sequence[Sequence[ArrayLike]],
    sizes: ArrayLike,
    width: float,
    gap: float = 5.0,
    cell: float = 5.0,
) -> Marker | None:
    """Place pieces by their outlines (not their boxes) on a strip ``width`` mm wide.

    Each piece ``i`` is a drawing ``sizes[i]`` (w, h mm) whose ink lies inside the
    polygons ``shapes[i]`` ((k,2) mm each, in the drawing's frame, y down: its cut line,
    the boxes of its texts). The strip is a grid of ``cell`` mm; pieces, largest area
    first (ties by index), go where their cells (every cell a polygon touches) clear the
    placed ones by ``gap`` at the lowest place, then leftmost (bottom-left fill, found
    for all places at once by an FFT correlation). Orientation is kept (grain vertical).
    The result is checked exactly (polygon distances at least ``gap`` / 2); None when the
    check fails or a piece is wider than the strip. Deterministic.
    """
    import shapely

    S = np.asarray(sizes, dtype=np.float64).reshape(-1, 2)
    if len(S) == 0 or len(shapes) != len(S):
        raise ValueError("shapes and sizes must be non-empty and of one length")
    geoms = [shapely.union_all([shapely.Polygon(P).buffer(0) for P in sh]) for sh in shapes]
    cols = int(np.floor((width - 2 * gap) / cell))
    g = int(np.ceil(gap / cell))
    masks = [_cells(G, cell) for G in geoms]
    if max(m.shape[1] for m in masks) > cols:
        return None
    rows = int(np.ceil((S[:, 1].sum() + gap * (len(S) + 1)) / cell)) + 2
    occ = np.zeros((rows, cols), bool)
    corners = np.zeros_like(S)
    area = np.array([G.area for G in geoms])
    for i in np.lexsort((np.arange(len(S)), -area)):
        m = masks[i]
        if m.shape[0] > rows or m.shape[1] > cols:
            return None
        hit = _correlate(_dilate(occ, g), m)
        free = np.argwhere(hit < 0.5)
        if len(free) == 0:
            return None
        r, c = free[np.lexsort((free[:, 1], free[:, 0]))[0]]
        occ[r : r + m.shape[0], c : c + m.shape[1]] |= m
        corners[i] = gap + c * cell, gap + r * cell
    placed = [shapely.affinity.translate(G, *corners[i]) for i, G in enumerate(geoms)]
    for i in range(len(placed)):
        for j in range(i):
            if placed[i].distance(placed[j]) < 0.5 * gap:
                return None
    bottom = max(G.bounds[3] for G in placed)
    return Marker(float(width), float(bottom + gap), corners)


def _cells(G, cell: float) -> NDArray[np.bool_]:
    """Cells of a grid of ``cell`` mm (origin at the drawing's origin) that the geometry
    ``G`` touches: its cell centres inside, dilated by one cell (a thin part between two
    centres is still covered)."""
    import shapely

    x0, y0, x1, y1 = G.bounds
    nx = max(int(np.ceil(x1 / cell - 1e-9)), 1)
    ny = max(int(np.ceil(y1 / cell - 1e-9)), 1)
    X, Y = np.meshgrid((np.arange(nx) + 0.5) * cell, (np.arange(ny) + 0.5) * cell)
    inside = shapely.contains_xy(G, X.ravel(), Y.ravel()).reshape(ny, nx)
    return _dilate(np.pad(inside, ((0, 1), (0, 1))), 1)


def _dilate(M: NDArray[np.bool_], k: int) -> NDArray[np.bool_]:
    """M dilated by a (2k+1)^2 square (cells within Chebyshev distance k)."""
    if k <= 0 or not M.any():
        return M
    P = np.pad(M, k).astype(np.int64)
    c = np.pad(np.cumsum(P, axis=1), ((0, 0), (1, 0)))
    P = c[:, 2 * k + 1 :] - c[:, : -(2 * k + 1)]
    c = np.pad(np.cumsum(P, axis=0), ((1, 0), (0, 0)))
    return (c[2 * k + 1 :] - c[: -(2 * k + 1)]) > 0


def _correlate(A: NDArray[np.bool_], m: NDArray[np.bool_]) -> NDArray[np.float64]:
    """(R - r + 1, C - c + 1): for every top-left place of ``m`` (r, c) inside ``A`` (R, C),
    how many of its cells fall on cells of A (an FFT cross-correlation)."""
    R, C = A.shape
    r, c = m.shape
    shape = (R + r - 1, C + c - 1)
    fa = np.fft.rfft2(A.astype(np.float64), shape)
    fm = np.fft.rfft2(m.astype(np.float64), shape)
    full = np.fft.irfft2(fa * np.conj(fm), shape)
    return full[: R - r + 1, : C - c + 1]
