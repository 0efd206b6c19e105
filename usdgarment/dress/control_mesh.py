"""Fit a control mesh of buckling patches to the sewing patterns of each body part (Sec. 6.1).

For every body part (:func:`usdgarment.dress.body_parts`), per pattern:

1. *Axis frame.* The part's 3D major axis is mapped into the pattern through the
   per-triangle Jacobians of the flattening (area-weighted least squares), and the pattern
   is expressed in the frame (x across, y along that axis). ``make_pattern`` called with
   ``grain=part.axis`` already makes it +y; any other grain works too.
2. *Border split.* The outer outline (counter-clockwise) is cut at four corners into a
   bottom, right, top and left side. The sides are the runs of seam segments whose chord
   is steeper than 45 degrees (side seams, the two legs of a tube's own seam, a shirt's
   side seam + armhole); the leftmost run is the left side. Where that gives fewer than
   two runs (a sleeve whose steep armhole joins its two side seams, or whose top seam
   curves over the shoulder), the sides are the two seams to the part's other panels
   most aligned with the axis. Without two such runs the
   corners are the outline points extreme along the four diagonals of the bounding box.
3. *Smooth curves.* The bottom and top contours, as functions of x, are cleaned of dart
   notches by a morphological opening / closing (6 cm) and smoothed (Gaussian, 1.5 cm),
   keeping the corners. Intermediate curves are the Coons patch of the four sides, so
   that their ends run exactly along the side seams.
4. *Rows* (bottom to top): at parameter t the local radius is ``R_t = L_t / (2 pi)``,
   ``L_t`` the summed length of the part's curves at t (``2 pi R = l`` for one panel
   around the part, ``pi R = l`` for a front and a back panel of equal width); a part
   whose panels do not close around the body (``wrap = front``) uses ``L_t / pi``. The
   number of diamonds around the part, n, follows from Eq. 8 with the global R (mean of
   R_t). The diamond width is ``a_t = 2 pi R_t / n`` (= ``l_t / n`` for a single panel;
   each panel takes its share ``n_p`` of the n diamonds, ``a_t = l_t / n_p``) and the
   patch height ``2 b_t`` with b from Eq. 4 and Eq. 5 on the folded radius
   ``R_c = a / (2 sin(pi/n))``, ``b = R_c (1 - cos(pi/n))`` (as
   ``usdgarment.folds.cylinder``; Eq. 4 taken literally with R_t has no solution for
   n <= 3 and the triangles would not fold flat otherwise). t advances by
   ``2 b_t / H`` (H the mean height of the part's patterns); the row count is rounded and
   the steps scaled so that an integer number of rows fills the pattern. The b_t series is
   computed once per part and shared by all its panels (front and back rows then meet at
   the side seams).
5. *Columns*: on each control row the nodes are spaced at equal arc length, ``2 n_p + 1``
   of them (a patch is two grid cells wide, a diamond). Border nodes are snapped to the
   exact pattern edges: the side columns lie on the side polylines (at the same
   arc-length fraction on both panels of a seam), the bottom and top rows are projected
   onto the exact bottom and top contours.

6. *Sleeves* (arm parts, after the torso): "we adjust the number n of buckling primitives
   on the sleeves so that they fit with the buckling primitives on the body along the
   seams": the torso patch rows along the seam to each sleeve panel are counted (the
   torso's side nodes at patch-row centres whose nearest outline edge is a seam to that
   sleeve), c per panel; with m the integer closest to sum(c) / (Eq. 8's n), a sleeve panel
   gets round(c / m) patches across, one per m torso rows, and the arm's n is their sum.

Deviation: the grid is never periodic (a tube's two seam legs are two coincident border
columns, welded after evaluation by ``Dressing``).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from usdgarment.dress.body_parts import BodyPart
from usdgarment.folds.diamond import diamond_count
from usdgarment.geometry import arc_length as _arc
from usdgarment.patterns.pattern import Pattern

__all__ = ["ControlGrid", "fit_control_mesh"]

log = logging.getLogger(__name__)

_K = 257  # samples along a curve
_NOTCH_CM = 6.0
_SMOOTH_CM = 1.5


@dataclass(frozen=True, eq=False)
class ControlGrid:
    """The control mesh of one pattern (Sec. 6.1).

    Attributes
    ----------
    panel : panel id; name : panel name; part : body-part name.
    uv : (nr, nc, 2) float64, control nodes in the pattern's coordinates (cm), row 0 at the
        bottom (hem / cuff), column 0 on the left; nr = 2 rows + 1, nc = 2 n_p + 1.
    n_around : n of Eq. 8 for the part (diamonds around it).
    n_panel : n_p, diamonds (patches) across this panel.
    b : (rows,) float64, half-height b_i of each patch row in cm before the scaling to an
        integer number of rows (shared by all the part's panels).
    row_length : (nr,) float64, arc length l of each control row curve in cm.
    radius : the part's global radius R (cm) used in Eq. 8.
    closed : whether the part's panels close around the body (2 pi R = sum l).
    axis2 : (2,) unit direction of the part's axis in the pattern.

    Examples
    --------
    The grid of a 20 x 30 cm front-only panel (see :func:`fit_control_mesh`):

    >>> from usdgarment.dress import BodyPart
    >>> from usdgarment.folds import fabric
    >>> UV = np.array([[0.0, 0], [20, 0], [20, 30], [0, 30]])
    >>> front = Pattern("front", 0, UV, np.array([[0, 1, 2], [0, 2, 3]]), np.c_[UV, np.zeros(4)],
    ...                 np.arange(4), np.arange(2), (np.arange(4),), ())
    >>> torso = BodyPart("torso", (0,), np.array([0.0, 1.0, 0.0]), (1, 4))
    >>> (grid,) = fit_control_mesh([front], [torso], fabric("cotton").lam,
    ...                            closed={"torso": False})
    >>> grid.shape == grid.uv.shape[:2], grid.name, grid.part, grid.axis2.round(3).tolist()
    (True, 'front', 'torso', [0.0, 1.0])
    """

    panel: int
    name: str
    part: str
    uv: NDArray[np.float64]
    n_around: int
    n_panel: int
    b: NDArray[np.float64]
    row_length: NDArray[np.float64]
    radius: float
    closed: bool
    axis2: NDArray[np.float64]

    @property
    def shape(self) -> tuple[int, int]:
        return self.uv.shape[0], self.uv.shape[1]


# ---------------------------------------------------------------------- geometry helpers
def _at_fraction(P: NDArray, f: NDArray) -> NDArray[np.float64]:
    """Points at arc-length fractions ``f`` of the polyline P."""
    s = _arc(P)
    if s[-1] <= 0:
        return np.repeat(P[:1], len(f), axis=0)
    x = np.asarray(f) * s[-1]
    return np.stack([np.interp(x, s, P[:, k]) for k in range(P.shape[1])], axis=-1)


def _closest_on_polyline(Q: NDArray, P: NDArray) -> NDArray[np.float64]:
    """Closest point of the polyline P (k,2) to each point of Q (m,2)."""
    A, B = P[:-1], P[1:]
    AB = B - A
    L2 = np.maximum((AB * AB).sum(1), 1e-300)
    t = np.clip(((Q[:, None, :] - A[None]) * AB[None]).sum(-1) / L2[None], 0.0, 1.0)
    C = A[None] + t[..., None] * AB[None]
    d = ((C - Q[:, None, :]) ** 2).sum(-1)
    return C[np.arange(len(Q)), np.argmin(d, axis=1)]


def _envelope(P: NDArray, x: NDArray, top: bool, dx: float) -> NDArray[np.float64]:
    """Smooth y(x) of a contour polyline: extreme crossing, notches removed, smoothed."""
    A, B = P[:-1], P[1:]
    lo, hi = np.minimum(A[:, 0], B[:, 0]), np.maximum(A[:, 0], B[:, 0])
    X = np.clip(x, P[:, 0].min(), P[:, 0].max())
    inside = (X[:, None] >= lo[None]) & (X[:, None] <= hi[None])
    den = np.where(np.abs(B[:, 0] - A[:, 0]) > 1e-12, B[:, 0] - A[:, 0], 1.0)
    tt = np.clip((X[:, None] - A[None, :, 0]) / den[None], 0.0, 1.0)
    y = A[None, :, 1] + tt * (B[None, :, 1] - A[None, :, 1])
    y = np.where(inside, y, -np.inf if top else np.inf)
    y = y.max(axis=1) if top else y.min(axis=1)
    bad = ~np.isfinite(y)
    if bad.any():
        y[bad] = np.interp(X[bad], P[:, 0], P[:, 1])
    size = max(1, int(round(_NOTCH_CM / max(dx, 1e-9))))
    y = (ndimage.grey_closing if top else ndimage.grey_opening)(y, size=size, mode="nearest")
    return ndimage.gaussian_filter1d(y, _SMOOTH_CM / max(dx, 1e-9), mode="nearest")


class _Frame:
    """One pattern in its axis frame with its four sides and the Coons patch."""

    def __init__(self, pt: Pattern, axis3: NDArray, names: set | None = None):
        self.pt = pt
        g = pt.direction_from_3d(axis3)
        self.ey = g
        self.ex = np.array([g[1], -g[0]])
        self.c = pt.UV.mean(axis=0)
        X = self.to_frame(pt.UV)
        loop = pt.loops[0]
        P = X[loop]
        n = len(loop)
        pos = {int(v): i for i, v in enumerate(loop)}
        steep = np.zeros(n, bool)  # edge i = loop[i] -> loop[i+1]
        other = np.full(n, "", dtype=object)
        within = []  # (axis alignment, edges) of the seams to panels of the same part
        for sg in pt.segments:
            if sg.loop != 0 or sg.kind != "seam":
                continue
            edges = [pos[int(v)] for v in sg.vertices[:-1]]
            other[edges] = sg.other
            d = X[sg.vertices[-1]] - X[sg.vertices[0]]
            if abs(d[1]) > abs(d[0]):
                steep[edges] = True
            if names and sg.other in names:
                within.append((abs(d[1]) / max(float(np.hypot(*d)), 1e-12), edges))
        runs = self._runs(steep)
        if len(runs) < 2 and len(within) >= 2:
            # A sleeve whose armhole is steep (joining its two side seams into one run)
            # or whose top seam curves over the shoulder (not steep): its sides are the
            # two seams to the part's other panels most aligned with the axis.
            side = np.zeros(n, bool)
            for _, edges in sorted(within, key=lambda t: -t[0])[:2]:
                side[edges] = True
            runs = self._runs(side)
        self.has_sides = len(runs) >= 2
        self.sides_others: list[set] = []
        if len(runs) >= 2:
            mx = [P[np.arange(s, s + k + 1) % n, 0].mean() for s, k in runs]
            (rs, rk), (ls, lk) = runs[int(np.argmax(mx))], runs[int(np.argmin(mx))]
            BR, TR, TL, BL = rs, (rs + rk) % n, ls, (ls + lk) % n
            self.sides_others = [
                set(other[(st + np.arange(k)) % n]) for st, k in ((rs, rk), (ls, lk))
            ]
        else:
            lo, span = P.min(0), np.maximum(np.ptp(P, 0), 1e-9)
            Q = (P - lo) / span
            BL = int(np.argmin(Q[:, 0] + Q[:, 1]))
            BR = int(np.argmax(Q[:, 0] - Q[:, 1]))
            TR = int(np.argmax(Q[:, 0] + Q[:, 1]))
            TL = int(np.argmin(Q[:, 0] - Q[:, 1]))

        def path(a, b):
            k = (b - a) % n
            return P[(a + np.arange(k + 1)) % n]

        self.bottom = path(BL, BR)
        self.right = path(BR, TR)
        self.top = path(TR, TL)[::-1]
        self.left = path(TL, BL)[::-1]
        if self.bottom[:, 1].mean() > self.top[:, 1].mean():
            log.warning(
                "pattern %s: the bottom contour lies above the top; axis reversed?", pt.name
            )
        xb = np.linspace(self.bottom[0, 0], self.bottom[-1, 0], _K)
        xt = np.linspace(self.top[0, 0], self.top[-1, 0], _K)
        yb = _envelope(self.bottom, xb, False, abs(xb[1] - xb[0]))
        yt = _envelope(self.top, xt, True, abs(xt[1] - xt[0]))
        s = np.linspace(0.0, 1.0, _K)
        # Keep the corners exactly.
        yb += (1 - s) * (self.bottom[0, 1] - yb[0]) + s * (self.bottom[-1, 1] - yb[-1])
        yt += (1 - s) * (self.top[0, 1] - yt[0]) + s * (self.top[-1, 1] - yt[-1])
        self.B = np.stack([xb, yb], 1)
        self.T = np.stack([xt, yt], 1)
        self.s = s
        self.height = float(np.mean(np.linalg.norm(self.T - self.B, axis=1)))

    @staticmethod
    def _runs(flags: NDArray) -> list[tuple[int, int]]:
        """Cyclic runs of True as (start edge, edge count)."""
        n = len(flags)
        if flags.all():
            return [(0, n)]
        if not flags.any():
            return []
        start = int(np.flatnonzero(~flags)[0])
        runs, i = [], 0
        while i < n:
            k = (start + i) % n
            if flags[k]:
                j = i
                while j < n and flags[(start + j) % n]:
                    j += 1
                runs.append((k, j - i))
                i = j
            else:
                i += 1
        return runs

    def closes(self, names: set) -> bool:
        """Whether both sides hold a seam to one of the panels ``names``."""
        return len(self.sides_others) == 2 and all(so & names for so in self.sides_others)

    def label(self, X: NDArray) -> NDArray:
        """The seam partner (``Segment.other``, "" if none) of the outline edge nearest to
        each frame point of X (k,2)."""
        return self.pt.border_partner(self.from_frame(X))

    def to_frame(self, UV: NDArray) -> NDArray[np.float64]:
        D = UV - self.c
        return np.stack([D @ self.ex, D @ self.ey], axis=-1)

    def from_frame(self, X: NDArray) -> NDArray[np.float64]:
        return self.c + X[..., :1] * self.ex + X[..., 1:] * self.ey

    def curve(self, t: float) -> NDArray[np.float64]:
        """(K,2) intermediate curve at t (Coons patch of the four sides)."""
        L = _at_fraction(self.left, [t])[0]
        R = _at_fraction(self.right, [t])[0]
        s = self.s[:, None]
        BL, BR, TL, TR = self.B[0], self.B[-1], self.T[0], self.T[-1]
        return (
            (1 - t) * self.B
            + t * self.T
            + (1 - s) * L
            + s * R
            - ((1 - s) * (1 - t) * BL + s * (1 - t) * BR + (1 - s) * t * TL + s * t * TR)
        )

    def length(self, t: float) -> float:
        return float(_arc(self.curve(t))[-1])


def _b_of(R: float, n: int) -> float:
    """Patch half-height (Eq. 4, 5 on the folded radius of a = 2 pi R / n)."""
    a = 2.0 * np.pi * R / n
    Rc = a / (2.0 * np.sin(np.pi / n))
    return float(Rc * (1.0 - np.cos(np.pi / n)))


def fit_control_mesh(
    patterns: Sequence[Pattern],
    parts: Sequence[BodyPart],
    lam: float,
    *,
    closed: dict[str, bool] | None = None,
    max_rows: int = 200,
) -> tuple[ControlGrid, ...]:
    """Control grids of buckling patches on the patterns, one per pattern (Sec. 6.1).

    Parameters
    ----------
    patterns : the sewing patterns (``make_pattern``), any order; ``pattern.panel`` is
        looked up in ``parts``.
    parts : body parts with their panels and rest-pose axes (:func:`body_parts`).
    lam : the fabric's lambda, cm^0.5 (Eq. 7; ``usdgarment.folds.fabric(name).lam``).
    closed : per part name, whether its panels close around the body; by default a part
        is closed when every panel has two side seams and they all join panels of the part
        (a front and a back sewn at both sides, a tube sewn to itself), else open (a
        front-only garment: ``pi R = sum l``, n / 2 diamonds across).
    max_rows : cap on the patch rows per part.

    Returns
    -------
    One :class:`ControlGrid` per pattern, in the order of ``patterns``.

    Raises
    ------
    ValueError if a pattern's panel is in no part, lam is not positive, or a part is too
    thin for the fabric (Eq. 8 gives n < 2).

    Examples
    --------
    A flat 20 x 30 cm front-only panel of the torso in cotton: open, pi R = 20 cm gives
    R = 6.37 cm and Eq. 8 n = 6 diamonds around, so 3 patches (7 control columns)
    across; the grid spans the pattern, rows bottom to top:

    >>> from usdgarment.dress import BodyPart
    >>> from usdgarment.folds import fabric
    >>> UV = np.array([[0.0, 0], [20, 0], [20, 30], [0, 30]])
    >>> front = Pattern("front", 0, UV, np.array([[0, 1, 2], [0, 2, 3]]), np.c_[UV, np.zeros(4)],
    ...                 np.arange(4), np.arange(2), (np.arange(4),), ())
    >>> torso = BodyPart("torso", (0,), np.array([0.0, 1.0, 0.0]), (1, 4))
    >>> (grid,) = fit_control_mesh([front], [torso], fabric("cotton").lam,
    ...                            closed={"torso": False})
    >>> grid.shape, grid.n_around, grid.n_panel, round(grid.radius, 2), grid.closed
    ((35, 7), 6, 3, 6.37, False)
    >>> grid.uv.min(axis=(0, 1)).round(3).tolist(), grid.uv.max(axis=(0, 1)).round(3).tolist()
    ([0.0, 0.0], [20.0, 30.0])
    """
    if not (np.isfinite(lam) and lam > 0):
        raise ValueError(f"lam must be a positive number (cm^0.5), got {lam!r}")
    by_panel = {p: part for part in parts for p in part.panels}
    for pt in patterns:
        if pt.panel not in by_panel:
            raise ValueError(f"patterns: panel {pt.name} ({pt.panel}) is in no body part")
    out: dict[int, ControlGrid] = {}
    along_seams: dict[str, int] = {}  # torso patch rows along the seam to each panel
    for part in sorted(parts, key=lambda q: q.name != "torso"):
        pts = [pt for pt in patterns if pt.panel in part.panels]
        if not pts:
            continue
        frames = [_Frame(pt, part.axis, {q.name for q in pts}) for pt in pts]
        if closed is not None and part.name in closed:
            is_closed = bool(closed[part.name])
        else:
            names = {pt.name for pt in pts}
            is_closed = all(f.has_sides and f.closes(names) for f in frames)
        k = 2.0 * np.pi if is_closed else np.pi
        tt = np.linspace(0.0, 1.0, 21)
        Lt = np.array([sum(f.length(t) for f in frames) for t in tt])
        R_glob = float(Lt.mean() / k)
        n = diamond_count(lam, R_glob)
        H = float(np.mean([f.height for f in frames]))
        # March the rows up (Sec. 6.1): t += 2 b(t) / H.
        bs, steps, t = [], [], 0.0
        while t < 1.0 and len(steps) < max_rows:
            L = float(np.interp(t, tt, Lt))
            b = _b_of(L / k, n)
            bs.append(b)
            steps.append(2.0 * b / H)
            t += steps[-1]
        over = t - 1.0
        rows = len(steps) if over < 0.5 * steps[-1] else max(1, len(steps) - 1)
        steps = np.array(steps[:rows])
        T = np.concatenate([[0.0], np.cumsum(steps)]) / steps.sum()
        Trows = np.empty(2 * rows + 1)
        Trows[0::2] = T
        Trows[1::2] = 0.5 * (T[:-1] + T[1:])
        # Columns: each panel's share of the n diamonds around.
        lmid = np.array([f.length(0.5) for f in frames])
        total = lmid.sum() * (1.0 if is_closed else 2.0)
        share = n * lmid / total
        n_p = np.maximum(1, np.round(share)).astype(int)
        matched = [along_seams.get(f.pt.name, 0) for f in frames]
        if part.name != "torso" and all(m > 0 for m in matched):
            # Sleeves: one patch across per m torso patch rows along the armhole, m the
            # integer closest to the ratio of Eq. 8's diamond width to the torso rows.
            m = max(1, int(round(sum(matched) / max(int(n_p.sum()), 1))))
            n_p = np.maximum(1, np.round(np.array(matched) / m)).astype(int)
            n = int(n_p.sum()) if is_closed else int(2 * n_p.sum())
        log.info(
            "part %s: R = %.1f cm, n = %d, %d rows, panels %s x %s",
            part.name,
            R_glob,
            n,
            rows,
            [f.pt.name for f in frames],
            n_p.tolist(),
        )
        for f, npan in zip(frames, n_p, strict=True):
            nc = 2 * int(npan) + 1
            G = np.empty((len(Trows), nc, 2))
            lengths = np.empty(len(Trows))
            for i, t in enumerate(Trows):
                C = f.curve(float(t))
                lengths[i] = _arc(C)[-1]
                G[i] = _at_fraction(C, np.linspace(0.0, 1.0, nc))
            # Snap the border to the exact pattern edges.
            G[:, 0] = _at_fraction(f.left, Trows)
            G[:, -1] = _at_fraction(f.right, Trows)
            G[0, 1:-1] = _closest_on_polyline(G[0, 1:-1], f.bottom)
            G[-1, 1:-1] = _closest_on_polyline(G[-1, 1:-1], f.top)
            if part.name == "torso":
                for side in (0, -1):
                    for lab in f.label(G[1::2, side]):
                        if lab:
                            along_seams[lab] = along_seams.get(lab, 0) + 1
            out[f.pt.panel] = ControlGrid(
                panel=f.pt.panel,
                name=f.pt.name,
                part=part.name,
                uv=f.from_frame(G),
                n_around=int(n),
                n_panel=int(npan),
                b=np.array(bs[:rows]),
                row_length=lengths,
                radius=R_glob,
                closed=is_closed,
                axis2=f.ey.copy(),
            )
    return tuple(out[pt.panel] for pt in patterns)
