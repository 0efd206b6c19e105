"""The drawing sheet: where the front and back views of the mannequin sit on an SVG page.

The sheet is the sketching surface of Sec. 3 (the paper's designer draws over a front and
a back view of the mannequin) laid out for drawing programs. One SVG user unit is one
millimetre of the world. The page holds two views side by side, both at 1:1:

- the **front view** (left; the camera looks along -Z, the mannequin faces us):
  ``x_svg = front_x0 + 10 X``, ``y_svg = y0 - 10 Y``;
- the **back view** (right; the camera looks along +Z, mirrored as seen from behind, so
  the mannequin's left, +X, is on the left of the page):
  ``x_svg = back_x0 - 10 X``, ``y_svg = y0 - 10 Y``;

with world X, Y in cm (Y up; the floor is Y = 0). A stroke's points in a ``Sketch`` keep
world (X, Y) on both sides, as ``usdgarment.sketch.Stroke`` says.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

MM_PER_CM = 10.0
SIDES = ("front", "back")


@dataclass(frozen=True)
class Sheet:
    """The page layout of the two views (all page lengths in mm = SVG user units).

    Attributes
    ----------
    x_half : the views cover world X in [-x_half, x_half] cm.
    y_lo, y_hi : the views cover world Y in [y_lo, y_hi] cm.
    margin : page margin round each view, mm.
    legend : height of the legend band under the views, mm.

    Example
    -------
    >>> sheet = Sheet(x_half=80.0, y_lo=-10.0, y_hi=180.0)
    >>> sheet.margin, sheet.legend  # mm
    (10.0, 30.0)
    """

    x_half: float
    y_lo: float
    y_hi: float
    margin: float = 10.0
    legend: float = 30.0

    @property
    def view_width(self) -> float:
        """Width of one view on the page, mm."""
        return 2.0 * self.x_half * MM_PER_CM

    @property
    def view_height(self) -> float:
        """Height of one view on the page, mm."""
        return (self.y_hi - self.y_lo) * MM_PER_CM

    @property
    def width(self) -> float:
        """Page width, mm."""
        return 3.0 * self.margin + 2.0 * self.view_width

    @property
    def height(self) -> float:
        """Page height, mm."""
        return 2.0 * self.margin + self.view_height + self.legend

    @property
    def front_x0(self) -> float:
        """Page x of world X = 0 in the front view, mm."""
        return self.margin + self.x_half * MM_PER_CM

    @property
    def back_x0(self) -> float:
        """Page x of world X = 0 in the back view, mm."""
        return 2.0 * self.margin + self.view_width + self.x_half * MM_PER_CM

    @property
    def y0(self) -> float:
        """Page y of world Y = 0 (the floor), mm."""
        return self.margin + self.y_hi * MM_PER_CM

    def view_box(self, side: str) -> tuple[float, float, float, float]:
        """``(x, y, width, height)`` of a view's rectangle on the page, mm."""
        x = self.margin if _side(side) == "front" else 2.0 * self.margin + self.view_width
        return (x, self.margin, self.view_width, self.view_height)

    def to_page(self, P: ArrayLike, side: str) -> NDArray[np.float64]:
        """World (X, Y) cm (k,2) -> page (x, y) mm (k,2) in the view ``side``."""
        P = _points(P, "P")
        s = 1.0 if _side(side) == "front" else -1.0
        x0 = self.front_x0 if s > 0 else self.back_x0
        return np.column_stack([x0 + s * MM_PER_CM * P[:, 0], self.y0 - MM_PER_CM * P[:, 1]])

    def to_world(self, Q: ArrayLike, side: str) -> NDArray[np.float64]:
        """Page (x, y) mm (k,2) -> world (X, Y) cm (k,2) in the view ``side``."""
        Q = _points(Q, "Q")
        s = 1.0 if _side(side) == "front" else -1.0
        x0 = self.front_x0 if s > 0 else self.back_x0
        return np.column_stack([s * (Q[:, 0] - x0) / MM_PER_CM, (self.y0 - Q[:, 1]) / MM_PER_CM])

    def side_at(self, Q: ArrayLike) -> NDArray[np.object_]:
        """(k,) ``"front"``, ``"back"`` or None: the view holding each page point (mm)."""
        Q = _points(Q, "Q")
        out = np.full(len(Q), None, dtype=object)
        for side in SIDES:
            out[self.in_view(Q, side)] = side
        return out

    def in_view(self, Q: ArrayLike, side: str) -> NDArray[np.bool_]:
        """(k,) True where the page points Q (k,2) mm lie in the view's rectangle."""
        Q = _points(Q, "Q")
        x, y, w, h = self.view_box(side)
        return (Q[:, 0] >= x) & (Q[:, 0] <= x + w) & (Q[:, 1] >= y) & (Q[:, 1] <= y + h)

    def as_dict(self) -> dict[str, float]:
        """The five numbers that define the sheet (written into the SVG's metadata)."""
        return {
            "x_half": self.x_half,
            "y_lo": self.y_lo,
            "y_hi": self.y_hi,
            "margin": self.margin,
            "legend": self.legend,
        }


def sheet_for_body(points: ArrayLike, *, ease: float = 10.0) -> Sheet:
    """The sheet framing a body's rest points (n,3) cm with ``ease`` cm round them.

    The bounds are rounded out to whole 10 cm so that bodies of nearly the same size get
    the same sheet (a drawing made on one template stays valid for the other).

    Example
    -------
    >>> from usdgarment.body import capsule_body
    >>> from usdgarment.drawing import sheet_for_body
    >>> sheet = sheet_for_body(capsule_body().points)  # 133 cm wide, 170 cm tall
    >>> sheet
    Sheet(x_half=80.0, y_lo=-10.0, y_hi=180.0, margin=10.0, legend=30.0)
    """
    P = np.asarray(points, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] < 2 or len(P) == 0 or not np.isfinite(P).all():
        raise ValueError(f"points must be a finite (n,3) array, got shape {P.shape}")
    x_half = 10.0 * np.ceil((np.abs(P[:, 0]).max() + ease) / 10.0)
    y_lo = 10.0 * np.floor((min(P[:, 1].min(), 0.0) - ease) / 10.0)
    y_hi = 10.0 * np.ceil((P[:, 1].max() + ease) / 10.0)
    return Sheet(float(x_half), float(y_lo), float(y_hi))


def _side(side: str) -> str:
    if side not in SIDES:
        raise ValueError(f"side must be 'front' or 'back', got {side!r}")
    return side


def _points(P: ArrayLike, name: str) -> NDArray[np.float64]:
    P = np.asarray(P, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 2:
        raise ValueError(f"{name} must have shape (k,2), got {P.shape}")
    return P
