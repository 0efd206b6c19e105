"""Cutting pieces from the patterns: mirror pairs, edge kinds, allowances, labels (paper
Sec. 4.4 and Sec. 7, the patterns printed and sewn into real garments, Fig. 12).

A cutting room cuts one piece per pattern, not one per panel: the left and right halves of
a mirror-symmetric garment (``usdgarment.sketch.mirror``) are one pattern cut twice from
fabric folded face to face, "cut 2 (mirror)", and a panel that is its own mirror image
about a straight line of its pattern is drawn as the half on one side of that line and
cut "on the fold" (``fold_half``). ``make_pieces`` finds those partners and folds from the
panels' 3D shapes (x -> -x), classifies every free border by where it lies on the garment
(``edge_kinds``) and gives each border its seam allowance by kind.
"""

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from usdgarment.patterns.pattern import Pattern, Segment, _border_loops, _start_at_change

# Border kinds and their default seam allowance (cm): seams, darts and every free border
# 1 cm except hems (3 cm, the usual turned-up hem of a skirt or trouser leg).
EDGE_KINDS = ("seam", "dart", "hem", "cuff", "neckline", "waist", "edge", "fold")
DEFAULT_ALLOWANCES = {
    "fold": 0.0,
    "seam": 1.0,
    "dart": 1.0,
    "hem": 3.0,
    "cuff": 1.0,
    "neckline": 1.0,
    "waist": 1.0,
    "edge": 1.0,
}
PIECE_MODES = ("pairs", "fold", "all")
MIRROR_TOLERANCE_CM = 1.0
# The fold line's largest distance from its chord: the flattening of a mirror-symmetric
# panel leaves its line of symmetry straight to about a millimetre.
FOLD_STRAIGHTNESS_CM = 0.25
MIRROR_AREA_TOLERANCE = 0.02


@dataclass(frozen=True, eq=False)
class Piece:
    """One piece to cut: a pattern, how many times and how, and its label.

    Attributes
    ----------
    pattern : the pattern drawn (cm).
    quantity : how many to cut (1, or 2 for a mirror pair).
    mirror : whether the pieces are cut as a mirrored pair ("cut 2 (mirror)").
    panels : the garment panels this piece stands for (the pattern's own first).
    kinds : border kind of every segment of ``pattern.segments`` (``EDGE_KINDS``).
    allowances : seam allowance (cm) per border kind.
    garment, size, fabric : label texts (the garment's name, the body it was made for,
        the fabric).
    fold : (2,2) cm, the ends of the fold line in the pattern's coordinates, or None.
    on_fold : whether ``pattern`` is the half of the panel cut on the fold (its border
        along ``fold`` is the fold, kind "fold"); False with a ``fold`` when the whole
        panel is drawn with the line it may be folded on.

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
    >>> from usdgarment.patterns import make_pieces
    >>> piece = make_pieces([left, right], garment="skirt")[0]
    >>> piece.name, piece.quantity, piece.mirror, piece.panels, piece.kinds
    ('left', 2, True, ('left', 'right'), ('seam', 'edge'))
    >>> piece.allowances["seam"], piece.allowances["hem"]
    (1.0, 3.0)
    """

    pattern: Pattern
    quantity: int = 1
    mirror: bool = False
    panels: tuple[str, ...] = ()
    kinds: tuple[str, ...] = ()
    allowances: Mapping[str, float] = field(default_factory=lambda: dict(DEFAULT_ALLOWANCES))
    garment: str = ""
    size: str = ""
    fabric: str = ""
    fold: NDArray[np.float64] | None = None
    on_fold: bool = False

    @property
    def name(self) -> str:
        return self.pattern.name

    @property
    def cut_text(self) -> str:
        """The cut count: cut 1, cut 2 (mirror), cut 1 on fold or cut 1 (or on fold)."""
        if self.on_fold:
            return f"cut {self.quantity} on fold"
        if self.fold is not None:
            return f"cut {self.quantity} (or on fold)"
        return f"cut {self.quantity}" + (" (mirror)" if self.mirror else "")

    def edge_allowances(self) -> NDArray[np.float64]:
        """(k,) cm, the allowance of each segment of ``pattern.segments``."""
        return np.array([float(self.allowances[k]) for k in self.kinds])


def check_allowances(allowances: Mapping[str, float]) -> dict[str, float]:
    """The allowances by kind (defaults for kinds not given); ValueError for an unknown
    kind or a value outside [0, 20] cm."""
    out = dict(DEFAULT_ALLOWANCES)
    for k, v in allowances.items():
        if k not in DEFAULT_ALLOWANCES:
            raise ValueError(f"unknown border kind {k!r}; known: {list(DEFAULT_ALLOWANCES)}")
        v = float(v)
        if not (np.isfinite(v) and 0.0 <= v <= 20.0):
            raise ValueError(f"allowance of {k} must be in [0, 20] cm, got {v}")
        out[k] = v
    return out


def edge_kinds(pattern: Pattern, *, top: str | None = None) -> tuple[str, ...]:
    """Border kind of every segment of ``pattern.segments``.

    Seams and darts keep their kind. Free borders ("cut" segments) of the outer outline
    are told apart by where they lie on the garment (3D, Y up): on a sleeve panel (name
    starting ``sleeve``) the free border farthest from the body's axis (largest mean |x|)
    is the cuff; on any other panel a free border in the lowest third of the panel's
    height (by its length-weighted mean y) is a hem, one in the top third the neckline
    when the panel is sewn to a sleeve, else the waist (or ``top`` when given). Free
    borders that run over more than half the panel's height, or lie in its middle third,
    are "edge" (a free border split by darts keeps one kind on every part).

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
    >>> [s.kind for s in left.segments], edge_kinds(left)
    (['seam', 'cut'], ('seam', 'edge'))
    """
    kinds = [s.kind if s.kind in ("seam", "dart", "fold") else "edge" for s in pattern.segments]
    free = [i for i, s in enumerate(pattern.segments) if s.kind == "cut" and s.loop == 0]
    if not free:
        return tuple(kinds)

    def mean(i: int) -> NDArray[np.float64]:
        X = pattern.V[pattern.segments[i].vertices]
        w = np.linalg.norm(np.diff(X, axis=0), axis=1)
        mid = 0.5 * (X[1:] + X[:-1])
        return (w[:, None] * mid).sum(0) / max(w.sum(), 1e-300)

    centre = {i: mean(i) for i in free}
    if pattern.name.split("_")[0] == "sleeve":
        cuff = max(free, key=lambda i: (abs(centre[i][0]), -i))
        kinds[cuff] = "cuff"
        return tuple(kinds)
    sleeves = any(s.kind == "seam" and s.other.startswith("sleeve") for s in pattern.segments)
    top_kind = top or ("neckline" if sleeves else "waist")
    y0, y1 = float(pattern.V[:, 1].min()), float(pattern.V[:, 1].max())
    span = max(y1 - y0, 1e-12)
    for i in free:
        Y = pattern.V[pattern.segments[i].vertices, 1]
        if np.ptp(Y) > 0.5 * span:
            continue  # runs down the side: an edge, not a hem or a top
        f = (centre[i][1] - y0) / span
        if f < 1.0 / 3.0:
            kinds[i] = "hem"
        elif f > 2.0 / 3.0:
            kinds[i] = top_kind
    return tuple(kinds)


def mirror_partner(a: Pattern, b: Pattern, tol: float = MIRROR_TOLERANCE_CM) -> bool:
    """Whether panel ``b`` is panel ``a`` mirrored through the plane x = 0 (3D shapes
    within ``tol`` cm, both ways, and pattern areas within ``MIRROR_AREA_TOLERANCE``).

    The tolerances allow for the few millimetres by which the developable approximation
    and the flattening break the symmetry of a mirrored sketch: the pair is cut from one
    pattern, so such differences do not reach the fabric.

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
    >>> mirror_partner(left, right), mirror_partner(left, left)
    (True, False)
    """
    area = max(a.area, b.area)
    if a is b or len(a.V) != len(b.V) or abs(a.area - b.area) > MIRROR_AREA_TOLERANCE * area:
        return False
    M = b.V * np.array([-1.0, 1.0, 1.0])
    if np.abs(np.median(a.V[:, 0])) < tol:  # on the mirror plane: its own mirror image
        return False
    d1, _ = cKDTree(a.V).query(M)
    d2, _ = cKDTree(M).query(a.V)
    return bool(max(d1.max(), d2.max()) <= tol)


def make_pieces(
    patterns: Sequence[Pattern],
    *,
    pieces: str = "pairs",
    allowances: Mapping[str, float] | None = None,
    garment: str = "",
    size: str = "",
    fabric: str = "",
) -> list[Piece]:
    """The pieces to cut from the garment's patterns.

    Parameters
    ----------
    patterns : one per panel, in panel order.
    pieces : "pairs": a panel whose mirror partner (``mirror_partner``) comes later is one
        piece "cut 2 (mirror)" and the partner is left out; a panel symmetric about a
        straight line (``fold_half``) stays whole, with that line drawn as the one it may
        be cut on, "cut 1 (or on fold)". "fold": the same, but such a panel is its half,
        "cut 1 on fold", and a mirror pair sewn to each other along a straight seam
        (``fold_along_seam``) is one panel "cut 1 on fold" about that seam. "all": one
        whole piece per panel.
    allowances : seam allowance (cm) per border kind (``DEFAULT_ALLOWANCES`` for the rest).
    garment, size, fabric : label texts.

    Returns
    -------
    The pieces, in panel order of the pattern each draws.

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
    >>> [(p.name, p.quantity) for p in make_pieces([left, right])]
    [('left', 2)]
    >>> [(p.name, p.quantity) for p in make_pieces([left, right], pieces="all")]
    [('left', 1), ('right', 1)]
    """
    if pieces not in PIECE_MODES:
        raise ValueError(f"pieces must be one of {PIECE_MODES}, got {pieces!r}")
    allow = check_allowances(allowances or {})
    taken: set[int] = set()
    out = []
    for i, pt in enumerate(patterns):
        if i in taken:
            continue
        partner = None
        if pieces != "all":
            partner = next(
                (
                    j
                    for j in range(i + 1, len(patterns))
                    if j not in taken and mirror_partner(pt, patterns[j])
                ),
                None,
            )
        names = (pt.name,)
        if partner is not None:
            taken.add(partner)
            names = (pt.name, patterns[partner].name)
        if partner is None:
            half = fold_half(pt) if pieces != "all" else None
        else:  # a pair sewn to each other along a straight seam: one piece on the fold
            half = fold_along_seam(pt, patterns[partner].name) if pieces == "fold" else None
        shown = pt if half is None or pieces != "fold" else half[0]
        out.append(
            Piece(
                pattern=shown,
                quantity=2 if partner is not None and shown is pt else 1,
                mirror=partner is not None and shown is pt,
                panels=names,
                kinds=edge_kinds(shown),
                allowances=allow,
                garment=garment,
                size=size,
                fabric=fabric,
                fold=None if half is None else half[1],
                on_fold=shown is not pt,
            )
        )
    return out


def fold_along_seam(
    pattern: Pattern, other: str, straight: float = FOLD_STRAIGHTNESS_CM
) -> tuple[Pattern, NDArray[np.float64]] | None:
    """``pattern`` with its seam to ``other`` (its mirror partner) turned into a fold.

    When the outer-outline seam segment(s) joining panel ``other`` form one segment that is
    straight within ``straight`` cm, the two panels are one piece cut on the fold along it:
    the segment becomes kind "fold" (its points laid onto the chord) and the fold line's
    ends (2,2) cm are returned with the pattern; None otherwise.
    """
    hits = [
        i
        for i, sg in enumerate(pattern.segments)
        if sg.kind == "seam" and sg.other == other and sg.loop == 0
    ]
    if len(hits) != 1:
        return None
    sg = pattern.segments[hits[0]]
    P = pattern.UV[sg.vertices]
    chord = P[-1] - P[0]
    length = np.linalg.norm(chord)
    if length <= 0:
        return None
    n = np.array([-chord[1], chord[0]]) / length
    off = (P - P[0]) @ n
    if np.abs(off).max() > straight:
        return None
    UV = pattern.UV.copy()
    UV[sg.vertices] -= off[:, None] * n
    segments = list(pattern.segments)
    segments[hits[0]] = Segment("fold", sg.vertices, sg.loop, sg.name)
    folded = dataclasses.replace(pattern, UV=UV, segments=tuple(segments))
    return folded, np.array([UV[sg.vertices[0]], UV[sg.vertices[-1]]])


def fold_half(
    pattern: Pattern, tol: float = MIRROR_TOLERANCE_CM, straight: float = FOLD_STRAIGHTNESS_CM
) -> tuple[Pattern, NDArray[np.float64]] | None:
    """The half of a panel that is its own mirror image (x -> -x), to cut on the fold.

    The panel qualifies when its 3D shape is its own mirror image within ``tol`` cm, the
    border between its triangles on either side of x = 0 (by centroid) is one edge line
    (``usdgarment.sketch.mirror`` makes the mesh so), and the image of that line in the
    pattern is straight within ``straight`` cm. Returns the x >= 0 half (the body's left)
    as a ``Pattern`` in the same coordinates, its border along the line a segment of kind
    "fold" (its points moved onto the line's chord, by at most ``straight``), and the
    fold line's ends (2,2) cm; None when the panel does not qualify.
    """
    V = pattern.V
    if np.abs(V[:, 0]).max() <= tol:
        return None
    M = V * np.array([-1.0, 1.0, 1.0])
    if cKDTree(V).query(M)[0].max() > tol:
        return None
    # The x >= 0 side by triangle centroids (the developable approximation moves the
    # vertices of the plane of symmetry by millimetres; the triangles are centimetres).
    left = V[pattern.F, 0].mean(axis=1) > 0.0
    if not left.any() or left.all():
        return None
    keep = np.unique(pattern.F[left])
    local = np.full(len(V), -1, np.int64)
    local[keep] = np.arange(len(keep))
    F = local[pattern.F[left]]
    try:
        loops = _border_loops(F, len(keep))
    except ValueError:
        return None
    if len(loops) != 1:
        return None
    loop = loops[0]
    # Label each border edge with the segment of the whole pattern it lies on, or -1.
    label = {}
    for si, sg in enumerate(pattern.segments):
        for a, b in zip(sg.vertices[:-1], sg.vertices[1:], strict=True):
            label[(int(a), int(b))] = si
    whole = keep[loop]
    codes = np.array(
        [label.get((int(a), int(b)), -1) for a, b in zip(whole, np.roll(whole, -1), strict=True)]
    )
    if np.count_nonzero(codes < 0) == 0:
        return None
    loop, codes = _start_at_change(loop, codes)
    bounds = np.flatnonzero(np.diff(codes)) + 1
    starts = np.concatenate([[0], bounds])
    ends = np.concatenate([bounds, [len(codes)]])
    closed = np.concatenate([loop, loop[:1]])
    segments = []
    fold = None
    for s0, s1 in zip(starts, ends, strict=True):
        verts = closed[s0 : s1 + 1].copy()
        code = int(codes[s0])
        if code < 0:
            if fold is not None:
                return None  # two fold runs: not one straight border
            fold = verts
            segments.append(Segment("fold", verts, 0))
        else:
            sg = pattern.segments[code]
            segments.append(Segment(sg.kind, verts, 0, sg.name, sg.other, sg.leg))
    UV = pattern.UV[keep]
    P = UV[fold]
    if np.abs(pattern.V[keep[fold], 0]).max() > tol:
        return None
    chord = P[-1] - P[0]
    length = np.linalg.norm(chord)
    if length <= 0:
        return None
    n = np.array([-chord[1], chord[0]]) / length
    off = (P - P[0]) @ n
    if np.abs(off).max() > straight:
        return None
    UV = UV.copy()
    UV[fold] -= off[:, None] * n  # laid straight: the fold of the fabric is
    half = Pattern(
        name=pattern.name,
        panel=pattern.panel,
        UV=UV,
        F=F,
        V=pattern.V[keep],
        vertices=pattern.vertices[keep],
        faces=pattern.faces[left],
        loops=(loop,),
        segments=tuple(segments),
        angle=pattern.angle,
        mirrored=pattern.mirrored,
    )
    return half, np.array([P[0], P[-1]])


def single_piece(pattern: Pattern, seam_allowance_cm: float = 1.0) -> Piece:
    """One piece "cut 1" of ``pattern`` with the same allowance on every border."""
    allow = check_allowances({k: seam_allowance_cm for k in DEFAULT_ALLOWANCES})
    return Piece(pattern, panels=(pattern.name,), kinds=edge_kinds(pattern), allowances=allow)
