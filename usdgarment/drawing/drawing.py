"""A garment drawing as plain data: named strokes in world (X, Y) cm and the sketch's settings.

The same content as a ``GarmentSketch`` prim (Sec. 3: contour, seam and dart strokes drawn
over the front or the back view), independent of USD and of SVG.
"""

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

KINDS = ("contour", "seam", "dart")
SIDES = ("front", "back")
WRAPS = ("both", "front")

# The settings every bundled example starts from (examples/README.md); the edge length
# and iteration count are the ones a new garment of about a skirt's size does well with.
SKETCH_DEFAULTS: dict[str, object] = {
    "fabric": "cotton",
    "iterations": 15,
    "wrap": "both",
    "offset": 0.5,
    "edgeLength": 2.0,
}

# Stroke colours of the template's legend (sRGB): black contour, red seam, blue dart.
KIND_COLOURS = {"contour": "#000000", "seam": "#d91a1a", "dart": "#1a4de6"}

#: Panel colours of the previews and the editor, (6,3) RGB in [0, 1]; panel ``p``
#: takes row ``p % 6`` (red, blue, green, yellow, purple, teal).
PANEL_RGB = np.array(
    [
        [0.86, 0.33, 0.30],
        [0.30, 0.50, 0.86],
        [0.35, 0.72, 0.38],
        [0.92, 0.75, 0.25],
        [0.62, 0.38, 0.78],
        [0.25, 0.75, 0.78],
    ]
)
PANEL_RGB.setflags(write=False)


@dataclass(frozen=True, eq=False)
class DrawnStroke:
    """One stroke: ``points`` (k,2) float64, world (X, Y) in cm, on the view ``side``.

    ``source`` says where it came from, for messages (a prim path, an SVG ``#id``).

    Example
    -------
    >>> import numpy as np
    >>> s = DrawnStroke("hem", "contour", "front", np.array([[-20.0, 90], [20, 90]]))
    >>> s.kind, s.side, s.pin
    ('contour', 'front', False)
    """

    name: str
    kind: str
    side: str
    points: NDArray[np.float64]
    pin: bool = False
    source: str = ""


@dataclass(frozen=True, eq=False)
class Drawing:
    """A garment's strokes and settings.

    Attributes
    ----------
    name : the garment's name (the GarmentSketch prim's name).
    strokes : in drawing order (the order of the prims under the sketch).
    settings : any of ``fabric``, ``iterations``, ``wrap``, ``offset`` (cm) and
        ``edgeLength`` (cm); missing ones take ``SKETCH_DEFAULTS``.

    Example
    -------
    >>> import numpy as np
    >>> from usdgarment.drawing import Drawing, DrawnStroke
    >>> corners = np.array([[-20.0, 90], [20, 90], [15, 110], [-15, 110]])  # a skirt, cm
    >>> names = ["hem", "side_r", "waist", "side_l"]
    >>> drawing = Drawing("skirt", tuple(
    ...     DrawnStroke(n, "contour", "front", np.array([corners[i], corners[(i + 1) % 4]]))
    ...     for i, n in enumerate(names)
    ... ))
    >>> [s.name for s in drawing.strokes], drawing.strokes[0].points.tolist()
    (['hem', 'side_r', 'waist', 'side_l'], [[-20.0, 90.0], [20.0, 90.0]])
    """

    name: str
    strokes: tuple[DrawnStroke, ...]
    settings: dict = field(default_factory=dict)

    def resolved_settings(self) -> dict:
        """``settings`` completed with ``SKETCH_DEFAULTS``, in a fixed key order."""
        return {k: self.settings.get(k, v) for k, v in SKETCH_DEFAULTS.items()}
