"""A sewing pattern as an SVG file at 1:1 scale (paper Sec. 4.4, Fig. 4; Sec. 7 "print the
corresponding 2D patterns")."""

import logging
from os import PathLike
from pathlib import Path as FsPath
from xml.sax.saxutils import escape

from usdgarment.patterns import _drawing
from usdgarment.patterns.pattern import Pattern
from usdgarment.patterns.pieces import Piece

log = logging.getLogger(__name__)


def write_svg(
    pattern: Pattern | Piece, path: str | PathLike, *, seam_allowance_cm: float | None = None
) -> None:
    """Write a pattern or a piece as an SVG drawing at true size.

    The document's ``width``/``height`` are in mm and its ``viewBox`` matches them, so one
    user unit is 1 mm. It holds the cut line (the sewing outline offset outward by
    ``seam_allowance_cm``, solid), the seam line (the pattern outline, where the stitches
    go, dashed; dart mouths bridged since darts are stitched, not cut), the dart legs
    (red, dash-dot), one label per seam naming the panel it is sewn to and the seam's
    length, notches (match marks) at both ends of every seam, the panel name and
    area, the grain arrow (vertical: ``make_pattern`` turns the grain to +y) and a 10 cm
    scale bar (``id="scale-bar"``, exactly 100 user units long) with cm ticks.
    Numbers are written with 3 decimals, so the file is a pure function of its input.

    Parameters
    ----------
    pattern : the pattern (UV in cm), drawn as one piece "cut 1", or a ``Piece`` (its
        allowances and label).
    path : output file.
    seam_allowance_cm : for a bare pattern, the allowance of every border in cm (0: cut
        on the seam line; 1 when None). Must be None for a ``Piece``.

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
    >>> import os, tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as out:
    ...     write_svg(left, os.path.join(out, "a.svg"))
    ...     write_svg(left, os.path.join(out, "b.svg"))
    ...     a, b = (Path(os.path.join(out, f)).read_text() for f in ("a.svg", "b.svg"))
    >>> a == b, 'id="scale-bar"' in a
    (True, True)
    """
    d = _drawing.layout(pattern, seam_allowance_cm)
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="{d.width:.3f}mm" '
        f'height="{d.height:.3f}mm" viewBox="0 0 {d.width:.3f} {d.height:.3f}">',
        f"<title>{escape(d.name)}: sewing pattern at 1:1, units mm</title>",
    ]
    groups: dict[str, list[str]] = {}
    for p in d.paths:
        pts = " ".join(f"{x:.3f},{y:.3f}" for x, y in p.points)
        tag = "polygon" if p.closed else "polyline"
        groups.setdefault(p.style, []).append(f'<{tag} points="{pts}"/>')
    scale_bar = next(i for i, p in enumerate(d.paths) if p.style == "scale")
    for style, (width, dash, colour) in _drawing.STYLES.items():
        if style not in groups:
            continue
        dash_attr = f' stroke-dasharray="{dash[0]:.3f} {dash[1]:.3f}"' if dash else ""
        out.append(
            f'<g id="{style}" fill="none" stroke="{colour}" stroke-width="{width:.3f}"'
            f' stroke-linejoin="round"{dash_attr}>'
        )
        items = groups[style]
        if style == "scale":
            x0, y0 = d.paths[scale_bar].points[0]
            x1, y1 = d.paths[scale_bar].points[1]
            items[0] = (
                f'<line id="scale-bar" x1="{x0:.3f}" y1="{y0:.3f}" x2="{x1:.3f}" y2="{y1:.3f}"/>'
            )
        out += items
        out.append("</g>")
    out.append(
        '<g id="labels" font-family="Helvetica, Arial, sans-serif" fill="#000000"'
        ' text-anchor="middle" dominant-baseline="central">'
    )
    for t in d.texts:
        rot = f' transform="rotate({-t.angle:.3f} {t.x:.3f} {t.y:.3f})"' if t.angle else ""
        anchor = "" if t.anchor == "middle" else f' text-anchor="{t.anchor}"'
        out.append(
            f'<text x="{t.x:.3f}" y="{t.y:.3f}" font-size="{t.size:.3f}"{anchor}{rot}>'
            f"{escape(t.text)}</text>"
        )
    out += ["</g>", "</svg>", ""]
    FsPath(path).write_text("\n".join(out), encoding="utf-8")
    log.info("wrote %s (%.0f x %.0f mm)", path, d.width, d.height)
