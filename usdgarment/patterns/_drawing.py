"""A pattern laid out as a 1:1 drawing in mm (page coordinates, y down) for SVG and PDF.

Private: ``write_svg`` and ``write_pdf`` both render this, so the two files show the same
lines and labels.
"""

import logging
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from usdgarment.geometry import arc_length
from usdgarment.patterns.notches import DOUBLE_GAP_CM, balance_notches, drill_holes
from usdgarment.patterns.pattern import Pattern
from usdgarment.patterns.pieces import Piece, single_piece

log = logging.getLogger(__name__)

MM_PER_CM = 10.0
SCALE_BAR_MM = 100.0

# style -> (stroke width mm, dash (on, off) mm or None, colour)
STYLES = {
    "cut": (0.5, None, "#000000"),
    "seam": (0.3, (4.0, 2.0), "#404040"),
    "dart": (0.3, (1.5, 1.0), "#b00000"),
    "fold": (0.5, (10.0, 2.0), "#0000b0"),
    "grain": (0.35, None, "#000000"),
    "scale": (0.3, None, "#000000"),
    "notch": (0.3, None, "#000000"),
    "drill": (0.3, None, "#b00000"),
}
DRILL_RADIUS_MM = 1.5
LABEL_SIZE_MM = 8.0
INFO_SIZE_MM = 3.5


@dataclass(frozen=True)
class Path:
    points: NDArray[np.float64]  # (k,2) mm, y down
    closed: bool
    style: str


@dataclass(frozen=True)
class Text:
    x: float  # mm, centre of the text
    y: float
    size: float  # mm (font size)
    angle: float  # degrees, counter-clockwise as seen on the page
    text: str
    anchor: str = "middle"  # "middle": (x, y) is the text's centre; "start": its left end


@dataclass
class Drawing:
    """A piece drawn at 1:1 in mm, y down; ``label`` is where its name is written and
    ``grain`` the two ends of its grain line; ``drills`` the drill-hole centres."""

    name: str
    width: float  # mm
    height: float  # mm
    paths: list[Path] = field(default_factory=list)
    texts: list[Text] = field(default_factory=list)
    label: tuple[float, float] = (0.0, 0.0)
    grain: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0))
    drills: list[tuple[float, float]] = field(default_factory=list)

    def cut_line(self) -> NDArray[np.float64]:
        """(k,2) mm, the closed cut line (the piece's boundary)."""
        return next(p.points for p in self.paths if p.style == "cut")

    def moved(self, dx: float, dy: float) -> "Drawing":
        """The same drawing translated by (dx, dy) mm."""
        off = np.array([dx, dy])
        return Drawing(
            self.name,
            self.width,
            self.height,
            [Path(p.points + off, p.closed, p.style) for p in self.paths],
            [Text(t.x + dx, t.y + dy, t.size, t.angle, t.text, t.anchor) for t in self.texts],
            (self.label[0] + dx, self.label[1] + dy),
            tuple((a + dx, b + dy) for a, b in self.grain),
            [(a + dx, b + dy) for a, b in self.drills],
        )


def layout(
    pattern: Pattern | Piece,
    seam_allowance_cm: float | None = None,
    *,
    scale_bar: bool = True,
    margin_cm: float = 1.0,
) -> Drawing:
    """Lines and labels of a piece at 1:1 (mm): cut line (the sewing outline offset by
    each border's allowance, corners mitred or squared), sewing line, darts, notches,
    drill holes, grain line, labels, and (``scale_bar``) a 10 cm scale bar below it.

    A bare ``Pattern`` is drawn as ``single_piece(pattern, seam_allowance_cm)`` (1 cm when
    None); a ``Piece`` with its own allowances (``seam_allowance_cm`` must then be None).
    """
    if isinstance(pattern, Piece):
        if seam_allowance_cm is not None:
            raise ValueError("seam_allowance_cm is given by the piece's allowances")
        piece = pattern
    else:
        sa = 1.0 if seam_allowance_cm is None else float(seam_allowance_cm)
        if not (np.isfinite(sa) and 0.0 <= sa <= 20.0):
            raise ValueError(f"seam_allowance_cm must be in [0, 20], got {seam_allowance_cm}")
        piece = single_piece(pattern, sa)
    pattern = piece.pattern
    seg_allow = piece.edge_allowances()
    sewing, owner = sewing_outline(pattern, segment_of_edge=True)
    d_edge = seg_allow[owner]
    cut = offset_polygon(sewing, d_edge) if np.any(d_edge > 0) else sewing
    lo = np.minimum(cut.min(axis=0), pattern.UV.min(axis=0))
    hi = np.maximum(cut.max(axis=0), pattern.UV.max(axis=0))
    margin = float(margin_cm)
    bar_band = 3.0 if scale_bar else 0.0  # cm below the piece for the scale bar
    width = hi[0] - lo[0] + 2 * margin
    if scale_bar:
        width = max(width, SCALE_BAR_MM / MM_PER_CM + 2 * margin)
    height = hi[1] - lo[1] + 2 * margin + bar_band

    def page(P: NDArray) -> NDArray[np.float64]:
        P = np.asarray(P, dtype=np.float64).reshape(-1, 2)
        return np.stack([P[:, 0] - lo[0] + margin, hi[1] + margin - P[:, 1]], 1) * MM_PER_CM

    d = Drawing(pattern.name, round(width * MM_PER_CM, 3), round(height * MM_PER_CM, 3))
    d.paths.append(Path(page(cut), True, "cut"))
    if np.any(d_edge > 0):
        d.paths.append(Path(page(sewing), True, "seam"))
    for li in range(1, len(pattern.loops)):
        kinds = {s.kind for s in pattern.segments if s.loop == li}
        if kinds != {"dart"}:
            d.paths.append(Path(page(pattern.outline(li)), True, "seam"))
    for seg in pattern.segments:
        if seg.kind == "dart":
            d.paths.append(Path(page(pattern.UV[seg.vertices]), False, "dart"))
    if piece.fold is not None:
        d.paths.append(Path(page(piece.fold), False, "fold"))
    _seam_labels(d, piece, page)
    _notches(d, piece, page)
    _drills(d, pattern, page)
    _centre(d, piece, page)
    if scale_bar:
        # Scale bar: exactly SCALE_BAR_MM long, ticks every centimetre.
        x0, y0 = margin * MM_PER_CM, d.height - 1.2 * MM_PER_CM
        d.paths.append(Path(np.array([[x0, y0], [x0 + SCALE_BAR_MM, y0]]), False, "scale"))
        for k in range(11):
            tick = 3.0 if k % 5 == 0 else 1.5
            xk = x0 + k * MM_PER_CM
            d.paths.append(Path(np.array([[xk, y0 - tick], [xk, y0]]), False, "scale"))
        d.texts.append(Text(x0 + SCALE_BAR_MM / 2, y0 + 4.0, 3.5, 0.0, "10 cm (100 mm) at 1:1"))
    return d


def sewing_outline(pattern: Pattern, *, segment_of_edge: bool = False):
    """(k,2) cm, the outer loop with every dart from the border closed over its mouth.

    A dart is stitched, not cut: the cut line runs straight across the dart mouth, and the
    dart legs are drawn inside the piece. With ``segment_of_edge`` also (k,) int64: the
    index into ``pattern.segments`` of the segment each outline edge (point i to i+1)
    starts on (a bridged dart mouth belongs to the dart's first leg).
    """
    loop = pattern.loops[0]
    pos = np.empty(int(loop.max()) + 1, np.int64)
    pos[loop] = np.arange(len(loop))
    drop = np.zeros(len(loop), bool)
    owner = np.zeros(len(loop), np.int64)
    segs = [(i, s) for i, s in enumerate(pattern.segments) if s.loop == 0]
    for k, (si, s) in enumerate(segs):
        owner[pos[s.vertices[:-1]]] = si
        if s.kind != "dart":
            continue
        drop[pos[s.vertices[1:-1]]] = True
        nxt = segs[(k + 1) % len(segs)][1]
        if s.leg == 1 and nxt.kind == "dart" and nxt.name == s.name and nxt.leg == 2:
            drop[pos[s.vertices[-1]]] = True  # the apex
    if segment_of_edge:
        return pattern.UV[loop[~drop]], owner[~drop]
    return pattern.UV[loop[~drop]]


def offset_polygon(P: NDArray, d, miter_limit: float = 2.0) -> NDArray[np.float64]:
    """Offset the counter-clockwise polygon ``P`` (k,2) outward by ``d`` >= 0: one number,
    or (k,) numbers, one per edge P[i] -> P[i+1]; counter-clockwise (j,2) result.

    The cut line is the boundary of the union of the piece, one band per edge (the edge
    moved out by its allowance) and, at every convex corner, the corner between the two
    bands: mitred (the two offset edges run on until they meet), or squared off, square to
    the corner's bisector, where the mitre would reach further than ``miter_limit`` times
    the larger allowance from the corner; never rounded. Where the allowance changes along
    a straight line the cut line steps. A notch narrower than twice the allowance is
    filled; concave corners keep the allowance all round (the bands overlap there).
    """
    import shapely

    P = np.asarray(P, dtype=np.float64)
    D = np.broadcast_to(np.asarray(d, dtype=np.float64), (len(P),)).copy()
    keep = np.linalg.norm(P - np.roll(P, 1, axis=0), axis=1) > 1e-9
    if not keep.all():  # a dropped P[i] merges edge i-1 into edge i
        D = D[np.roll(keep, -1)]
        P = P[keep]
    E = np.roll(P, -1, axis=0) - P
    T = E / np.linalg.norm(E, axis=1)[:, None]
    N = np.stack([T[:, 1], -T[:, 0]], 1)  # right of the direction = outside of a CCW loop
    Nin, Tin, Din = np.roll(N, 1, axis=0), np.roll(T, 1, axis=0), np.roll(D, 1)
    turn = Tin[:, 0] * T[:, 1] - Tin[:, 1] * T[:, 0]
    parts = [shapely.Polygon(P).buffer(0)]
    Pn = np.roll(P, -1, axis=0)
    for i in range(len(P)):
        if D[i] > 0:
            parts.append(shapely.Polygon([P[i], Pn[i], Pn[i] + D[i] * N[i], P[i] + D[i] * N[i]]))
        if turn[i] <= 1e-12 or max(Din[i], D[i]) <= 0:
            continue
        a = P[i] + Din[i] * Nin[i]  # end of the offset edge coming in
        b = P[i] + D[i] * N[i]  # start of the offset edge going out
        r = b - a
        s = (r[0] * T[i, 1] - r[1] * T[i, 0]) / turn[i]
        m = a + s * Tin[i]
        reach = miter_limit * max(Din[i], D[i])
        dist = float(np.linalg.norm(m - P[i]))
        if dist <= reach:
            corner = [P[i], a, m, b]
        else:  # squared: cut across the mitre at ``reach`` from the corner
            B = (m - P[i]) / dist
            corner = [P[i], a]
            for base, t in ((a, Tin[i]), (b, T[i])):
                tb = float(t @ B)
                u = (reach - (base - P[i]) @ B) / tb if abs(tb) > 1e-12 else 0.0
                corner.append(base + u * t)
            corner.append(b)
        # The convex hull: the corner fan stays whole when the offset lines meet behind
        # an edge's end (very different allowances at a shallow corner).
        parts.append(shapely.MultiPoint(np.array(corner)).convex_hull)
    region = shapely.union_all(parts)
    if region.geom_type != "Polygon":
        region = max(region.geoms, key=lambda g: g.area)
    ring = shapely.Polygon(region.exterior).simplify(0.0)
    Q = np.asarray(ring.exterior.coords)[:-1]
    if _area(Q) < 0:
        Q = Q[::-1]
    # Start at the lowest, then leftmost point (GEOS may start the ring anywhere).
    k = int(np.lexsort((Q[:, 0], Q[:, 1]))[0])
    return np.roll(Q, -k, axis=0)


def _crossings(Q: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Proper crossings of non-adjacent edges of the closed polygon Q: (i, j, s, t) with
    i < j and the point Q[i] + s (Q[i+1] - Q[i]) = Q[j] + t (Q[j+1] - Q[j])."""
    k = len(Q)
    empty = np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0), np.zeros(0)
    if k < 4:
        return empty
    A, D = Q, np.roll(Q, -1, axis=0) - Q
    i, j = np.triu_indices(k, 2)
    ok = ~((i == 0) & (j == k - 1))
    i, j = i[ok], j[ok]
    den = D[i, 0] * D[j, 1] - D[i, 1] * D[j, 0]
    R = A[j] - A[i]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (R[:, 0] * D[j, 1] - R[:, 1] * D[j, 0]) / den
        t = (R[:, 0] * D[i, 1] - R[:, 1] * D[i, 0]) / den
    eps = 1e-12
    hit = (np.abs(den) > 1e-300) & (s > eps) & (s < 1 - eps) & (t > eps) & (t < 1 - eps)
    return i[hit], j[hit], s[hit], t[hit]


def _first_crossing(Q: NDArray) -> tuple[int, int, NDArray] | None:
    """First proper crossing (smallest i, then j) of two non-adjacent edges of Q."""
    i, j, s, _ = _crossings(Q)
    if len(i) == 0:
        return None
    D = np.roll(Q, -1, axis=0) - Q
    return int(i[0]), int(j[0]), Q[i[0]] + s[0] * D[i[0]]


def _area(P: NDArray) -> float:
    Q = np.roll(P, -1, axis=0)
    return float(0.5 * np.sum(P[:, 0] * Q[:, 1] - Q[:, 0] * P[:, 1]))


def _along(P: NDArray) -> tuple[NDArray, NDArray, float] | None:
    """Midpoint, unit tangent at it and length of the polyline P (k,2)."""
    L = arc_length(P)
    if L[-1] <= 0:
        return None
    k = int(np.clip(np.searchsorted(L, L[-1] / 2), 1, len(P) - 1))
    a, b = P[k - 1], P[k]
    f = (L[-1] / 2 - L[k - 1]) / max(L[k] - L[k - 1], 1e-12)
    return a + f * (b - a), (b - a) / max(np.linalg.norm(b - a), 1e-300), float(L[-1])


def _upright(t: NDArray) -> float:
    angle = float(np.degrees(np.arctan2(t[1], t[0])))
    if angle > 90.0:
        angle -= 180.0
    elif angle <= -90.0:
        angle += 180.0
    return round(angle, 3)


def _seam_labels(d: Drawing, piece: Piece, page) -> None:
    """Along every seam: the panel it is sewn to and its length; along every named free
    border (hem, cuff, neckline, waist): its kind and allowance; beside every dart's point:
    its name."""
    pattern = piece.pattern
    legs: dict[str, dict[int, NDArray]] = {}
    if piece.fold is not None:
        t = piece.fold[1] - piece.fold[0]
        t = t / np.linalg.norm(t)
        inward = np.array([-t[1], t[0]])  # into the piece from a fold on its border
        # (beside a line across the whole piece: the side away from the label)
        side = 1.5 if piece.on_fold else -1.0 * np.sign(inward[0] or 1.0)
        at = 0.5 * (piece.fold[0] + piece.fold[1]) + side * inward
        text = "CUT ON FOLD" if piece.on_fold else "fold line: may be cut on the fold"
        x, y = page(at)[0]
        d.texts.append(Text(float(x), float(y), 5.0, _upright(t), text))
    for seg, kind in zip(pattern.segments, piece.kinds, strict=True):
        if seg.kind == "dart":
            legs.setdefault(seg.name, {})[seg.leg] = seg.vertices
            continue
        if kind in ("edge", "fold"):
            continue
        got = _along(pattern.UV[seg.vertices])
        if got is None:
            continue
        mid, t, length = got
        inward = np.array([-t[1], t[0]])  # left of a CCW border = inside
        if seg.kind == "seam":
            text = f"seam {seg.name}: sew to {seg.other} ({length:.1f} cm)"
        else:
            text = f"{kind} ({piece.allowances[kind]:.1f} cm allowance)"
        x, y = page(mid + 1.0 * inward)[0]
        d.texts.append(Text(float(x), float(y), 3.5, _upright(t), text))
    for name in sorted(legs):
        got = legs[name]
        if 1 not in got:
            continue
        apex = pattern.UV[got[1][-1]]
        mouth = pattern.UV[got[1][0]]
        if 2 in got:
            mouth = 0.5 * (mouth + pattern.UV[got[2][-1]])
        u = apex - mouth
        nu = np.linalg.norm(u)
        if nu <= 0:
            continue
        # Beyond the point, inside the piece, written level so it reads.
        x, y = page(apex + 1.5 * u / nu)[0]
        text = f"dart {name}"
        d.texts.append(Text(float(x), float(y), 3.5, 0.0, text))


def _notches(d: Drawing, piece: Piece, page) -> None:
    """Balance, end and dart notches (``usdgarment.patterns.notches``): a tick from the
    seam line out through the allowance, square to the seam; two ticks for a double."""
    pattern = piece.pattern
    allowance = {
        s.name: piece.allowances[k]
        for s, k in zip(pattern.segments, piece.kinds, strict=True)
        if s.kind in ("seam", "dart")
    }
    gap = DOUBLE_GAP_CM / 2
    for n in balance_notches(pattern):
        length = allowance.get(n.seam, 0.0) or 0.5
        t = np.array([-n.normal[1], n.normal[0]])
        for off in (-gap, gap) if n.double else (0.0,):
            p = n.point + off * t
            d.paths.append(Path(page(np.array([p, p + length * n.normal])), False, "notch"))


def _drills(d: Drawing, pattern: Pattern, page) -> None:
    """A drill hole: a small circle with a cross through it."""
    r = DRILL_RADIUS_MM
    ang = 2 * np.pi * np.arange(16) / 16
    ring = r * np.stack([np.cos(ang), np.sin(ang)], 1)
    for _, p in drill_holes(pattern):
        c = page(p)[0]
        d.drills.append((float(c[0]), float(c[1])))
        d.paths.append(Path(c + ring, True, "drill"))
        d.paths.append(Path(np.array([c - [2 * r, 0], c + [2 * r, 0]]), False, "drill"))
        d.paths.append(Path(np.array([c - [0, 2 * r], c + [0, 2 * r]]), False, "drill"))


def label_lines(piece: Piece) -> list[str]:
    """The piece's label below its name: garment, body (size), fabric, cut count, grain."""
    lines = []
    if piece.garment:
        lines.append(f"garment: {piece.garment}")
    if piece.size:
        lines.append(f"size: {piece.size}")
    if piece.fabric:
        lines.append(f"fabric: {piece.fabric}")
    lines.append(piece.cut_text)
    if len(piece.panels) > 1 and piece.on_fold:
        lines.append(f"{' and '.join(piece.panels)} in one, unfolded")
    elif len(piece.panels) > 1:
        lines.append(f"the same piece as {', '.join(piece.panels[1:])} (its mirror image)")
    allow = sorted(
        {f"{k} {piece.allowances[k]:.1f}" for k in piece.kinds if k not in ("dart", "fold")}
    )
    lines.append(f"allowances (cm): {', '.join(allow)}")
    lines.append(f"area {piece.pattern.area:.1f} cm2 - grain along the arrow")
    return lines


def _centre(d: Drawing, piece: Piece, page) -> None:
    """Panel name, piece data and the grain arrow at an interior point of the piece."""
    pattern = piece.pattern
    UV, F = pattern.UV, pattern.F
    C = UV[F].mean(axis=1)
    A = np.abs(
        (UV[F[:, 1], 0] - UV[F[:, 0], 0]) * (UV[F[:, 2], 1] - UV[F[:, 0], 1])
        - (UV[F[:, 2], 0] - UV[F[:, 0], 0]) * (UV[F[:, 1], 1] - UV[F[:, 0], 1])
    )
    centroid = (A[:, None] * C).sum(0) / A.sum()
    if piece.fold is not None and not piece.on_fold:
        # The line of symmetry runs through the centroid: the grain and label go beside it.
        centroid = centroid + [0.12 * pattern.size[0], 0.0]
    inside = C[np.argmin(np.linalg.norm(C - centroid, axis=1))]
    x, y = page(inside)[0]
    h = pattern.size[1] * MM_PER_CM
    half = max(min(0.3 * h, 150.0), 10.0)
    top, bot = np.array([x, y - half]), np.array([x, y + half])
    d.grain = ((float(top[0]), float(top[1])), (float(bot[0]), float(bot[1])))
    d.label = (float(x), float(y))
    d.paths.append(Path(np.array([top, bot]), False, "grain"))
    for tip, s in ((top, 1.0), (bot, -1.0)):
        head = np.array([tip + [-2.0, 5.0 * s], tip, tip + [2.0, 5.0 * s]])
        d.paths.append(Path(head, False, "grain"))
    # Texts start 4 mm right of the grain line.
    rows = [(-6.0, LABEL_SIZE_MM, pattern.name)]
    rows += [(2.0 + 4.5 * k, INFO_SIZE_MM, t) for k, t in enumerate(label_lines(piece))]
    for dy, size, text in rows:
        d.texts.append(Text(float(x) + 4.0, float(y) + dy, size, 0.0, text, "start"))
    d.texts.append(Text(float(x) - 3.0, float(y) + half / 2, 3.0, 90.0, "GRAIN"))
