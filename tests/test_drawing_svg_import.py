"""SVG sheets back to strokes: round trips, layers, colours, transforms and bad drawings."""

import numpy as np
import pytest

from usdgarment.drawing import Drawing, DrawnStroke, Sheet, drawing_svg, read_drawing
from usdgarment.errors import InputError

SHEET = Sheet(60.0, -10.0, 180.0)


def _skirt() -> Drawing:
    t = np.linspace(0, 1, 7)[:, None]
    waist = np.column_stack([np.linspace(-15, 15, 9), 105 + 0.5 * np.cos(np.linspace(-1, 1, 9))])
    side_r = (1 - t) * waist[-1] + t * [25.0, 50.0]
    hem = np.column_stack([np.linspace(25, -25, 11), np.full(11, 50.0)])
    side_l = (1 - t) * [-25.0, 50.0] + t * waist[0]
    return Drawing(
        "skirt",
        (
            DrawnStroke("waist", "contour", "front", waist, pin=True),
            DrawnStroke("side_right", "contour", "front", side_r),
            DrawnStroke("hem", "contour", "front", hem),
            DrawnStroke("side_left", "contour", "front", side_l),
            DrawnStroke("seam_right", "seam", "front", side_r.copy()),
            DrawnStroke("dart_back", "dart", "back", np.array([[6.0, 105.3], [6.3, 95.0]])),
        ),
        {"iterations": 20, "edgeLength": 1.995},
    )


def _svg_with(body: str, *, layer: str = "front contour", meta: bool = True) -> str:
    """A minimal hand-written SVG around one layer's content (the sheet's metadata)."""
    m = (
        '<metadata><usdgarment:sheet x_half="60" y_lo="-10" y_hi="180" margin="10" '
        'legend="30"/></metadata>'
        if meta
        else ""
    )
    return (
        '<svg xmlns="http://www.w3.org/2000/svg" '
        'xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" '
        f'xmlns:usdgarment="urn:usdgarment:drawing:1">{m}'
        f'<g id="L1" inkscape:groupmode="layer" inkscape:label="{layer}">{body}</g></svg>'
    )


def _square(x0=560.0, y0=800.0, s=200.0):
    """A closed square path in page mm inside the front view (x0, y0 its top left)."""
    return f"M {x0},{y0} h {s} v {s} h {-s} Z"


def test_round_trip_keeps_every_point_name_kind_side_pin_and_order():
    d = _skirt()
    text = drawing_svg(SHEET, d)
    back = read_drawing(text, file="skirt.svg")
    assert [s.name for s in back.strokes] == [s.name for s in d.strokes]
    for a, b in zip(d.strokes, back.strokes, strict=True):
        assert (a.kind, a.side, a.pin) == (b.kind, b.side, b.pin)
        np.testing.assert_allclose(b.points, a.points, rtol=0, atol=1e-6)  # cm; 0.01 asked
    assert back.name == "skirt"
    assert back.settings["iterations"] == 20 and back.settings["edgeLength"] == 1.995
    assert back.settings["fabric"] == "cotton"  # the default, recorded by the export
    # the same drawing gives the same text
    assert drawing_svg(SHEET, back) == text


def test_kind_from_the_legend_colour_and_side_from_the_view():
    # no layers: a black closed outline in the front view, a red line in the back view
    svg = (
        '<svg xmlns="http://www.w3.org/2000/svg" xmlns:usdgarment="urn:usdgarment:drawing:1">'
        '<metadata><usdgarment:sheet x_half="60" y_lo="-10" y_hi="180" margin="10" '
        f'legend="30"/></metadata><path id="outline" d="{_square()}" style="stroke:#000"/>'
        '<path id="cut" d="M 1800,900 L 1800,1000" stroke="rgb(220,20,30)"/></svg>'
    )
    d = read_drawing(svg, file="x.svg")
    assert [(s.name, s.kind, s.side) for s in d.strokes] == [
        ("outline", "contour", "front"),
        ("cut", "seam", "back"),
    ]
    np.testing.assert_allclose(d.strokes[0].points[0], d.strokes[0].points[-1])  # closed
    np.testing.assert_allclose(d.strokes[1].points[0], SHEET.to_world([[1800, 900]], "back")[0])


def test_transforms_of_groups_and_paths_apply():
    inner = f'<path id="o" transform="translate(100,0)" d="{_square(460.0)}"/>'
    svg = _svg_with(f'<g transform="scale(1)">{inner}</g>')
    plain = read_drawing(_svg_with(f'<path id="o" d="{_square()}"/>'), file="x.svg")
    moved = read_drawing(svg, file="x.svg")
    np.testing.assert_allclose(moved.strokes[0].points, plain.strokes[0].points, atol=1e-9)


def test_a_sheet_from_the_body_when_the_svg_has_none():
    svg = _svg_with(f'<path id="o" d="{_square()}"/>', meta=False)
    with pytest.raises(InputError, match="--body"):
        read_drawing(svg, file="x.svg")
    d = read_drawing(svg, file="x.svg", sheet=SHEET, settings={"wrap": "front"})
    assert d.settings["wrap"] == "front" and d.name == "x"


@pytest.mark.parametrize(
    "body,layer,ident,words",
    [
        (f'<path id="o" d="{_square()}"/>', "Layer 1", "L1", "unknown layer"),
        ('<path id="open" d="M 560,800 h 200 v 200"/>', "front contour", "open", "does not close"),
        (
            '<path id="bow" d="M 560,800 L 760,1000 L 760,800 L 560,1000 Z"/>',
            "front contour",
            "bow",
            "crosses itself",
        ),
        (f'<path id="far" d="{_square(560.0, 1900.0)}"/>', "front contour", "far", "outside"),
        (
            '<rect id="box" x="600" y="800" width="50" height="50"/>',
            "front contour",
            "box",
            "rect",
        ),
        (
            f'<path id="o" d="{_square()}"/></g><g id="S" inkscape:groupmode="layer" '
            'inkscape:label="front seam"><path id="loop" d="M 600,850 h 20 v 20 Z"/>',
            "front contour",
            "loop",
            "open line",
        ),
        ('<path id="junk" d="M 560,800 Q 1"/>', "front contour", "junk", "cannot read"),
    ],
)
def test_bad_drawings_name_the_element_and_what_to_fix(body, layer, ident, words):
    with pytest.raises(InputError) as info:
        read_drawing(_svg_with(body, layer=layer), file="bad.svg")
    text = str(info.value)
    assert text.startswith("bad.svg: ")
    assert f"#{ident}" in text
    assert words in text


def test_no_strokes_and_bad_settings_are_input_errors():
    with pytest.raises(InputError, match="no strokes"):
        read_drawing(drawing_svg(SHEET, None), file="t.svg")
    svg = _svg_with(f'<path id="o" d="{_square()}"/>')
    with pytest.raises(InputError, match="wrap"):
        read_drawing(svg, file="t.svg", settings={"wrap": "sideways"})
    with pytest.raises(InputError, match="edgeLength"):
        read_drawing(svg, file="t.svg", settings={"edgeLength": 0})
    with pytest.raises(InputError, match="well-formed"):
        read_drawing("<svg", file="t.svg")


def test_illustrator_layers_are_groups_named_by_id_or_data_name():
    meta = (
        '<metadata><usdgarment:sheet x_half="60" y_lo="-10" y_hi="180" margin="10" '
        'legend="30"/></metadata>'
    )
    svg = (
        '<svg xmlns="http://www.w3.org/2000/svg" xmlns:usdgarment="urn:usdgarment:drawing:1">'
        f'{meta}<g id="front_x5F_contour"><path id="o" d="{_square()}"/></g>'
        '<g id="Layer_2" data-name="front seam"><path id="cut" d="M 660,800 V 1000"/></g>'
        '<g id="sketchy"><path id="d1" d="M 700,800 V 900" stroke="#1a4de6"/></g></svg>'
    )
    d = read_drawing(svg, file="ai.svg")
    assert [(s.name, s.kind, s.side) for s in d.strokes] == [
        ("o", "contour", "front"),
        ("cut", "seam", "front"),
        ("d1", "dart", "front"),  # a plain group: kind from the colour, side from the view
    ]


def test_hidden_layers_and_elements_are_left_out():
    hidden = (
        '</g><g id="H" inkscape:groupmode="layer" inkscape:label="front seam" '
        'style="display:none"><path id="draft" d="M 600,850 h 20"/>'
    )
    body = f'<path id="o" d="{_square()}"/><path id="old" display="none" d="M 0,0 h 5"/>'
    d = read_drawing(_svg_with(body + hidden), file="x.svg")
    assert [s.name for s in d.strokes] == ["o"]
