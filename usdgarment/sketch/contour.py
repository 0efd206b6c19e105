"""Chain the contour strokes of a sketch into one closed loop (Sec. 3, after [TCH04]).

The user draws the garment's outline as one or more contour strokes; consecutive strokes
meet end to end (within ``tolerance`` cm, either direction). The loop is returned
counter-clockwise in the view plane, as pieces that keep the stroke each came from, so
that the later steps can classify each piece as a boundary or a silhouette line.
"""

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from usdgarment.errors import InputError
from usdgarment.sketch._geometry import _self_crossings, _signed_area, quantise
from usdgarment.sketch.strokes import Sketch, Stroke


class ContourPiece(NamedTuple):
    """One contour stroke as a piece of the loop: ``points`` (k,2) cm in loop order.

    Example
    -------
    >>> import numpy as np
    >>> import usdgarment as ug
    >>> corners = np.array([[-20.0, 90], [20, 90], [15, 110], [-15, 110]])  # a skirt, cm
    >>> sketch = ug.Sketch.from_arrays(
    ...     "skirt", [("contour", "front", corners[[i, (i + 1) % 4]]) for i in range(4)]
    ... )
    >>> piece = chain_contour(sketch)[1]
    >>> piece.stroke, piece.points.tolist()  # stroke 1 of the sketch, in loop order
    (1, [[20.0, 90.0], [15.0, 110.0]])
    """

    stroke: int
    points: NDArray[np.float64]


def chain_contour(sketch: Sketch, tolerance: float = 1.0) -> tuple[ContourPiece, ...]:
    """The contour strokes of ``sketch`` chained end to end into one closed loop.

    Parameters
    ----------
    sketch : the sketch; its strokes of kind ``"contour"`` are chained. They must all be
        on one side (the front and the back of a garment share one outline in the view
        plane, which keeps world x and y for both views).
    tolerance : largest gap in cm between the end of a stroke and the start of the next.

    Returns
    -------
    The pieces in loop order, counter-clockwise in (x, y); piece ``i`` ends where piece
    ``i + 1`` starts (the joint is the mean of the two stroke ends), the last ends where the
    first starts. ``stroke`` indexes ``sketch.strokes``.

    Raises
    ------
    InputError : no contour stroke, contour strokes on both sides, a stroke with fewer
        than two points or non-finite points, a stroke that crosses itself, a loop that
        does not close (named by the stroke whose end is loose), contour strokes left over
        after the loop closed, or two contour strokes that cross each other.

    Example
    -------
    >>> import numpy as np
    >>> import usdgarment as ug
    >>> corners = np.array([[-20.0, 90], [20, 90], [15, 110], [-15, 110]])  # a skirt, cm
    >>> sketch = ug.Sketch.from_arrays(
    ...     "skirt", [("contour", "front", corners[[i, (i + 1) % 4]]) for i in range(4)]
    ... )
    >>> pieces = chain_contour(sketch)
    >>> [p.stroke for p in pieces], pieces[0].points.tolist()
    ([0, 1, 2, 3], [[-20.0, 90.0], [20.0, 90.0]])
    """
    idx = [i for i, s in enumerate(sketch.strokes) if s.kind == "contour"]
    if not idx:
        raise InputError("the sketch has no contour stroke", file=sketch.file, prim=sketch.prim)
    sides = {sketch.strokes[i].side for i in idx}
    if len(sides) > 1:
        odd = next(i for i in idx if sketch.strokes[i].side != sketch.strokes[idx[0]].side)
        raise InputError(
            "contour strokes are drawn on both the front and the back view: the front and "
            "the back of a garment share one outline, draw all its contour strokes on one "
            "side",
            file=sketch.file,
            prim=sketch.strokes[odd].prim,
        )
    pts = {i: _stroke_points(sketch, sketch.strokes[i]) for i in idx}
    for i in idx:
        P = pts[i]
        closed = len(idx) == 1 and np.linalg.norm(P[0] - P[-1]) <= tolerance
        _check_simple(sketch, sketch.strokes[i], P[:-1] if closed else P, closed)

    order = [(idx[0], False)]
    used = {idx[0]}
    while True:
        last, rev = order[-1]
        end = pts[last][0] if rev else pts[last][-1]
        start = pts[idx[0]][0]
        cand = [(np.linalg.norm(pts[j][0] - end), j, False) for j in idx if j not in used]
        cand += [(np.linalg.norm(pts[j][-1] - end), j, True) for j in idx if j not in used]
        close_gap = np.linalg.norm(start - end)
        best = min(cand) if cand else None
        if (len(order) > 1 or len(idx) == 1) and close_gap <= tolerance:
            if best is None or close_gap <= best[0]:
                break
        if best is None or best[0] > tolerance:
            gap = min(close_gap, best[0]) if best is not None else close_gap
            raise InputError(
                f"the contour does not close: the end of this stroke at "
                f"({end[0]:.1f}, {end[1]:.1f}) cm is {gap:.1f} cm from the start of any "
                f"other contour stroke (tolerance {tolerance:g} cm)",
                file=sketch.file,
                prim=sketch.strokes[last].prim,
            )
        order.append((best[1], best[2]))
        used.add(best[1])
    left = [j for j in idx if j not in used]
    if left:
        raise InputError(
            "this contour stroke is not part of the garment's closed outline (one closed "
            "loop of contour strokes per GarmentSketch)",
            file=sketch.file,
            prim=sketch.strokes[left[0]].prim,
        )

    pieces = [pts[j][::-1].copy() if r else pts[j].copy() for j, r in order]
    n = len(pieces)
    for k in range(n):
        nxt = pieces[(k + 1) % n]
        joint = 0.5 * (pieces[k][-1] + nxt[0])
        pieces[k][-1] = joint
        nxt[0] = joint
    strokes = [j for j, _ in order]
    loop = np.concatenate([p[:-1] for p in pieces])
    owner = np.concatenate([np.full(len(p) - 1, s) for p, s in zip(pieces, strokes, strict=False)])
    crossing = _self_crossings(loop, closed=True)
    if len(crossing):
        a, b = owner[crossing[0]]
        raise InputError(
            "the contour crosses itself here"
            + ("" if a == b else f" (with {sketch.strokes[b].prim})"),
            file=sketch.file,
            prim=sketch.strokes[a].prim,
        )
    if _signed_area(loop) < 0:
        pieces = [p[::-1].copy() for p in pieces[::-1]]
        strokes = strokes[::-1]
    return tuple(ContourPiece(s, p) for s, p in zip(strokes, pieces, strict=False))


def _stroke_points(sketch: Sketch, stroke: Stroke) -> NDArray[np.float64]:
    P = np.asarray(stroke.points, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 2 or len(P) < 2:
        raise InputError(
            f"a stroke needs at least two (x, y) points, this one has {len(P)}",
            file=sketch.file,
            prim=stroke.prim,
        )
    if not np.isfinite(P).all():
        raise InputError("the stroke has non-finite points", file=sketch.file, prim=stroke.prim)
    P = quantise(P)  # float noise far below the grid changes nothing downstream
    keep = np.concatenate([[True], np.linalg.norm(np.diff(P, axis=0), axis=1) > 1e-6])
    P = P[keep]
    if len(P) < 2:
        raise InputError(
            "the stroke's points all coincide: it needs two distinct points",
            file=sketch.file,
            prim=stroke.prim,
        )
    return P


def _check_simple(sketch: Sketch, stroke: Stroke, P: NDArray, closed: bool) -> None:
    if len(_self_crossings(P, closed=closed)):
        raise InputError("the stroke crosses itself", file=sketch.file, prim=stroke.prim)
