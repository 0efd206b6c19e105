"""The public API (usdgarment.api, re-exported by usdgarment): load, make_garment, Garment,
process, and scenes made of arrays."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import usdgarment as ug
from usdgarment.metrics import l2_stretch


def _area(X, F):
    """Total area of triangles ``F`` over points ``X`` (n,2) or (n,3)."""
    X = np.column_stack([X, np.zeros(len(X))]) if X.shape[1] == 2 else X
    return 0.5 * float(
        np.linalg.norm(np.cross(X[F[:, 1]] - X[F[:, 0]], X[F[:, 2]] - X[F[:, 0]]), axis=1).sum()
    )


@pytest.fixture(scope="module")
def bra():
    scene = ug.load(ug.example("bra"))
    return scene, ug.make_garment(scene, sketch="bra")


def test_geometry_packages_import_without_pxr():
    code = (
        "import sys, usdgarment, usdgarment.flatten, usdgarment.develop, usdgarment.sketch, "
        "usdgarment.body, usdgarment.dress, usdgarment.folds, usdgarment.patterns, "
        "usdgarment.metrics, usdgarment.scene\n"
        "print(sorted(m for m in sys.modules if m == 'pxr' or m.startswith('pxr.')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_schema_known_after_import_usdgarment_without_usdgarment_usd():
    code = (
        "import usdgarment\n"
        "from pxr import Usd\n"
        "print(Usd.SchemaRegistry().FindConcretePrimDefinition('GarmentSketch') is not None)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "True"


def test_garment_panels_table_patterns_and_poses(bra):
    scene, g = bra
    assert g.panels == [s["name"] for s in g.table1]
    for row in g.table1:
        assert row["faces"] > 100
        assert row["stretch_after"] < row["stretch_before"]
    V, F, panel = g.mesh
    for p, name in enumerate(g.panels):
        UV = g.pattern(name)
        Fp = g.pattern_faces(name)
        assert UV.shape[1] == 2 and Fp.max() < len(UV)
        assert len(Fp) == np.count_nonzero(panel == p)
        # the pattern is the panel unfolded at true size: nearly isometric, the 3D area
        pt = g._pattern(name)
        assert 1.0 <= l2_stretch(pt.V, pt.F, UV) < 1.005
        assert _area(UV, Fp) == pytest.approx(_area(pt.V, pt.F), rel=5e-3)
    t = scene.body.times
    rest, posed = g.pose(t[0]), g.pose(t[-1])
    assert rest.shape == posed.shape and rest.shape[1] == 3
    assert g.fold_faces.max() < len(rest)
    assert not np.allclose(rest, posed)
    with pytest.raises(KeyError):
        g.pose(float(t.max()) + 0.5)
    with pytest.raises(KeyError):
        g.pattern("no_such_panel")


@pytest.mark.slow
def test_write_equals_process(bra, tmp_path):
    _, g = bra
    g.write(tmp_path / "api")
    ug.process(ug.example("bra"), tmp_path / "cli", quiet=True)
    for name in ("garment.usda", "folds.usda", "scene.usda"):
        a = (tmp_path / "api" / name).read_bytes()
        b = (tmp_path / "cli" / name).read_bytes()
        assert a == b, name


@pytest.mark.slow
def test_scene_made_of_arrays(bra, tmp_path):
    scene, g = bra
    body = ug.Body.from_arrays(scene.body.points, scene.body.faces)
    sk = scene.sketches[0]
    strokes = [(s.kind, s.side, s.points, s.pin) for s in sk.strokes]
    sketch = ug.Sketch.from_arrays(
        "bra",
        strokes,
        fabric=sk.fabric,
        iterations=sk.iterations,
        wrap=sk.wrap,
        offset=sk.offset,
        edge_length=sk.edge_length,
    )
    g2 = ug.make_garment(ug.Scene(body, (sketch,)))
    # the same body at rest and the same strokes: the same garment
    assert [r["faces"] for r in g2.table1] == [r["faces"] for r in g.table1]
    assert g2.table1[0]["stretch_after"] == pytest.approx(g.table1[0]["stretch_after"], 1e-6)
    g2.write(tmp_path / "mem")
    from usdgarment.usd import open_stage, validate_stage

    stage = open_stage(tmp_path / "mem" / "scene.usda")
    assert stage.GetPrimAtPath("/Body/Mesh").IsValid()
    assert stage.GetPrimAtPath("/Garment/Folds").IsValid()
    assert validate_stage(stage) == []


def test_bad_options_and_inputs(tmp_path):
    with pytest.raises(TypeError):
        ug.make_garment(ug.load(ug.example("bra")), colour="red")
    with pytest.raises(ug.InputError):
        ug.example("no_such_garment")
    with pytest.raises(ValueError):
        ug.Sketch.from_arrays("x", [("contour", "sideways", np.zeros((3, 2)))])
    with pytest.raises(ValueError):
        ug.Body.from_arrays(np.zeros((4, 2)), np.zeros((1, 3)))
    assert isinstance(ug.example("skirt"), Path)
