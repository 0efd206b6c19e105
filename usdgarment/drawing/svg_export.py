"""Writing a drawing (or an empty template) as an SVG sheet, one user unit = 1 mm.

The layout is ``usdgarment.drawing.sheet.Sheet``'s; the SVG carries its own mapping in a
``<desc>`` (words) and a ``<metadata>`` (the sheet's numbers and the sketch's settings),
so that ``read_drawing`` needs nothing else. Layers are Inkscape layers (``<g>`` with
``inkscape:groupmode="layer"`` and a label): a locked ``template`` layer (the body's
shading and outline, the world frame, the colour legend) and, per view, ``<side>
contour``, ``<side> seam`` and ``<side> dart`` layers holding one ``<path>`` per stroke
(``id`` = the stroke's name; ``usdgarment:pin="true"`` on pinned strokes;
``usdgarment:order`` the stroke's place in the sketch, which the layers do not keep).
"""

from collections.abc import Sequence
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from usdgarment.drawing.drawing import KIND_COLOURS, KINDS, SIDES, Drawing
from usdgarment.drawing.sheet import MM_PER_CM, Sheet
from usdgarment.drawing.template import BodyPicture

NS = "urn:usdgarment:drawing:1"
STROKE_WIDTH_MM = 3.0


def _num(v: float, digits: int = 6) -> str:
    """A number with ``digits`` decimals and no trailing zeros (1e-6 mm keeps float32 cm)."""
    s = f"{float(v):.{digits}f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def path_data(Q: np.ndarray) -> str:
    """``M x,y L x,y ...`` of a page polyline Q (k,2) mm."""
    pts = [f"{_num(x)},{_num(y)}" for x, y in np.asarray(Q, dtype=np.float64)]
    return "M " + pts[0] + ("" if len(pts) == 1 else " L " + " ".join(pts[1:]))


def mapping_text(sheet: Sheet) -> str:
    """The words of the ``<desc>``: how page coordinates map to the world.

    Example
    -------
    >>> from usdgarment.body import capsule_body
    >>> from usdgarment.drawing import sheet_for_body
    >>> sheet = sheet_for_body(capsule_body().points)  # 133 cm wide, 170 cm tall
    >>> print(mapping_text(sheet)[:60])
    usdgarment drawing sheet. One SVG user unit is 1 mm of the w
    """
    return (
        "usdgarment drawing sheet. One SVG user unit is 1 mm of the world (world in cm, "
        "Y up, the mannequin faces +Z, its left is +X; the floor is Y = 0). "
        f"Left: the front view (looking along -Z): x = {_num(sheet.front_x0)} + 10 X, "
        f"y = {_num(sheet.y0)} - 10 Y. "
        f"Right: the back view (looking along +Z, mirrored as seen from behind: +X is to "
        f"the left): x = {_num(sheet.back_x0)} - 10 X, y = {_num(sheet.y0)} - 10 Y. "
        f"Each view covers X in [{_num(-sheet.x_half)}, {_num(sheet.x_half)}] cm and Y in "
        f"[{_num(sheet.y_lo)}, {_num(sheet.y_hi)}] cm. Draw each stroke as a path in the "
        "layer of its view and kind (front contour, front seam, front dart, back contour, "
        "back seam, back dart) or in the legend's colour (black contour, red seam, blue "
        'dart); a path with usdgarment:pin="true" is pinned (a waist line).'
    )


def drawing_svg(
    sheet: Sheet,
    drawing: Drawing | None = None,
    *,
    pictures: Sequence[BodyPicture] = (),
    body_file: str = "",
) -> str:
    """The SVG text of a sheet with the body's pictures and the drawing's strokes.

    Parameters
    ----------
    sheet : the page layout.
    drawing : the strokes and settings; None for an empty template (its layers empty).
    pictures : the body's views (``body_pictures``), drawn in the locked template layer.
    body_file : the body stage's path, recorded in the metadata (informative).

    Returns
    -------
    str : a standalone SVG 1.1 document; the same arguments give the same text.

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
    >>> from usdgarment.body import capsule_body
    >>> from usdgarment.drawing import sheet_for_body
    >>> sheet = sheet_for_body(capsule_body().points)  # 133 cm wide, 170 cm tall
    >>> svg = drawing_svg(sheet, drawing)
    >>> svg.startswith("<?xml"), "hem" in svg
    (True, True)
    """
    W, H = sheet.width, sheet.height
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" '
        f'xmlns:xlink="http://www.w3.org/1999/xlink" '
        f'xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" '
        f'xmlns:sodipodi="http://sodipodi.sourceforge.net/DTD/sodipodi-0.dtd" '
        f'xmlns:usdgarment="{NS}" version="1.1" '
        f'width="{_num(W)}mm" height="{_num(H)}mm" viewBox="0 0 {_num(W)} {_num(H)}">',
        f"<title>{escape('usdgarment drawing' + (': ' + drawing.name if drawing else ''))}"
        "</title>",
        f"<desc>{escape(mapping_text(sheet))}</desc>",
        "<metadata>",
        "<usdgarment:sheet "
        + " ".join(f'{k}="{_num(v)}"' for k, v in sheet.as_dict().items())
        + f" body={quoteattr(body_file)}/>",
    ]
    if drawing is not None:
        attrs = " ".join(
            f"{k}={quoteattr(_setting(v))}" for k, v in drawing.resolved_settings().items()
        )
        out.append(f"<usdgarment:sketch name={quoteattr(drawing.name)} {attrs}/>")
    out.append("</metadata>")
    out += _template_layer(sheet, pictures)
    strokes = drawing.strokes if drawing is not None else ()
    for side in SIDES:
        out.append(f'<g id="{side}" inkscape:groupmode="layer" inkscape:label="{side}">')
        for kind in KINDS:
            out.append(
                f'<g id="{side}-{kind}" inkscape:groupmode="layer" '
                f'inkscape:label="{side} {kind}" style="fill:none;stroke:{KIND_COLOURS[kind]};'
                f"stroke-width:{_num(STROKE_WIDTH_MM)};stroke-linecap:round;"
                f'stroke-linejoin:round">'
            )
            for k, s in enumerate(strokes):
                if s.side == side and s.kind == kind:
                    pin = ' usdgarment:pin="true"' if s.pin else ""
                    d = path_data(sheet.to_page(s.points, side))
                    out.append(
                        f"<path id={quoteattr(s.name)} d={quoteattr(d)}{pin} "
                        f'usdgarment:order="{k}"/>'
                    )
            out.append("</g>")
        out.append("</g>")
    out.append("</svg>")
    return "\n".join(out) + "\n"


def _setting(v) -> str:
    return _num(v, 9) if isinstance(v, float) else str(v)


def _template_layer(sheet: Sheet, pictures: Sequence[BodyPicture]) -> list[str]:
    out = [
        '<g id="template" inkscape:groupmode="layer" inkscape:label="template" '
        'sodipodi:insensitive="true">'
    ]
    for pic in pictures:
        x, y, w, h = sheet.view_box(pic.side)
        out.append(f'<g id="{pic.side}-body">')
        out.append(
            f'<image x="{_num(x)}" y="{_num(y)}" width="{_num(w)}" height="{_num(h)}" '
            f'preserveAspectRatio="none" style="image-rendering:optimizeQuality" '
            f'xlink:href="{pic.data_uri()}"/>'
        )
        if pic.outline:
            d = " ".join(path_data(np.round(L, 1)) + " Z" for L in pic.outline)
            out.append(
                f'<path id="{pic.side}-outline" d="{d}" '
                'style="fill:none;stroke:#7a6a5a;stroke-width:1"/>'
            )
        out.append("</g>")
    out.append('<g id="frame" style="font-family:sans-serif;font-size:14px;fill:#555">')
    for side in SIDES:
        out += _frame(sheet, side)
    out.append("</g>")
    out += _legend(sheet)
    out.append("</g>")
    return out


def _frame(sheet: Sheet, side: str) -> list[str]:
    """The view's rectangle, the axes X = 0 and Y = 0, 10 cm ticks, labels every 50 cm."""
    x, y, w, h = sheet.view_box(side)
    s = 1.0 if side == "front" else -1.0
    x0 = sheet.front_x0 if side == "front" else sheet.back_x0
    out = [
        f'<rect id="{side}-view" x="{_num(x)}" y="{_num(y)}" width="{_num(w)}" '
        f'height="{_num(h)}" style="fill:none;stroke:#999;stroke-width:0.5"/>',
        f'<path id="{side}-axis-x0" d="M {_num(x0)},{_num(y)} V {_num(y + h)}" '
        'style="fill:none;stroke:#888;stroke-width:0.6;stroke-dasharray:8,3,2,3"/>',
        f'<path id="{side}-axis-y0" d="M {_num(x)},{_num(sheet.y0)} H {_num(x + w)}" '
        'style="fill:none;stroke:#888;stroke-width:0.6;stroke-dasharray:8,3,2,3"/>',
    ]
    ticks = []
    for Y in np.arange(np.ceil(sheet.y_lo / 10) * 10, sheet.y_hi + 1e-9, 10.0):
        py = sheet.y0 - MM_PER_CM * Y
        L = 12 if Y % 50 == 0 else 6
        ticks.append(f"M {_num(x0 - L)},{_num(py)} H {_num(x0 + L)}")
        if Y % 50 == 0:
            out.append(f'<text x="{_num(x0 + 16)}" y="{_num(py - 3)}">Y {_num(Y)} cm</text>')
    for X in np.arange(-sheet.x_half, sheet.x_half + 1e-9, 10.0):
        px = x0 + s * MM_PER_CM * X
        L = 12 if X % 50 == 0 else 6
        ticks.append(f"M {_num(px)},{_num(sheet.y0 - L)} V {_num(sheet.y0 + L)}")
    out.append(
        f'<path id="{side}-ticks" d="{" ".join(ticks)}" style="fill:none;stroke:#888;'
        'stroke-width:0.6"/>'
    )
    arrow = x0 + s * 100.0
    out.append(
        f'<path id="{side}-plus-x" d="M {_num(x0)},{_num(sheet.y0 + 25)} H {_num(arrow)} '
        f"M {_num(arrow - s * 8)},{_num(sheet.y0 + 21)} L {_num(arrow)},{_num(sheet.y0 + 25)} "
        f'L {_num(arrow - s * 8)},{_num(sheet.y0 + 29)}" style="fill:none;stroke:#555;'
        'stroke-width:1"/>'
    )
    anchor = "start" if s > 0 else "end"
    out.append(
        f'<text x="{_num(arrow + s * 4)}" y="{_num(sheet.y0 + 30)}" '
        f'style="text-anchor:{anchor}">+X (the body\'s left)</text>'
    )
    title = (
        "FRONT view, looking along -Z"
        if side == "front"
        else ("BACK view, looking along +Z (mirrored: +X on the left)")
    )
    out.append(
        f'<text x="{_num(x + 8)}" y="{_num(y + 22)}" style="font-size:20px;fill:#333">'
        f"{escape(title)}</text>"
    )
    return out


def _legend(sheet: Sheet) -> list[str]:
    y = sheet.margin + sheet.view_height + 0.6 * sheet.legend
    x = sheet.margin
    out = ['<g id="legend" style="font-family:sans-serif;font-size:14px;fill:#333">']
    for kind in KINDS:
        out.append(
            f'<path d="M {_num(x)},{_num(y - 5)} h 40" style="fill:none;'
            f'stroke:{KIND_COLOURS[kind]};stroke-width:{_num(STROKE_WIDTH_MM)}"/>'
        )
        out.append(f'<text x="{_num(x + 48)}" y="{_num(y)}">{kind}</text>')
        x += 140
    out.append(
        f'<text x="{_num(x + 20)}" y="{_num(y)}">1 user unit = 1 mm; draw each stroke in '
        "its view's layer of its kind (or in the legend's colour)</text>"
    )
    out.append("</g>")
    return out
