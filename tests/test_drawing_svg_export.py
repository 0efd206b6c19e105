"""The SVG sheet writer: its documented mapping, layers, template pictures, determinism."""

import re
import xml.etree.ElementTree as ET

import numpy as np

from usdgarment.drawing import (
    Drawing,
    DrawnStroke,
    Sheet,
    body_pictures,
    drawing_svg,
    sheet_for_body,
)

SHEET = Sheet(60.0, -10.0, 180.0)


def _drawing():
    P = np.array([[-10.0, 100.0], [10.0, 100.0], [0.0, 80.0], [-10.0, 100.0]])
    return Drawing("tri", (DrawnStroke("outline", "contour", "front", P, pin=True),))


def test_the_svg_documents_its_mapping_and_has_inkscape_layers():
    text = drawing_svg(SHEET, _drawing())
    root = ET.fromstring(text)  # well-formed
    assert root.get("width") == f"{SHEET.width:g}mm"
    assert root.get("viewBox") == f"0 0 {SHEET.width:g} {SHEET.height:g}"
    desc = re.search(r"<desc>(.*)</desc>", text).group(1)
    assert "1 mm" in desc and f"y = {SHEET.y0:g} - 10 Y" in desc and "mirrored" in desc
    assert f"x = {SHEET.front_x0:g} + 10 X" in desc and f"x = {SHEET.back_x0:g} - 10 X" in desc
    for side in ("front", "back"):
        for kind in ("contour", "seam", "dart"):
            assert f'inkscape:label="{side} {kind}"' in text
    assert 'sodipodi:insensitive="true"' in text  # the template layer is locked
    assert 'usdgarment:pin="true"' in text


def test_the_path_is_the_stroke_in_page_mm():
    text = drawing_svg(SHEET, _drawing())
    d = re.search(r'<path id="outline" d="([^"]+)"', text).group(1)
    nums = np.array([float(v) for v in re.findall(r"[-\d.]+", d)]).reshape(-1, 2)
    np.testing.assert_allclose(nums, SHEET.to_page(_drawing().strokes[0].points, "front"))


def test_template_pictures_embed_the_body_and_its_outline(capsule_arrays):
    V, F = capsule_arrays.points, capsule_arrays.faces
    sheet = sheet_for_body(V)
    front, back = body_pictures(V, F, sheet, px_per_cm=2.0)
    text = drawing_svg(sheet, None, pictures=(front, back))
    assert text.count("data:image/png;base64,") == 2
    assert 'id="front-outline"' in text and 'id="back-outline"' in text
    assert text == drawing_svg(sheet, None, pictures=body_pictures(V, F, sheet, px_per_cm=2.0))
