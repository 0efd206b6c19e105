"""Drawings to and from GarmentSketch stages: the examples' layout, replacement in place."""

import numpy as np
import pytest

from usdgarment.drawing import Drawing, DrawnStroke
from usdgarment.errors import InputError
from usdgarment.usd import read_scene, read_sketches
from usdgarment.usd.sketch_io import (
    body_root_path,
    read_drawing_of_stage,
    write_sketch_into,
    write_sketch_stage,
)

SQUARE = np.array([[-15.0, 110.0], [15.0, 110.0], [15.0, 80.0], [-15.0, 80.0], [-15.0, 110.0]])


def _drawing(name="top", **settings):
    seam = np.array([[0.0, 110.0], [0.0, 80.0]])
    return Drawing(
        name,
        (
            DrawnStroke("outline", "contour", "front", SQUARE, pin=True),
            DrawnStroke("centre", "seam", "back", seam),
        ),
        settings,
    )


def test_a_new_stage_references_the_body_and_reads_back(tmp_path, test_body_stage):
    out = tmp_path / "sub" / "top.usda"
    write_sketch_stage(out, _drawing(edgeLength=3.0), body_stage=test_body_stage)
    text = out.read_text()
    assert 'defaultPrim = "Mannequin"' in text and "metersPerUnit = 0.01" in text
    assert "@../../" in text  # a relative reference to the body stage
    scene = read_scene(out)
    assert len(scene.body.points) > 0
    back = read_drawing_of_stage(out)
    assert back.name == "top" and back.settings["edgeLength"] == 3.0
    assert back.settings["iterations"] == 15  # the examples' default
    assert [(s.name, s.kind, s.side, s.pin) for s in back.strokes] == [
        ("outline", "contour", "front", True),
        ("centre", "seam", "back", False),
    ]
    np.testing.assert_allclose(back.strokes[0].points, SQUARE, atol=1e-5)
    assert back.strokes[0].source == "/Sketches/top/outline"


def test_writing_into_a_stage_replaces_only_that_sketch(tmp_path, test_body_stage):
    out = tmp_path / "top.usda"
    write_sketch_stage(out, _drawing(), body_stage=test_body_stage)
    write_sketch_into(out, _drawing("other"))
    smaller = Drawing("top", (DrawnStroke("o2", "contour", "front", SQUARE * [1.0, 1.0]),), {})
    write_sketch_into(out, smaller)
    by_name = {s.name: s for s in read_sketches(out)}
    assert sorted(by_name) == ["other", "top"]
    assert [s.prim for s in by_name["top"].strokes] == ["/Sketches/top/o2"]
    assert by_name["top"].body == "/Mannequin" and by_name["other"].body == "/Mannequin"


def test_no_body_no_sketch(tmp_path):
    bare = tmp_path / "bare.usda"
    bare.write_text('#usda 1.0\n\ndef Xform "World"\n{\n}\n')
    with pytest.raises(InputError, match="SkelRoot"):
        body_root_path(bare)
    with pytest.raises(InputError, match="no GarmentSketch"):
        read_drawing_of_stage(bare)
