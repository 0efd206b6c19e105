"""Garment sketches as plain data: strokes as 2D polylines in the view plane."""

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

STROKE_KINDS = ("contour", "seam", "dart")
STROKE_SIDES = ("front", "back")


@dataclass(frozen=True, eq=False)
class Stroke:
    """One stroke of a sketch.

    Attributes
    ----------
    prim : prim path of the BasisCurves the stroke was read from (for error messages).
    kind : ``"contour"``, ``"seam"`` or ``"dart"``.
    side : ``"front"`` or ``"back"``: the view it was drawn over.
    points : (k,2) float64, the polyline in the view plane in cm: world (x, y) — the front
        view looks along -Z and the back view along +Z, both keep world x and y.
    pin : the garment vertices along this stroke keep their place (a waist line).

    Example
    -------
    >>> import numpy as np
    >>> s = Stroke("/Sketches/skirt/hem", "contour", "front", np.array([[-20.0, 60], [20, 60]]))
    >>> s.kind, s.side, s.points.shape, s.pin
    ('contour', 'front', (2, 2), False)
    """

    prim: str
    kind: str
    side: str
    points: NDArray[np.float64]
    pin: bool = False


@dataclass(frozen=True, eq=False)
class Sketch:
    """One ``GarmentSketch`` prim and its strokes.

    Attributes
    ----------
    prim : prim path of the GarmentSketch.
    file : the layer it was read from.
    name : the prim's name (the garment's name).
    strokes : the strokes under it, in namespace order.
    fabric : fabric name from the fabric library (``usdgarment.folds``).
    iterations : developable-approximation iterations (Sec. 4).
    wrap : ``"both"`` (front and back surfaces joined along the silhouettes) or
        ``"front"`` (a front surface only, e.g. a bra).
    offset : minimum distance of the rough surface from the body, cm.
    edge_length : target triangle edge length of the garment mesh, cm.
    body : prim path the sketch's body relationship targets ("" if not authored).
    """

    prim: str
    file: str
    name: str
    strokes: tuple[Stroke, ...]
    fabric: str = "cotton"
    iterations: int = 3
    wrap: str = "both"
    offset: float = 0.5
    edge_length: float = 2.0
    body: str = ""
    extra: dict = field(default_factory=dict)

    @classmethod
    def from_arrays(cls, name: str, strokes, **attributes) -> "Sketch":
        """A sketch made of arrays (no file).

        ``strokes``: ``(kind, side, points)`` or ``(kind, side, points, pin)`` tuples,
        ``points`` (k,2) cm in the view plane (world x, y), or :class:`Stroke` objects;
        ``attributes``: ``fabric``, ``iterations``, ``wrap``, ``offset``, ``edge_length``.
        Each stroke is named ``/<name>/stroke_<i>`` in messages.

        Example
        -------
        >>> import numpy as np
        >>> sk = Sketch.from_arrays(
        ...     "skirt", [("contour", "front", np.array([[0.0, 0], [20, 0], [20, 30]]))]
        ... )
        >>> sk.strokes[0].prim
        '/skirt/stroke_0'
        """
        made = []
        for i, s in enumerate(strokes):
            if isinstance(s, Stroke):
                made.append(s)
                continue
            kind, side, points, *rest = s
            if kind not in STROKE_KINDS or side not in STROKE_SIDES:
                raise ValueError(f"stroke {i}: kind {kind!r} / side {side!r} unknown")
            P = np.array(points, dtype=np.float64)
            if P.ndim != 2 or P.shape[1] != 2 or len(P) < 2:
                raise ValueError(f"stroke {i}: points must be (k,2) with k >= 2, got {P.shape}")
            made.append(Stroke(f"/{name}/stroke_{i}", kind, side, P, bool(rest and rest[0])))
        return cls(prim=f"/{name}", file="", name=name, strokes=tuple(made), **attributes)

    def of_kind(self, kind: str) -> tuple[Stroke, ...]:
        return tuple(s for s in self.strokes if s.kind == kind)
