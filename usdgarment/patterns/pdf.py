"""Printable sewing patterns: the pieces at 1:1 nested together, tiled on A4 or US Letter
sheets with overlap marks, or on one long page for a plotter roll (paper Sec. 7: "print
the corresponding 2D patterns"; Fig. 12: real garments sewn from them)."""

import logging
import math
from collections.abc import Sequence
from datetime import UTC, datetime
from os import PathLike

import numpy as np

from usdgarment.patterns import _drawing
from usdgarment.patterns.nesting import ORDERS, Marker, nest, nest_outlines
from usdgarment.patterns.pattern import Pattern
from usdgarment.patterns.pieces import Piece, single_piece

log = logging.getLogger(__name__)

MARGIN = 10.0  # unprinted border of a sheet, mm
OVERLAP = 15.0  # strip that two neighbouring sheets share, mm
_FIXED_DATE = datetime(2000, 1, 1, tzinfo=UTC)
_PT_PER_MM = 72.0 / 25.4
_COLOURS = {"#000000": (0, 0, 0), "#404040": (64, 64, 64), "#b00000": (176, 0, 0)}

PAPERS = {"a4": (210.0, 297.0), "letter": (215.9, 279.4)}  # portrait, mm
GAP = 5.0  # between nested pieces, mm
MAX_PAGE_MM = 5080.0  # 200 inches, the largest page Acrobat opens


def sheet_grid(width_mm: float, height_mm: float, paper: str = "a4") -> tuple[int, int]:
    """(rows, columns) of sheets that tile a drawing of the given size.

    Sheet (r, c) shows the drawing window [c step_w, c step_w + win_w] x
    [r step_h, r step_h + win_h] (mm), the window being the page less ``MARGIN`` all
    round and the step the window less ``OVERLAP``, so neighbours share an OVERLAP-wide
    strip.

    Examples
    --------
    >>> sheet_grid(150, 200), sheet_grid(200, 300), sheet_grid(500, 700, "letter")
    ((1, 1), (2, 2), (3, 3))
    """
    win_w, win_h, step_w, step_h = _window(paper)
    cols = 1 if width_mm <= win_w else math.ceil((width_mm - win_w) / step_w - 1e-9) + 1
    rows = 1 if height_mm <= win_h else math.ceil((height_mm - win_h) / step_h - 1e-9) + 1
    return rows, cols


def _window(paper: str) -> tuple[float, float, float, float]:
    if paper not in PAPERS:
        raise ValueError(f"paper must be one of {sorted(PAPERS)}, got {paper!r}")
    w, h = PAPERS[paper]
    win_w, win_h = w - 2 * MARGIN, h - 2 * MARGIN
    return win_w, win_h, win_w - OVERLAP, win_h - OVERLAP


def nested_layout(
    pieces: Sequence[Pattern | Piece], width_mm: float
) -> tuple[list[_drawing.Drawing], Marker]:
    """Every piece drawn (``write_svg``'s lines and labels, no scale bar) and nested on a
    strip ``width_mm`` wide (``usdgarment.patterns.nesting.nest`` in each of its orders
    and ``nest_outlines``, the shortest); the drawings moved to their places."""
    alone = [_piece_drawing(p) for p in pieces]
    tries = [_nested(alone, width_mm, o) for o in NEST_ORDERS]
    return min((t for t in tries if t is not None), key=lambda r: r[1].length)


def _piece_drawing(piece: Pattern | Piece) -> _drawing.Drawing:
    return _drawing.layout(piece, scale_bar=False, margin_cm=0.3)


def _nested(drawings, width_mm: float, order: str = "height") -> tuple[list, Marker] | None:
    """The drawings nested by their boxes (``order``) or, for "outline", by their ink."""
    sizes = [[d.width, d.height] for d in drawings]
    if order == "outline":
        marker = nest_outlines([_ink(d) for d in drawings], sizes, width_mm, GAP)
        if marker is None:
            return None
    else:
        marker = nest(sizes, width_mm, GAP, order)
    return [d.moved(*marker.corners[i]) for i, d in enumerate(drawings)], marker


def _ink(d: _drawing.Drawing) -> list[np.ndarray]:
    """Polygons (mm) holding what a drawing prints: its cut line and its texts' boxes
    (Helvetica: about 0.55 em per glyph)."""
    out = [d.cut_line()]
    for t in d.texts:
        w, h = 0.55 * t.size * len(t.text), t.size
        x0 = -w / 2 if t.anchor == "middle" else 0.0
        box = np.array([[x0, -h / 2], [x0 + w, -h / 2], [x0 + w, h / 2], [x0, h / 2]])
        a = np.radians(t.angle)
        R = np.array([[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]])  # y down
        out.append(box @ R + [t.x, t.y])
    return out


NEST_ORDERS = (*ORDERS, "outline")


def used_sheets(
    drawings: Sequence[_drawing.Drawing], rows: int, cols: int, paper: str = "a4"
) -> list[tuple[int, int]]:
    """The (row, column) of every sheet of the grid needed to print the pieces.

    Sheet (r, c) owns the cell [c step_w, (c+1) step_w] x [r step_h, (r+1) step_h] of the
    drawing (the last column and row: up to the window's far edge); the cells cover the
    drawing once, so a sheet whose cell no piece reaches is left out, even if a piece
    shows in the strip it shares with a neighbour (that neighbour prints it).
    """
    import shapely

    win_w, win_h, step_w, step_h = _window(paper)
    shapes = [shapely.Polygon(d.cut_line()) for d in drawings]
    out = []
    for r in range(rows):
        for c in range(cols):
            x1 = c * step_w + (win_w if c == cols - 1 else step_w)
            y1 = r * step_h + (win_h if r == rows - 1 else step_h)
            box = shapely.box(c * step_w, r * step_h, x1, y1)
            if any(box.intersects(s) for s in shapes):
                out.append((r, c))
    return out


def write_pdf(
    patterns: Sequence[Pattern | Piece],
    path: str | PathLike,
    *,
    seam_allowance_cm: float | None = None,
    paper: str = "a4",
    roll_cm: float | None = None,
) -> int:
    """Write all pieces at 1:1, nested together, to one PDF; return the page count.

    Each piece is drawn as in ``write_svg`` (cut line, seam line, darts, notches, drill
    holes, labels, grain arrow) and the pieces are nested on one marker
    (``nested_layout``: by their boxes or their outlines, whichever is shorter or needs
    fewer sheets). With ``roll_cm`` the marker is the width of a plotter roll and
    the file one long page of that width. Otherwise the marker is tiled on ``paper`` (A4
    or US Letter, portrait) sheets that overlap by 15 mm: the marker's width (1 to 8 sheet
    columns) and the nesting order are those that need the fewest sheets, and sheets that
    no piece needs are left out (``used_sheets``). Every sheet has a frame (trim line),
    its label (row letter and column number, e.g. "B3") in the top margin, a 50 mm check
    ruler in the bottom margin, and circled cross alignment marks in every strip it
    shares with a neighbour, each marked with the two sheets it joins: trim a sheet's
    left and top margins along the frame and lay it on its neighbours so the marks
    coincide. The file is deterministic (fixed creation date, ID derived from the
    content).

    Parameters
    ----------
    patterns : the pieces (``Piece``, or bare ``Pattern`` drawn with
        ``seam_allowance_cm``, 1 cm by default), one or more.
    path : output file.
    seam_allowance_cm : for bare patterns, as in ``write_svg``.
    paper : "a4" or "letter".
    roll_cm : width of a plotter roll in cm (one long page), or None for sheets.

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
    ...     path = os.path.join(out, "patterns.pdf")
    ...     on_roll = write_pdf([left, right], path, roll_cm=60)
    ...     head = Path(path).read_bytes()[:5]
    >>> on_roll, head
    (1, b'%PDF-')
    """
    from fpdf import FPDF

    if len(patterns) == 0:
        raise ValueError("patterns is empty")
    win_w, win_h, step_w, step_h = _window(paper)
    items = [
        p
        if isinstance(p, Piece)
        else single_piece(p, 1.0 if seam_allowance_cm is None else float(seam_allowance_cm))
        for p in patterns
    ]
    title = items[0].garment or items[0].name
    if roll_cm is not None:
        roll = float(roll_cm) * 10.0
        if not (np.isfinite(roll) and roll >= 300.0):
            raise ValueError(f"roll_cm must be at least 30 cm, got {roll_cm}")
        drawings, marker = nested_layout(items, roll - 2 * MARGIN)
        height = marker.length + 2 * MARGIN
        if height > MAX_PAGE_MM:
            log.warning(
                "the roll page is %.0f mm long; some PDF readers refuse pages over %.0f mm",
                height,
                MAX_PAGE_MM,
            )
        pdf = _document(FPDF, (roll, height))
        pdf.add_page()
        _roll(pdf, drawings, roll, height, title)
        pdf.output(str(path))
        log.info("wrote %s (one %.0f x %.0f mm page)", path, roll, height)
        return 1
    alone = [_piece_drawing(p) for p in items]
    widest = max(d.width for d in alone)
    best = None
    for cols in range(1, 9):
        width = win_w + (cols - 1) * step_w
        if width < widest + 2 * GAP:
            continue
        for order in NEST_ORDERS:
            got = _nested(alone, width, order)
            if got is None:
                continue
            drawings, marker = got
            rows = sheet_grid(width, marker.length, paper)[0]
            used = used_sheets(drawings, rows, cols, paper)
            if best is None or len(used) < len(best[3]):
                best = (drawings, rows, cols, used)
    if best is None:
        raise ValueError(f"a piece {widest:.0f} mm wide is wider than 8 sheet columns")
    drawings, rows, cols, used = best
    pdf = _document(FPDF, paper.upper() if paper == "a4" else "Letter")
    marks = _marks(rows, cols, step_w, step_h, win_w, win_h)
    for r, c in used:
        pdf.add_page()
        _sheet(pdf, drawings, r, c, rows, cols, marks, paper, title, len(used))
    pdf.output(str(path))
    log.info("wrote %s (%d sheets, %d x %d grid)", path, len(used), rows, cols)
    return len(used)


def _document(FPDF, format):
    pdf = FPDF(orientation="P", unit="mm", format=format)
    pdf.set_creation_date(_FIXED_DATE)
    pdf.set_auto_page_break(False)
    pdf.set_margins(0, 0, 0)
    pdf.set_title("usdgarment sewing patterns")
    pdf.set_creator("usdgarment")
    return pdf


def _label(r: int, c: int) -> str:
    row = ""
    r += 1
    while r:
        r, k = divmod(r - 1, 26)
        row = chr(65 + k) + row
    return f"{row}{c + 1}"


def _marks(rows: int, cols: int, step_w, step_h, win_w, win_h) -> list:
    """Alignment marks (x, y in drawing mm, label) in the strips neighbours share."""
    out = []
    for r in range(rows):
        for c in range(cols - 1):
            x = (c + 1) * step_w + OVERLAP / 2
            for f in (0.25, 0.75):
                out.append((x, r * step_h + f * win_h, f"{_label(r, c)}|{_label(r, c + 1)}"))
    for r in range(rows - 1):
        for c in range(cols):
            y = (r + 1) * step_h + OVERLAP / 2
            for f in (0.25, 0.75):
                out.append((c * step_w + f * win_w, y, f"{_label(r, c)}/{_label(r + 1, c)}"))
    return out


def _style(pdf, style: str) -> None:
    width, dash, colour = _drawing.STYLES[style]
    pdf.set_line_width(width)
    pdf.set_draw_color(*_COLOURS.get(colour, (0, 0, 0)))
    if dash:
        pdf.set_dash_pattern(dash=dash[0], gap=dash[1])
    else:
        pdf.set_dash_pattern()


def _text(
    pdf, x: float, y: float, size_mm: float, text: str, angle: float = 0.0, anchor="middle"
) -> None:
    """Text centred on (x, y) mm (``anchor`` "middle") or starting there ("start")."""
    pdf.set_font("Helvetica", size=size_mm * _PT_PER_MM)
    w = pdf.get_string_width(text) if anchor == "middle" else 0.0
    with pdf.rotation(angle, x, y):
        pdf.text(x - w / 2, y + 0.35 * size_mm, text)


def _draw(pdf, drawings, ox: float, oy: float) -> None:
    """The drawings, shifted so that drawing point (ox, oy) is the page's origin."""
    for d in drawings:
        for p in d.paths:
            _style(pdf, p.style)
            pts = [(float(x - ox), float(y - oy)) for x, y in p.points]
            pdf.polyline(pts, polygon=p.closed)
        pdf.set_text_color(0, 0, 0)
        for t in d.texts:
            _text(pdf, t.x - ox, t.y - oy, t.size, t.text, t.angle, t.anchor)


def _ruler(pdf, x: float, y: float) -> None:
    """A 50 mm check ruler from (x, y) with cm ticks."""
    pdf.set_dash_pattern()
    pdf.set_draw_color(0, 0, 0)
    pdf.set_line_width(0.2)
    pdf.line(x, y, x + 50.0, y)
    for k in range(6):
        pdf.line(x + 10.0 * k, y - 1.5, x + 10.0 * k, y)
    pdf.set_font("Helvetica", size=2.5 * _PT_PER_MM)
    pdf.text(x + 53.0, y + 0.8, "50 mm: check this ruler before cutting")


def _roll(pdf, drawings, width: float, height: float, title: str) -> None:
    """One long page: the marker inside a MARGIN border, a title and a ruler."""
    _draw(pdf, drawings, -MARGIN, -MARGIN)
    pdf.set_dash_pattern()
    pdf.set_draw_color(0, 0, 0)
    pdf.set_line_width(0.2)
    pdf.rect(MARGIN, MARGIN, width - 2 * MARGIN, height - 2 * MARGIN)
    pdf.set_font("Helvetica", size=3.0 * _PT_PER_MM)
    pdf.text(
        MARGIN,
        MARGIN - 3.0,
        f"{title}  -  plotter roll {width / 10:.0f} cm wide, {height / 10:.1f} cm long  -  "
        "print at 100 % / actual size, no scaling",
    )
    _ruler(pdf, MARGIN, height - MARGIN + 4.0)


def _sheet(pdf, drawings, r: int, c: int, rows: int, cols: int, marks, paper, title, n) -> None:
    page_w, page_h = PAPERS[paper]
    win_w, win_h, step_w, step_h = _window(paper)
    ox, oy = c * step_w - MARGIN, r * step_h - MARGIN  # page = drawing - (ox, oy)
    with pdf.rect_clip(MARGIN, MARGIN, win_w, win_h):
        _draw(pdf, drawings, ox, oy)
        pdf.set_dash_pattern()
        pdf.set_line_width(0.25)
        pdf.set_draw_color(0, 0, 160)
        pdf.set_text_color(0, 0, 160)
        for x, y, lab in marks:
            px, py = x - ox, y - oy
            if not (0 <= px <= page_w and 0 <= py <= page_h):
                continue
            pdf.circle(x=px, y=py, radius=3.0)
            pdf.line(px - 5, py, px + 5, py)
            pdf.line(px, py - 5, px, py + 5)
            _text(pdf, px, py + 7.0, 2.5, lab)
        # Where the neighbours' frames lie inside this sheet (the overlap strips).
        pdf.set_dash_pattern(dash=1.0, gap=1.5)
        pdf.set_draw_color(120, 120, 120)
        if c + 1 < cols:
            pdf.line(MARGIN + step_w, MARGIN, MARGIN + step_w, page_h - MARGIN)
        if r + 1 < rows:
            pdf.line(MARGIN, MARGIN + step_h, page_w - MARGIN, MARGIN + step_h)
        if c > 0:
            pdf.line(MARGIN + OVERLAP, MARGIN, MARGIN + OVERLAP, page_h - MARGIN)
        if r > 0:
            pdf.line(MARGIN, MARGIN + OVERLAP, page_w - MARGIN, MARGIN + OVERLAP)
    pdf.set_dash_pattern()
    pdf.set_draw_color(0, 0, 0)
    pdf.set_text_color(0, 0, 0)
    pdf.set_line_width(0.2)
    pdf.rect(MARGIN, MARGIN, win_w, win_h)
    head = (
        f"{title}  -  sheet {_label(r, c)}  (rows A-{_label(rows - 1, 0)[:-1]}, "
        f"columns 1-{cols}; {n} sheets, empty ones left out)  -  print at 100 % / "
        "actual size, no scaling"
    )
    pdf.set_font("Helvetica", size=3.0 * _PT_PER_MM)
    pdf.text(MARGIN, MARGIN - 3.0, head)
    pdf.set_font("Helvetica", style="B", size=5.0 * _PT_PER_MM)
    pdf.text(page_w - MARGIN - pdf.get_string_width(_label(r, c)), MARGIN - 2.5, _label(r, c))
    _ruler(pdf, MARGIN, page_h - MARGIN + 4.0)
