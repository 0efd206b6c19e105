"""End to end: the six Table 1 examples on the MakeHuman mannequin (Sec. 3, Table 1)."""

import numpy as np
import pytest

from usdgarment._resources import resource_dir
from usdgarment.body import cached_distance_field
from usdgarment.sketch import disk_report, sketch_garment
from usdgarment.usd.read_sketch import read_sketches
from usdgarment.usd.scene import read_scene

# Table 1: faces and panels
TABLE1 = {
    "skirt": (6818, 2),
    "shirt": (7016, 6),
    "bra": (1366, 2),
    "miniskirt": (2923, 2),
    "pantleg": (936, 1),
    "skirt_nodarts": (6818, 2),
    "longsleeve": (8386, 6),  # not in Table 1: the shirt with sleeves to the wrist (faces here)
    "trouserleg": (1928, 1),  # not in Table 1: the pant leg to the ankle (faces here)
}

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def mannequin():
    path = resource_dir("examples") / "skirt" / "skirt.usda"
    body = read_scene(path).body
    # the pipeline's field: the one shipped for the mannequin
    return body, cached_distance_field(body.points, body.faces, 1.0, cache_dir=None)


@pytest.mark.parametrize("name", list(TABLE1))
def test_example(mannequin, name):
    body, field = mannequin
    path = resource_dir("examples") / name / f"{name}.usda"
    (sketch,) = read_sketches(path)
    assert sketch.body == "/Mannequin"
    g = sketch_garment(sketch, field, body.points)
    faces, panels = TABLE1[name]
    assert len(g.panel_names) == panels
    assert abs(len(g.F) - faces) <= 0.15 * faces
    for p, pname in enumerate(g.panel_names):
        assert disk_report(g, p)[0], pname
    assert field.sample(g.V).min() >= sketch.offset - 0.05
    assert len(set(g.panel_names)) == panels
    assert all(n.isidentifier() for n in g.panel_names)
    if name == "skirt":
        assert sum(s.kind == "dart" for s in g.seams) == 4
    if name == "skirt_nodarts":
        assert not any(s.kind == "dart" for s in g.seams)
    if name == "shirt":
        assert set(g.panel_names) == {
            "front",
            "back",
            "sleeve_left_front",
            "sleeve_left_back",
            "sleeve_right_front",
            "sleeve_right_back",
        }
    assert np.isfinite(g.V).all()


def test_example_stages_validate():
    from usdgarment.usd import validate_stage

    for name in TABLE1:
        assert validate_stage(resource_dir("examples") / name / f"{name}.usda") == [], name


def _seam_sides(g, patterns):
    """(name, length on one side, length on the other) of every seam, cm."""
    out = []
    for seam in g.seams:
        if seam.kind != "seam":
            continue
        a, b = seam.panels
        sides = [
            float(np.linalg.norm(np.diff(patterns[p].UV[s.vertices], axis=0), axis=1).sum())
            for p in ((a, b) if a != b else (a,))
            for s in patterns[p].segments
            if s.kind == "seam" and s.name == seam.name
        ]
        out.append((seam.name, *sides[:2]))
    return out


def test_shirt_seams_sew_up_with_the_seam_true_flattening(mannequin):
    # A pattern maker needs both sides of a seam equally long. ABF++ alone lets the rough
    # shirt's seams differ by up to 12.5 %; the border-length refinement keeps every seam
    # within 0.3 % (asserted: 1 %; Sec. 4.4, docs/develop/README.md).
    from usdgarment.flatten import abf
    from usdgarment.patterns.pattern import make_pattern

    body, field = mannequin
    (sketch,) = read_sketches(resource_dir("examples") / "shirt" / "shirt.usda")
    g = sketch_garment(sketch, field, body.points)
    worst = {}
    for border in (False, True):
        pats = []
        for p in range(len(g.panel_names)):
            pm = g.split_panel(p)
            pats.append(make_pattern(g, p, abf(pm.V, pm.F, border_lengths=border)))
        rows = _seam_sides(g, pats)
        assert len(rows) == 12
        worst[border] = max(abs(x - y) / max(x, y) for _, x, y in rows)
    assert worst[False] > 0.03
    assert worst[True] < 0.01
