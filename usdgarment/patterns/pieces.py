"""Cutting pieces from the patterns: mirror pairs, edge kinds, allowances, labels (paper
Sec. 4.4 and Sec. 7, the patterns printed and sewn into real garments, Fig. 12).

A cutting room cuts one piece per pattern, not one per panel: the left and right halves of
a mirror-symmetric garment (``usdgarment.sketch.mirror``) are one pattern cut twice from
fabric folded face to face, "cut 2 (mirror)". ``make_pieces`` finds those partners from
the panels' 3D shapes (one is the other mirrored through x = 0), classifies every free
border by where it lies on the garment (``edge_kinds``) and gives each border its seam
allowance by kind.
"""

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from usdgarment.patterns.pattern import Pattern

# Border kinds and their default seam allowance (cm): seams, darts and every free border
# 1 cm except hems (3 cm, the usual turned-up hem of a skirt or trouser leg).
EDGE_KINDS = ("seam", "dart", "hem", "cuff", "neckline", "waist", "edge")
DEFAULT_ALLOWANCES = {
    "seam": 1.0,
    "dart": 1.0,
    "hem": 3.0,
    "cuff": 1.0,
    "neckline": 1.0,
    "waist": 1.0,
    "edge": 1.0,
}
MIRROR_TOLERANCE_CM = 1.0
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

    @property
    def name(self) -> str:
        return self.pattern.name

    @property
    def cut_text(self) -> str:
        """ "cut 1" or "cut 2 (mirror)"."""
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
    is the cuff; on any other panel the lowest free border (smallest mean y) is the hem
    and the highest the neckline when the panel is sewn to a sleeve, else the waist (or
    ``top`` when given). Other free borders are "edge".
    """
    kinds = [s.kind if s.kind in ("seam", "dart") else "edge" for s in pattern.segments]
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
    mid_y = float(pattern.V[:, 1].mean())
    low = min(free, key=lambda i: (centre[i][1], i))
    high = max(free, key=lambda i: (centre[i][1], -i))
    if low == high:
        kinds[low] = "hem" if centre[low][1] < mid_y else top_kind
    else:
        kinds[low], kinds[high] = "hem", top_kind
    return tuple(kinds)


def mirror_partner(a: Pattern, b: Pattern, tol: float = MIRROR_TOLERANCE_CM) -> bool:
    """Whether panel ``b`` is panel ``a`` mirrored through the plane x = 0 (3D shapes
    within ``tol`` cm, both ways, and pattern areas within ``MIRROR_AREA_TOLERANCE``).

    The tolerances allow for the few millimetres by which the developable approximation
    and the flattening break the symmetry of a mirrored sketch: the pair is cut from one
    pattern, so such differences do not reach the fabric."""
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
        piece "cut 2 (mirror)" and the partner is left out; "all": one piece per panel.
    allowances : seam allowance (cm) per border kind (``DEFAULT_ALLOWANCES`` for the rest).
    garment, size, fabric : label texts.

    Returns
    -------
    The pieces, in panel order of the pattern each draws.
    """
    if pieces not in ("pairs", "all"):
        raise ValueError(f"pieces must be 'pairs' or 'all', got {pieces!r}")
    allow = check_allowances(allowances or {})
    taken: set[int] = set()
    out = []
    for i, pt in enumerate(patterns):
        if i in taken:
            continue
        partner = None
        if pieces == "pairs":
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
        out.append(
            Piece(
                pattern=pt,
                quantity=2 if partner is not None else 1,
                mirror=partner is not None,
                panels=names,
                kinds=edge_kinds(pt),
                allowances=allow,
                garment=garment,
                size=size,
                fabric=fabric,
            )
        )
    return out


def single_piece(pattern: Pattern, seam_allowance_cm: float = 1.0) -> Piece:
    """One piece "cut 1" of ``pattern`` with the same allowance on every border."""
    allow = check_allowances({k: seam_allowance_cm for k in DEFAULT_ALLOWANCES})
    return Piece(pattern, panels=(pattern.name,), kinds=edge_kinds(pattern), allowances=allow)
