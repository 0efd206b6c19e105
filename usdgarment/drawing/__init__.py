"""Drawing a garment without code: the template sheet, SVG export and import (Sec. 3).

Pure functions on numpy arrays and SVG text (no ``pxr``): the sheet that places the
front and back views of the mannequin on an SVG page at 1:1 (one user unit = 1 mm), the
body's pictures for the template, the SVG writer and the SVG reader that turns paths into
the contour, seam and dart strokes of a garment sketch.
"""

from usdgarment.drawing.drawing import (
    KIND_COLOURS,
    PANEL_RGB,
    SKETCH_DEFAULTS,
    Drawing,
    DrawnStroke,
)
from usdgarment.drawing.sheet import Sheet, sheet_for_body
from usdgarment.drawing.svg_export import drawing_svg, mapping_text
from usdgarment.drawing.svg_import import check_drawing, read_drawing, read_sheet
from usdgarment.drawing.svg_path import flatten_path, parse_transform
from usdgarment.drawing.template import BodyPicture, body_pictures, mask_outline

__all__ = [
    "KIND_COLOURS",
    "PANEL_RGB",
    "SKETCH_DEFAULTS",
    "BodyPicture",
    "Drawing",
    "DrawnStroke",
    "Sheet",
    "body_pictures",
    "check_drawing",
    "drawing_svg",
    "flatten_path",
    "mapping_text",
    "mask_outline",
    "parse_transform",
    "read_drawing",
    "read_sheet",
    "sheet_for_body",
]
