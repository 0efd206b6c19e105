"""Reading a drawing back from an SVG sheet: paths to strokes in world (X, Y) cm.

The inverse of ``svg_export.drawing_svg`` and the way in for drawings made in Inkscape,
Illustrator, Krita or a browser on the template. ``<path>``, ``<polyline>``, ``<polygon>``
and ``<line>`` elements become strokes (Sec. 3's contour, seam and dart strokes): their
coordinates go through every enclosing ``transform``, curves are flattened to
``tolerance_cm`` (``svg_path.flatten_path``), and the page's millimetres map to the world
by the sheet's rules (``sheet.Sheet``). A stroke's kind and side come from its layer
(``front contour``, ``back seam``, ...; a layer named just ``front`` or ``seam`` gives
one of the two; Inkscape layers by their label, other programs' groups by their
``data-name`` or ``id`` when those hold only layer words), else its kind from its stroke
colour (the legend's black, red, blue) and its side from the view holding it. Hidden
elements (``display:none``, a hidden layer) are left out. Every problem is an
``InputError`` naming the SVG file and the element (``#id``) and saying what to change.
"""

import re
import xml.etree.ElementTree as ET

import numpy as np

from usdgarment.drawing.drawing import KIND_COLOURS, KINDS, SIDES, WRAPS, Drawing, DrawnStroke
from usdgarment.drawing.sheet import MM_PER_CM, Sheet
from usdgarment.drawing.svg_export import NS
from usdgarment.drawing.svg_path import (
    PathError,
    apply_transform,
    flatten_path,
    parse_transform,
    transform_scale,
)
from usdgarment.errors import InputError
from usdgarment.sketch.contour import chain_contour
from usdgarment.sketch.strokes import Sketch, Stroke

SVG = "http://www.w3.org/2000/svg"
INKSCAPE = "http://www.inkscape.org/namespaces/inkscape"
_STROKE_TAGS = ("path", "polyline", "polygon", "line")
_SHAPE_TAGS = ("rect", "circle", "ellipse", "text", "image", "use")
_SKIP_TAGS = ("title", "desc", "metadata", "defs", "namedview", "style", "script")
_TEMPLATE_WORDS = {"template", "body", "frame", "legend", "background", "guides"}
_PLURAL = {"contours": "contour", "seams": "seam", "darts": "dart"}
_NAMED = {"black": "#000000", "red": "#ff0000", "blue": "#0000ff", "green": "#008000"}
_COLOUR_TOLERANCE = 0.35  # RGB distance (0..sqrt 3) to the nearest legend colour
_SETTINGS = {"fabric": str, "iterations": int, "wrap": str, "offset": float, "edgeLength": float}


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1] if isinstance(tag, str) else ""


def read_sheet(text: str, *, file: str) -> tuple[Sheet | None, dict]:
    """The sheet and the sketch settings recorded in an SVG's metadata (None, {} if absent).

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
    >>> from usdgarment.drawing import drawing_svg
    >>> found, settings = read_sheet(drawing_svg(sheet, drawing), file="skirt.svg")
    >>> found == sheet, settings["name"], settings["wrap"]
    (True, 'skirt', 'both')
    """
    root = _parse(text, file)
    sheet, settings = None, {}
    for el in root.iter(f"{{{NS}}}sheet"):
        try:
            sheet = Sheet(**{k: float(el.attrib[k]) for k in Sheet.__dataclass_fields__})
        except (KeyError, ValueError) as error:
            raise InputError(
                f"the usdgarment:sheet metadata is incomplete or not numeric ({error}); "
                "start from a template written by usdgarment template",
                file=file,
            ) from None
        break
    for el in root.iter(f"{{{NS}}}sketch"):
        settings = dict(el.attrib)
        break
    return sheet, settings


def _parse(text: str, file: str) -> ET.Element:
    if "<!ENTITY" in text:
        raise InputError("the SVG declares XML entities; save it as plain SVG", file=file)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as error:
        raise InputError(f"the file is not well-formed XML: {error}", file=file) from None
    if _local(root.tag) != "svg":
        raise InputError(f"the root element is <{_local(root.tag)}>, not <svg>", file=file)
    return root


def read_drawing(
    text: str,
    *,
    file: str,
    sheet: Sheet | None = None,
    name: str | None = None,
    settings: dict | None = None,
    tolerance_cm: float = 0.05,
) -> Drawing:
    """The strokes of an SVG drawing as a ``Drawing`` (world X, Y in cm).

    Parameters
    ----------
    text : the SVG document.
    file : its path, for messages.
    sheet : the sheet to map page mm to the world with; the SVG's own metadata wins when
        it has one (the template it was drawn on). One of the two is needed.
    name : the garment's name; default the metadata's, else ``file``'s stem.
    settings : sketch settings that override the metadata's (``fabric``, ``iterations``,
        ``wrap``, ``offset``, ``edgeLength``).
    tolerance_cm : largest distance of the flattened polyline from a curve, cm.

    Raises
    ------
    InputError : naming the file and the element (``#id``): an unknown layer, a shape
        that is not a stroke, bad path data, a stroke outside the views or across both,
        a colour not in the legend, a closed seam or dart, a contour that does not close
        or crosses itself, no strokes at all, no sheet, bad settings.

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
    >>> from usdgarment.drawing import drawing_svg
    >>> back = read_drawing(drawing_svg(sheet, drawing), file="skirt.svg")
    >>> back.name, [s.name for s in back.strokes], back.strokes[0].points.round(6).tolist()
    ('skirt', ['hem', 'side_r', 'waist', 'side_l'], [[-20.0, 90.0], [20.0, 90.0]])
    """
    root = _parse(text, file)
    own, meta = read_sheet(text, file=file)
    sheet = own or sheet
    if sheet is None:
        raise InputError(
            "the SVG has no usdgarment:sheet metadata and no body was given to place the "
            "views: pass --body STAGE (or draw on a template from usdgarment template)",
            file=file,
        )
    found: list[tuple[str, str, str, np.ndarray, bool]] = []
    counter = {"n": 0}
    _walk(root, np.eye(3), None, None, False, sheet, file, tolerance_cm, found, counter)
    if not found:
        raise InputError(
            "the drawing has no strokes: draw paths in the 'front contour' (and seam, dart) "
            "layers of the template",
            file=file,
        )
    # strokes with usdgarment:order first, in that order; then the others as drawn
    found.sort(key=lambda f: (f[5] is None, f[5] if f[5] is not None else 0))
    strokes = _named([f[:5] for f in found])
    merged = {k: v for k, v in meta.items() if k in _SETTINGS}
    merged.update(settings or {})
    resolved = _check_settings(merged, file)
    garment = name or meta.get("name") or re.sub(r"\W", "_", _stem(file)) or "garment"
    drawing = Drawing(_prim_name(garment), tuple(strokes), resolved)
    check_drawing(drawing, file=file)
    return drawing


def check_drawing(drawing: Drawing, *, file: str) -> None:
    """The contour of a drawing closes without crossing itself; strokes are simple.

    Raises ``InputError`` naming ``file`` and the stroke (``#name``): the checks of
    ``usdgarment.sketch.chain_contour`` (a loose end, contour strokes on both sides, a
    stroke crossing itself or another), and a seam or dart crossing itself.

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
    >>> check_drawing(drawing, file="skirt.svg")  # closes, crosses nothing: no error
    """
    strokes = tuple(
        Stroke(prim=f"#{s.name}", kind=s.kind, side=s.side, points=s.points, pin=s.pin)
        for s in drawing.strokes
    )
    sketch = Sketch(prim="", file=file, name=drawing.name, strokes=strokes)
    chain_contour(sketch)
    for s in strokes:
        if s.kind != "contour" and crosses_itself(s.points):
            raise InputError(f"the {s.kind} stroke crosses itself", file=file, prim=s.prim)


def crosses_itself(P) -> bool:
    """True when the open polyline P (k,2) has two non-adjacent segments that cross."""
    P = np.asarray(P, dtype=np.float64)
    A, B = P[:-1], P[1:]

    def orient(p, q, r):
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (
            r[..., 0] - p[..., 0]
        )

    a1, b1, a2, b2 = A[:, None], B[:, None], A[None], B[None]
    X = (orient(a1, b1, a2) * orient(a1, b1, b2) < 0) & (
        orient(a2, b2, a1) * orient(a2, b2, b1) < 0
    )
    return bool(np.triu(X, 2).any())


def _stem(file: str) -> str:
    base = re.split(r"[\\/]", str(file))[-1]
    return base.rsplit(".", 1)[0] if "." in base else base


def _prim_name(name: str) -> str:
    name = re.sub(r"[^A-Za-z0-9_]", "_", name)
    return name if name and not name[0].isdigit() else f"s_{name}"


def _named(found) -> list[DrawnStroke]:
    used: set[str] = set()
    out = []
    for ident, kind, side, P, pin in found:
        base = _prim_name(ident)
        name, k = base, 2
        while name in used:
            name, k = f"{base}_{k}", k + 1
        used.add(name)
        out.append(DrawnStroke(name, kind, side, P, pin))
    return out


def _check_settings(values: dict, file: str) -> dict:
    out = {}
    for key, value in values.items():
        kind = _SETTINGS[key]
        try:
            v = kind(value)
        except (TypeError, ValueError):
            raise InputError(
                f"sketch setting {key}={value!r} is not a {kind.__name__}", file=file
            ) from None
        if key == "wrap" and v not in WRAPS:
            raise InputError(f"wrap must be one of {', '.join(WRAPS)}, got {v!r}", file=file)
        if key == "iterations" and v < 0:
            raise InputError(f"iterations must be >= 0, got {v}", file=file)
        if key in ("offset", "edgeLength") and (
            not np.isfinite(v) or v < 0 or (key == "edgeLength" and v == 0)
        ):
            raise InputError(f"{key} must be a positive number of cm, got {v!r}", file=file)
        out[key] = v
    return out


def _layer_words(el: ET.Element) -> tuple[str, list[str]]:
    label = el.get(f"{{{INKSCAPE}}}label") or el.get("data-name") or el.get("id") or ""
    # Illustrator writes a layer "front contour" as id="front_x5F_contour" (_x5F_ is "_")
    text = re.sub(r"_x[0-9A-Fa-f]{2}_", "_", label).lower()
    return label, [_PLURAL.get(w, w) for w in re.findall(r"[a-z]+", text)]


def _named_layer(el: ET.Element) -> bool:
    """A plain ``<g>`` (Illustrator's and Krita's layers) named only in the layer words."""
    _, words = _layer_words(el)
    known = set(SIDES) | set(KINDS) | _TEMPLATE_WORDS | {"view"}
    return bool(words) and all(w in known for w in words)


def _element_name(el: ET.Element, counter: dict) -> str:
    ident = el.get("id")
    if ident:
        return ident
    counter["n"] += 1
    return f"{_local(el.tag)}{counter['n']}"


def _walk(el, M, side, kind, template, sheet, file, tol, found, counter) -> None:
    for child in el:
        tag = _local(child.tag)
        if not tag or tag in _SKIP_TAGS or (child.tag.startswith("{") and SVG not in child.tag):
            continue
        if _hidden(child):
            continue  # not drawn (a hidden Inkscape layer): not part of the garment
        Mc = M @ _transform(child, file, counter)
        if tag in ("g", "a", "switch"):
            s, k, t = side, kind, template
            if child.get(f"{{{INKSCAPE}}}groupmode") == "layer" or _named_layer(child):
                s, k, t = _layer(child, side, kind, template, file)
            _walk(child, Mc, s, k, t, sheet, file, tol, found, counter)
            continue
        if template:
            continue
        ident = _element_name(child, counter)
        if tag in _SHAPE_TAGS:
            raise InputError(
                f"a <{tag}> is not a stroke: draw strokes as paths or lines (in Inkscape: "
                "Path > Object to Path), or move it to the template layer",
                file=file,
                prim=f"#{ident}",
            )
        if tag not in _STROKE_TAGS:
            continue
        for k_sub, (P, closed) in enumerate(_polylines(child, tag, Mc, tol, file, ident)):
            sub = ident if k_sub == 0 else f"{ident}_{k_sub + 1}"
            found.append(_stroke(child, sub, P, closed, side, kind, sheet, file))


def _hidden(el) -> bool:
    style = (el.get("style") or "").replace(" ", "").lower()
    return el.get("display") == "none" or "display:none" in style.split(";")


def _transform(el, file, counter):
    try:
        return parse_transform(el.get("transform"))
    except PathError as error:
        raise InputError(
            f"bad transform: {error}", file=file, prim=f"#{el.get('id') or _local(el.tag)}"
        ) from None


def _layer(el, side, kind, template, file):
    label, words = _layer_words(el)
    sides = [w for w in words if w in SIDES]
    kinds = [w for w in words if w in KINDS]
    if template or any(w in _TEMPLATE_WORDS for w in words):
        return side, kind, True
    rest = [w for w in words if w not in SIDES and w not in KINDS and w != "view"]
    if rest or not (sides or kinds) or len(set(sides)) > 1 or len(set(kinds)) > 1:
        raise InputError(
            f"unknown layer {label!r}: stroke layers are named '<front|back> <contour|seam|"
            "dart>' (a layer named 'front', 'back' or just the kind also works); rename it "
            "or move its paths into one of those layers",
            file=file,
            prim=f"#{el.get('id') or label}",
        )
    if sides and side is not None and sides[0] != side:
        raise InputError(
            f"layer {label!r} is a {sides[0]} layer inside the {side} layer",
            file=file,
            prim=f"#{el.get('id') or label}",
        )
    return (sides[0] if sides else side), (kinds[0] if kinds else kind), False


def _polylines(el, tag, M, tol_cm, file, ident):
    tol = tol_cm * MM_PER_CM / max(transform_scale(M), 1e-12)
    try:
        if tag == "path":
            pieces = flatten_path(el.get("d") or "", tol)
        elif tag == "line":
            P = np.array([[_f(el, "x1"), _f(el, "y1")], [_f(el, "x2"), _f(el, "y2")]])
            pieces = [(P, False)]
        else:
            nums = [float(v) for v in re.split(r"[\s,]+", (el.get("points") or "").strip()) if v]
            if len(nums) % 2:
                raise PathError("an odd count of numbers in points")
            pieces = [(np.array(nums, dtype=np.float64).reshape(-1, 2), tag == "polygon")]
    except (PathError, ValueError) as error:
        raise InputError(
            f"cannot read the <{tag}>: {error}", file=file, prim=f"#{ident}"
        ) from None
    return [(apply_transform(M, P), closed) for P, closed in pieces if len(P)]


def _f(el, name) -> float:
    return float(el.get(name) or 0.0)


def _stroke(el, ident, Q, closed, side, kind, sheet: Sheet, file):
    prim = f"#{ident}"
    if len(Q) < 2:
        raise InputError(
            "the stroke has a single point: a stroke needs at least two", file=file, prim=prim
        )
    if side is None:
        at = set(sheet.side_at(Q).tolist())
        if len(at) == 1 and None not in at:
            side = at.pop()
        else:
            raise InputError(
                "the stroke does not lie in one view: draw it inside the front or the back "
                "view's rectangle, or put it in a front or back layer",
                file=file,
                prim=prim,
            )
    out = ~sheet.in_view(Q, side)
    if out.any():
        x, y, w, h = sheet.view_box(side)
        q = Q[np.argmax(out)]
        raise InputError(
            f"the stroke leaves the {side} view: its point ({q[0]:.1f}, {q[1]:.1f}) mm is "
            f"outside the view's rectangle x {x:g}..{x + w:g}, y {y:g}..{y + h:g} mm; move "
            "it into the view",
            file=file,
            prim=prim,
        )
    if kind is None:
        kind = _kind_from_colour(el, file, prim)
    if closed:
        if kind != "contour":
            raise InputError(
                f"the {kind} stroke is a closed shape: a {kind} is an open line; remove the "
                "closing segment (Z)",
                file=file,
                prim=prim,
            )
        Q = np.vstack([Q, Q[:1]])
    pin = (el.get(f"{{{NS}}}pin") or el.get("data-pin") or "").lower() in ("1", "true", "yes")
    order = el.get(f"{{{NS}}}order")
    try:
        order = int(order) if order is not None else None
    except ValueError:
        order = None
    return ident, kind, side, sheet.to_world(Q, side), pin, order


def _colour(el) -> str | None:
    style = dict(
        (k.strip().lower(), v.strip())
        for k, v in (p.split(":", 1) for p in (el.get("style") or "").split(";") if ":" in p)
    )
    return style.get("stroke") or el.get("stroke")


def _rgb(text: str) -> np.ndarray | None:
    t = _NAMED.get(text.lower(), text).strip().lower()
    m = re.fullmatch(r"#([0-9a-f]{6})|#([0-9a-f]{3})", t)
    if m:
        h = m.group(1) or "".join(c * 2 for c in m.group(2))
        return np.array([int(h[i : i + 2], 16) for i in (0, 2, 4)]) / 255.0
    m = re.fullmatch(r"rgb\(\s*(\d+)\s*,\s*(\d+)\s*,\s*(\d+)\s*\)", t)
    if m:
        return np.array([int(g) for g in m.groups()]) / 255.0
    return None


def _kind_from_colour(el, file, prim) -> str:
    text = _colour(el)
    rgb = _rgb(text) if text else None
    if rgb is not None:
        d = {k: np.linalg.norm(rgb - _rgb(c)) for k, c in KIND_COLOURS.items()}
        best = min(d, key=d.get)
        if d[best] <= _COLOUR_TOLERANCE:
            return best
    raise InputError(
        f"cannot tell the stroke's kind: it is in no contour, seam or dart layer and its "
        f"colour {text!r} is not the legend's (black contour, red seam, blue dart); move it "
        "into a layer or recolour it",
        file=file,
        prim=prim,
    )
