"""Balance notches, dart notches and drill holes of a sewing pattern (paper Sec. 4.4, Fig. 4;
Sec. 7: the printed patterns are sewn into real garments, Fig. 12).

A seam is sewn by matching marks on its two pieces. ``balance_notches`` places them along
every seam segment at the same arc lengths on both pieces: arc length is measured on the
seam line of each piece from the seam's canonical end (the end whose garment vertex has
the lower index, which both pieces share since the garment is welded across its seams),
at multiples of ``L3 / n`` where ``L3`` is the seam's 3D length (the same on both sides)
and ``n = ceil(L3 / spacing)``, so no two notches are further apart than ``spacing``
(15 cm), plus one notch at each end of the seam. A seam between two back pieces gets
double notches (the trade's convention that tells the back from the front). A dart gets
one notch on each leg where it meets the seam line and a drill hole ``drill_inset`` (1 cm)
inside its point, on the dart's centre line.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from usdgarment.geometry import arc_length
from usdgarment.patterns.pattern import Pattern

NOTCH_SPACING_CM = 15.0
DRILL_INSET_CM = 1.0
DOUBLE_GAP_CM = 0.3  # distance between the two marks of a double notch


@dataclass(frozen=True)
class Notch:
    """A match mark on the seam line.

    Attributes
    ----------
    point : (2,) cm, on the seam line (sewing line) of the pattern.
    normal : (2,) unit, pointing out of the piece (the notch is cut through the allowance
        along it).
    kind : "balance" (inside a seam), "end" (a seam's end) or "dart" (a dart leg at the
        seam line).
    seam : the seam's or dart's name.
    arc : arc length (cm) along the seam segment's seam line from its canonical end.
    double : two marks ``DOUBLE_GAP_CM`` apart instead of one.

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
    >>> from usdgarment.patterns import balance_notches
    >>> n = balance_notches(left)[1]
    >>> n.kind, n.seam, n.point.tolist(), float(n.normal @ [1, 0]), n.arc, n.double
    ('balance', 'side', [10.0, 15.0], 1.0, 15.0, False)
    """

    point: NDArray[np.float64]
    normal: NDArray[np.float64]
    kind: str
    seam: str
    arc: float
    double: bool = False


def is_back(name: str) -> bool:
    """Whether a panel name says it is a back piece (``back``, ``sleeve_left_back``...)."""
    return "back" in name.split("_")


def seam_polyline(pattern: Pattern, vertices: NDArray) -> tuple[NDArray, float]:
    """The seam line of a segment, (k,2) cm, oriented from its canonical end (the end with
    the lower garment vertex index), and the segment's 3D length in cm."""
    P = pattern.UV[vertices]
    X = pattern.V[vertices]
    if pattern.vertices[vertices[-1]] < pattern.vertices[vertices[0]]:
        P, X = P[::-1], X[::-1]
    return P, float(np.linalg.norm(np.diff(X, axis=0), axis=1).sum())


def point_at(P: NDArray, s: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Point at arc length ``s`` along the polyline P (k,2) and the unit tangent there."""
    L = arc_length(P)
    s = float(np.clip(s, 0.0, L[-1]))
    k = int(np.clip(np.searchsorted(L, s, side="right"), 1, len(P) - 1))
    while k > 1 and L[k] - L[k - 1] <= 0:
        k -= 1
    a, b = P[k - 1], P[k]
    seg = max(L[k] - L[k - 1], 1e-300)
    t = (b - a) / max(np.linalg.norm(b - a), 1e-300)
    return a + (s - L[k - 1]) / seg * (b - a), t


def balance_notches(pattern: Pattern, spacing: float = NOTCH_SPACING_CM) -> list[Notch]:
    """Every notch of ``pattern`` (module docstring), in segment order, then arc length.

    Parameters
    ----------
    pattern : the pattern (cm).
    spacing : the largest distance (cm) between neighbouring notches of a seam, > 0.

    Examples
    --------
    Two flat 10 x 30 cm panels, mirror images through x = 0 sewn along it (their own xy
    is an exact flattening): the 30 cm seam gets a notch at each end and one in the
    middle, on the left pattern's right side x = 10 cm.

    >>> import numpy as np
    >>> from usdgarment.patterns import make_pattern
    >>> from usdgarment.sketch import GarmentMesh, Seam
    >>> V = np.array([[-10.0, 0, 0], [0, 0, 0], [10, 0, 0], [-10, 30, 0], [0, 30, 0], [10, 30, 0]])
    >>> F = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
    >>> side = Seam("side", "seam", (0, 1), np.array([[1, 4]]))
    >>> g = GarmentMesh(V, F, np.array([0, 0, 1, 1]), ("left", "right"), (side,))
    >>> left, right = (make_pattern(g, p, g.split_panel(p).V[:, :2]) for p in (0, 1))
    >>> [(n.kind, n.point.tolist()) for n in balance_notches(left)]
    [('end', [10.0, 0.0]), ('balance', [10.0, 15.0]), ('end', [10.0, 30.0])]
    >>> len(balance_notches(left, spacing=7.0))  # 5 gaps of 6 cm
    6
    """
    if not spacing > 0:
        raise ValueError(f"spacing must be > 0, got {spacing}")
    out: list[Notch] = []
    segs = [s for s in pattern.segments if s.loop == 0]
    for i, sg in enumerate(segs):
        if sg.kind == "seam":
            P, L3 = seam_polyline(pattern, sg.vertices)
            L2 = float(np.linalg.norm(np.diff(P, axis=0), axis=1).sum())
            if L2 <= 0:
                continue
            # The outward normal is the right of the loop direction; P may run backwards.
            flip = pattern.vertices[sg.vertices[-1]] < pattern.vertices[sg.vertices[0]]
            sign = -1.0 if flip else 1.0
            double = is_back(pattern.name) and is_back(sg.other)
            n = max(1, int(np.ceil(L3 / spacing - 1e-9)))
            arcs = [0.0] + [k * L3 / n for k in range(1, n) if k * L3 / n < L2] + [L2]
            for j, s in enumerate(arcs):
                p, t = point_at(P, s)
                kind = "end" if j in (0, len(arcs) - 1) else "balance"
                normal = sign * np.array([t[1], -t[0]])
                out.append(Notch(p, normal, kind, sg.name, float(s), double and kind != "end"))
        elif sg.kind == "dart":
            # Leg 1 starts at the seam line, leg 2 ends there.
            P = pattern.UV[sg.vertices]
            if sg.leg == 1:
                p, q = P[0], _neighbour_before(pattern, segs, i)
            else:
                p, q = P[-1], _neighbour_after(pattern, segs, i)
            if q is None:
                continue
            # Normal to the sewing line (which bridges the dart mouth) at the leg's end.
            t = p - q if sg.leg == 1 else q - p
            nt = np.linalg.norm(t)
            if nt <= 0:
                continue
            t = t / nt
            out.append(Notch(p.copy(), np.array([t[1], -t[0]]), "dart", sg.name, 0.0))
    return out


def _neighbour_before(pattern: Pattern, segs, i: int) -> NDArray | None:
    prev = segs[i - 1]
    if prev.kind == "dart" and prev.name == segs[i].name:
        return None
    return pattern.UV[prev.vertices[-2]] if len(prev.vertices) >= 2 else None


def _neighbour_after(pattern: Pattern, segs, i: int) -> NDArray | None:
    nxt = segs[(i + 1) % len(segs)]
    if nxt.kind == "dart" and nxt.name == segs[i].name:
        return None
    return pattern.UV[nxt.vertices[1]] if len(nxt.vertices) >= 2 else None


def drill_holes(pattern: Pattern, inset: float = DRILL_INSET_CM) -> list[tuple[str, NDArray]]:
    """(dart name, (2,) cm) of a drill hole ``inset`` cm inside the point of every dart, on
    the line from the point to the middle of the dart's mouth.

    Examples
    --------
    A flat 20 x 20 cm panel with a 10 cm dart down from the middle of its top border
    (closed: its own xy is the flattening): the hole is 1 cm above the point (10, 10) cm.

    >>> import numpy as np
    >>> from usdgarment.patterns import make_pattern
    >>> from usdgarment.sketch import GarmentMesh, Seam
    >>> x, y = (c.ravel() for c in np.meshgrid([0.0, 10, 20], [0.0, 10, 20]))
    >>> a = np.array([0, 1, 3, 4])
    >>> F = np.r_[np.c_[a, a + 1, a + 4], np.c_[a, a + 4, a + 3]]
    >>> dart = Seam("dart", "dart", (0, 0), np.array([[7, 4]]))
    >>> g = GarmentMesh(np.c_[x, y, 0 * x], F, np.zeros(8, int), ("front",), (dart,))
    >>> p = make_pattern(g, 0, g.split_panel(0).V[:, :2], grain=[0, 1])
    >>> [(name, P.tolist()) for name, P in drill_holes(p)]
    [('dart', [10.0, 11.0])]
    """
    out = []
    legs: dict[str, dict[int, NDArray]] = {}
    for sg in pattern.segments:
        if sg.kind == "dart":
            legs.setdefault(sg.name, {})[sg.leg] = sg.vertices
    for name in sorted(legs):
        got = legs[name]
        if 1 not in got or 2 not in got:
            continue
        apex = pattern.UV[got[1][-1]]
        mouth = 0.5 * (pattern.UV[got[1][0]] + pattern.UV[got[2][-1]])
        d = mouth - apex
        nd = np.linalg.norm(d)
        if nd <= 2 * inset:
            continue
        out.append((name, apex + inset * d / nd))
    return out
