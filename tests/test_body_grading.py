"""Grading (usdgarment.body.grading and process --body): one sketch on a size run."""

import dataclasses

import numpy as np
import pytest

from usdgarment._resources import resource_dir
from usdgarment.body import body_frame, grade_points, measure_body
from usdgarment.pipeline import densify, grade_sketch, run
from usdgarment.usd import read_sketches
from usdgarment.usd.read_body import read_body

RIGS = resource_dir("rigs")
SKIRT = resource_dir("examples") / "skirt" / "skirt.usda"


@pytest.fixture(scope="module")
def bodies():
    base = read_body(RIGS / "makehuman.usda")
    bind = base.bind_transforms.copy()
    bind[:, 3, :3] *= 1.1
    scaled = dataclasses.replace(base, points=base.points * 1.1, bind_transforms=bind)
    xl = read_body(RIGS / "sizes" / "women_xl.usdc")
    return base, scaled, xl


def test_grading_onto_the_same_body_changes_nothing(bodies):
    base = bodies[0]
    f = body_frame(base)
    (sketch,) = read_sketches(SKIRT)
    for st in sketch.strokes:
        P = densify(st.points, 2.0)
        np.testing.assert_allclose(grade_points(P, f, f), P, atol=1e-9)


def test_grading_onto_a_scaled_body(bodies):
    base, scaled, _ = bodies
    a, b = body_frame(base), body_frame(scaled)
    np.testing.assert_allclose(b.levels, 1.1 * a.levels, atol=0.01)
    hip_y = float(a.levels[2])
    edge = float(a.runs(0, hip_y)[0, 1])  # the hip's right-hand silhouette edge (+x)
    P = np.array([[0.0, hip_y], [0.5 * edge, hip_y], [edge + 2.0, hip_y]])
    G = grade_points(P, a, b)
    edge2 = float(b.runs(0, 1.1 * hip_y)[0, 1])
    np.testing.assert_allclose(G[:, 1], 1.1 * hip_y, atol=0.01)
    assert G[0, 0] == pytest.approx(0.0, abs=1e-6)  # the centre front stays on the centre
    assert G[1, 0] == pytest.approx(0.5 * edge2, abs=0.02)  # inside: relative position
    assert G[2, 0] == pytest.approx(edge2 + 2.0, abs=0.02)  # outside: the same 2 cm
    assert edge2 == pytest.approx(1.1 * edge, abs=0.05)


def test_graded_sketch_is_mirror_symmetric(bodies):
    base, _, xl = bodies
    (sketch,) = read_sketches(SKIRT)
    graded = {s.prim.rsplit("/", 1)[-1]: s.points for s in grade_sketch(sketch, base, xl).strokes}
    np.testing.assert_allclose(graded["side_left"] * [-1, 1], graded["side_seam_right"], atol=0.05)


def _panel_area(UV, F):
    T = UV[F]
    e1, e2 = T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]
    return 0.5 * float(np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]).sum())


@pytest.mark.slow
def test_skirt_on_the_size_run_sits_like_the_original():
    """Each size's skirt keeps the original's distance to its body (min and mean within
    0.5 cm), its patterns grow with the hips, and Table 1 holds."""
    original = run(SKIRT)
    d0 = original.field.sample(original.garment.V)
    areas, hips = [], []
    for size in ("women_s", "women_xl"):
        r = run(SKIRT, body=RIGS / "sizes" / f"{size}.usdc")
        d = r.field.sample(r.garment.V)
        assert abs(d.min() - d0.min()) < 0.5 and abs(d.mean() - d0.mean()) < 0.5, size
        for before, after in zip(r.before, r.after, strict=True):
            assert after.stretch <= before.stretch + 1e-6 and after.stretch < 1.002
        total = 0.0
        for p, panel in enumerate(r.after):
            total += _panel_area(panel.UV, r.garment.split_panel(p).F)
        areas.append(total)
        hips.append(measure_body(r.body).hips)
    assert hips[1] - hips[0] > 15 and areas[1] > 1.05 * areas[0]


def test_process_onto_a_body_that_cannot_be_measured_is_exit_2(tmp_path, capsys):
    from rig_variants import build

    from usdgarment.cli import main

    noarms = build("noarms", tmp_path / "noarms.usda")
    assert main(["process", str(SKIRT), "--body", str(noarms), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert str(noarms) in err and "no arms" in err and not (tmp_path / "o").exists()


@pytest.mark.slow
def test_bake_of_a_graded_scene_bakes_the_other_body(tmp_path):
    """scene.usda of process --body records the body; bake of that scene uses it."""
    from pxr import Usd

    from usdgarment.bake import bake
    from usdgarment.pipeline import process

    body = RIGS / "sizes" / "women_xl.usdc"
    out = tmp_path / "out"
    process(SKIRT, out, quiet=True, body=body)
    (frame,) = bake(out / "scene.usda", tmp_path / "frames", (2.0, 2.0), quiet=True)
    frame_stage = Usd.Stage.Open(str(frame))
    whole_stage = Usd.Stage.Open(str(out / "folds.usda"))
    baked = frame_stage.GetPrimAtPath("/Garment/Folds").GetAttribute("points").Get(2)
    whole = whole_stage.GetPrimAtPath("/Garment/Folds").GetAttribute("points").Get(2)
    np.testing.assert_array_equal(np.asarray(baked), np.asarray(whole))
