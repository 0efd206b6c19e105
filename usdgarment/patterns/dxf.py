"""The pieces as an ASTM D6673 / AAMA DXF file, the exchange format of cutting rooms and
pattern CAD (paper Sec. 7: the patterns printed and sewn, Fig. 12).

One DXF R12 file (the AAMA subset: BLOCKS of POLYLINE, LINE, POINT and TEXT, one block per
piece, inserted in the model space), millimetres (``UNITS: METRIC``), the AAMA layer
numbers: 1 the boundary (cut line), 4 the notches, 6 the mirror line of a piece
cut on the fold, 7 the grain line, 8 the internal lines
(sewing line, dart legs), 13 the drill holes, 15 the annotation text (``Piece Name:``,
``Quantity:``, ``Size:``, ``Style Name:``, ``Material:``).
"""

import io
import logging
import re
from collections.abc import Sequence
from os import PathLike
from pathlib import Path as FsPath

import numpy as np

from usdgarment.patterns import _drawing
from usdgarment.patterns.pieces import Piece

log = logging.getLogger(__name__)

LAYER_BOUNDARY = "1"
LAYER_NOTCH = "4"
LAYER_MIRROR = "6"
LAYER_GRAIN = "7"
LAYER_INTERNAL = "8"
LAYER_DRILL = "13"
LAYER_TEXT = "15"
_LAYER_OF_STYLE = {"cut": LAYER_BOUNDARY, "seam": LAYER_INTERNAL, "dart": LAYER_INTERNAL}
GAP_MM = 50.0  # between the pieces laid side by side in the model space
TEXT_MM = 5.0


def block_name(piece: Piece, taken: set[str]) -> str:
    """The piece's block name: its name in the characters DXF names allow, made unique."""
    base = re.sub(r"[^A-Za-z0-9_-]", "_", piece.name)[:31] or "piece"
    name, k = base, 2
    while name in taken:
        name, k = f"{base}_{k}", k + 1
    taken.add(name)
    return name


def piece_texts(piece: Piece, style: str) -> list[str]:
    """The AAMA annotation of a piece, one ``Key: value`` per line."""
    return [
        f"Piece Name: {piece.name}",
        f"Quantity: {piece.quantity}",
        f"Size: {piece.size or 'base'}",
        f"Style Name: {style or piece.garment or 'garment'}",
        f"Material: {piece.fabric or 'fabric'}",
        f"Annotation: {piece.cut_text}",
    ]


def write_dxf(pieces: Sequence[Piece], path: str | PathLike, *, style: str = "") -> None:
    """Write the pieces to one AAMA DXF file (module docstring), in mm, y up.

    Each block is the piece as ``write_svg`` draws it (the same cut line, sewing line,
    dart legs, notches, grain line and drill holes), with its origin at the drawing's
    lower-left corner; the blocks are inserted left to right, ``GAP_MM`` apart. The file
    is a pure function of its input (fixed handles, no date).

    Parameters
    ----------
    pieces : the pieces, one or more.
    path : output file.
    style : the style (product) name; the first piece's garment name when empty.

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
    >>> import os, re, tempfile
    >>> from pathlib import Path
    >>> from usdgarment.patterns import make_pieces
    >>> with tempfile.TemporaryDirectory() as out:
    ...     write_dxf(make_pieces([left, right], garment="skirt"), os.path.join(out, "a.dxf"))
    ...     text = Path(os.path.join(out, "a.dxf")).read_text()
    >>> re.findall(r"(?:Piece Name|Quantity|Style Name): [a-z0-9]+", text)
    ['Piece Name: left', 'Quantity: 2', 'Style Name: skirt']
    """
    import ezdxf

    if len(pieces) == 0:
        raise ValueError("pieces is empty")
    style = style or pieces[0].garment or "garment"
    # Fixed dates, GUIDs and ezdxf markers: the same pieces give the same bytes.
    fixed = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = True
    try:
        text = _document(ezdxf, pieces, style)
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = fixed
    FsPath(path).write_text(text, encoding="ascii", errors="replace", newline="\r\n")
    log.info("wrote %s (%d pieces)", path, len(pieces))


def _document(ezdxf, pieces: Sequence[Piece], style: str) -> str:
    from ezdxf.document import Drawing

    # R12 has no $INSUNITS (ezdxf.new would warn): metric by $MEASUREMENT and "UNITS:".
    doc = Drawing.new("R12")
    doc.header["$MEASUREMENT"] = 1
    layers = (LAYER_BOUNDARY, LAYER_NOTCH, LAYER_MIRROR, LAYER_GRAIN, LAYER_INTERNAL, LAYER_DRILL)
    for name in layers:
        doc.layers.add(name)
    doc.layers.add(LAYER_TEXT)
    msp = doc.modelspace()
    header = [
        "ANSI/AAMA VERSION: 1.0.0",
        f"PRODUCT: {style}",
        "UNITS: METRIC",
        f"SAMPLE SIZE: {pieces[0].size or 'base'}",
        "NUMBER OF SIZES: 1",
        f"SIZE LIST: {pieces[0].size or 'base'}",
        "AUTHOR: usdgarment",
    ]
    for k, line in enumerate(header):
        msp.add_text(
            line, height=TEXT_MM, dxfattribs={"layer": LAYER_BOUNDARY, "insert": (0, -20 - 8 * k)}
        )
    taken: set[str] = set()
    x = 0.0
    for piece in pieces:
        d = _drawing.layout(piece, scale_bar=False)
        name = block_name(piece, taken)
        block = doc.blocks.new(name=name)

        def up(P, h=d.height):
            P = np.asarray(P, dtype=np.float64).reshape(-1, 2)
            return [(round(float(a), 4), round(float(h - b), 4)) for a, b in P]

        for p in d.paths:
            if p.style in _LAYER_OF_STYLE:
                block.add_polyline2d(
                    up(p.points), close=p.closed, dxfattribs={"layer": _LAYER_OF_STYLE[p.style]}
                )
            elif p.style in ("notch", "fold"):
                # A whole piece's line of symmetry is an internal line, not a mirror line
                # (a reader would unfold the piece about it).
                a, b = up(p.points)
                layer = {"notch": LAYER_NOTCH, "fold": LAYER_MIRROR}[p.style]
                if p.style == "fold" and not piece.on_fold:
                    layer = LAYER_INTERNAL
                block.add_line(a, b, dxfattribs={"layer": layer})
        g0, g1 = up(d.grain)
        block.add_line(g0, g1, dxfattribs={"layer": LAYER_GRAIN})
        for c in d.drills:
            block.add_point(up(c)[0], dxfattribs={"layer": LAYER_DRILL})
        lx, ly = up(d.label)[0]
        for k, line in enumerate(piece_texts(piece, style)):
            block.add_text(
                line,
                height=TEXT_MM,
                dxfattribs={"layer": LAYER_TEXT, "insert": (lx + 4.0, ly - 12.0 - 8.0 * k)},
            )
        msp.add_blockref(name, (round(x, 4), 0.0), dxfattribs={"layer": LAYER_BOUNDARY})
        x += d.width + GAP_MM
    stream = io.StringIO()
    doc.write(stream)
    return stream.getvalue()
