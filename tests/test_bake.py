"""usdgarment.bake and usdgarment.approved: bake poses the garment that process recorded
(never sketch, develop or flatten again), whatever became of the input's strokes; a raw
input is processed first, and says so."""

import logging
import shutil

import numpy as np
import pytest
from conftest import copy_example
from pxr import Usd, UsdGeom

import usdgarment.pipeline
from usdgarment.approved import garment_of_input, load_garment, recorded_dressing
from usdgarment.bake import bake, parse_frames
from usdgarment.cli import main
from usdgarment.dress import Dressing
from usdgarment.errors import InputError


def _process_points(outdir):
    stage = Usd.Stage.Open(str(outdir / "folds.usda"))
    attr = stage.GetPrimAtPath("/Garment/Folds").GetAttribute("points")
    return {t: np.asarray(attr.Get(t)) for t in attr.GetTimeSamples()}


def _frame_points(path, t):
    stage = Usd.Stage.Open(str(path))
    return np.asarray(stage.GetPrimAtPath("/Garment/Folds").GetAttribute("points").Get(t))


def _forbid_the_pipeline(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("a pipeline stage ran during bake of a processed scene")

    for name in ("run", "sketch_garment", "approximate_with_history", "abf"):
        monkeypatch.setattr(usdgarment.pipeline, name, refuse)
    monkeypatch.setattr(Dressing, "__init__", refuse)


def test_bake_of_the_scene_poses_the_recorded_garment(pantleg_outdir, tmp_path, monkeypatch):
    _forbid_the_pipeline(monkeypatch)
    expected = _process_points(pantleg_outdir)
    written = bake(pantleg_outdir / "scene.usda", tmp_path / "frames", (0, 9), quiet=True)
    assert [p.name for p in written] == [f"folds.{f:04d}.usdc" for f in range(10)]
    for path, t in zip(written, sorted(expected), strict=True):
        np.testing.assert_array_equal(_frame_points(path, t), expected[t])


def test_every_name_of_a_process_output_finds_its_garment(pantleg_outdir):
    dressing = pantleg_outdir / "dressing.usdc"
    for name in ("scene.usda", "garment.usda", "dressing.usdc"):
        assert recorded_dressing(pantleg_outdir / name) == dressing
    assert recorded_dressing(pantleg_outdir) == dressing
    assert recorded_dressing(usdgarment.pipeline.default_input()) is None


@pytest.mark.slow
def test_strokes_edited_after_process_do_not_change_the_bake(tmp_path):
    """The approved garment is baked, not the input's current strokes: the strokes moved
    by 1 cm (which gives another garment) still bake process's folds."""
    source = copy_example("pantleg", tmp_path / "input")
    out = tmp_path / "out"
    usdgarment.pipeline.process(source, out, quiet=True)
    expected = _process_points(out)
    stage = Usd.Stage.Open(str(source))
    strokes = [p for p in stage.Traverse() if p.IsA(UsdGeom.BasisCurves)]
    assert strokes
    for prim in strokes:
        attr = UsdGeom.BasisCurves(prim).GetPointsAttr()
        attr.Set(np.asarray(attr.Get()) + np.float32([1.0, 0.0, 0.0]))
    stage.Save()
    # What the edited input would give now: another garment.
    edited = garment_of_input(source).dressing
    recorded = load_garment(out).dressing
    assert (
        edited.n_vertices != recorded.n_vertices
        or np.abs(edited.pose(3) - recorded.pose(3)).max() > 0.1
    )
    written = bake(out / "scene.usda", tmp_path / "frames", (2, 4), quiet=True)
    for path, t in zip(written, (2.0, 3.0, 4.0), strict=True):
        np.testing.assert_array_equal(_frame_points(path, t), expected[t])

    # The mannequin's rest mesh changed: the recorded garment no longer fits it.
    body = recorded.body
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath(body.prim))
    points = mesh.GetPointsAttr()
    points.Set(np.asarray(points.Get()) * np.float32(1.01))
    stage.Save()
    with pytest.raises(InputError, match="no longer the one the garment was fitted to") as e:
        bake(out / "scene.usda", tmp_path / "frames", (2, 2), quiet=True)
    assert e.value.prim == body.prim


def test_bake_of_a_raw_input_says_it_processes_first(tmp_path, caplog):
    source = copy_example("pantleg", tmp_path / "input")
    with caplog.at_level(logging.WARNING, logger="usdgarment"):
        (path,) = bake(source, tmp_path / "frames", (1, 1), quiet=True)
    assert "is an input stage, not a process output: processing it first" in caplog.text
    assert path.is_file()


def test_options_other_than_the_recorded_ones_are_input_errors(pantleg_outdir, tmp_path):
    scene = pantleg_outdir / "scene.usda"
    for kwargs, message in (
        ({"iterations": 3}, "--iterations 3 \\(recorded 15\\)"),
        ({"fabric": "silk"}, "--fabric silk \\(recorded cotton\\)"),
        ({"folds": {"bend_spread": 0.0}}, "--bend-spread 0.0 \\(recorded 6.0\\)"),
    ):
        with pytest.raises(InputError, match=message):
            bake(scene, tmp_path / "frames", (1, 1), quiet=True, **kwargs)
    # The recorded values themselves are fine.
    bake(scene, tmp_path / "frames", (1, 1), quiet=True, iterations=15, fabric="cotton")
    assert not list((tmp_path / "frames").glob(".*"))


def test_bad_input_exits_2_naming_what_to_fix(pantleg_outdir, tmp_path, capsys):
    scene = str(pantleg_outdir / "scene.usda")
    x = str(tmp_path / "x")
    lonely = tmp_path / "lonely"
    lonely.mkdir()
    shutil.copy(pantleg_outdir / "garment.usda", lonely / "garment.usda")
    for argv, message in (
        (["bake", scene, "--frames", "9-3", "-o", x], "the end comes before the start"),
        (["bake", scene, "--frames", "a-b", "-o", x], "--frames must look like 1-24"),
        (["bake", scene, "--frames", "50-60", "-o", x], "no pose time code"),
        (["bake", scene, "--frames", "1", "-o", x, "--workers", "0"], "--workers must be"),
        (["bake", scene, "--frames", "1", "-o", x, "--scheduler", "x y"], "tcp://HOST:PORT"),
        (
            ["bake", str(lonely / "garment.usda"), "--frames", "1", "-o", x],
            "has no dressing.usdc beside it",
        ),
    ):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert message in err, (argv, err)
        assert err.count("usdgarment: error:") == 1
    assert not (tmp_path / "x").exists()


def test_parse_frames():
    assert parse_frames("1-24") == (1.0, 24.0)
    assert parse_frames("5") == (5.0, 5.0)
    with pytest.raises(InputError, match="finite"):
        parse_frames("1-inf")


def test_a_garment_recorded_by_other_code_is_named_when_it_cannot_be_posed(
    pantleg_outdir, tmp_path, caplog
):
    """dressing.usdc records a hash of the source of the modules whose classes it holds:
    written by other code, bake warns; if that code's Dressing lacked something this
    one's pose needs, exit 2 says to process again (not an internal error)."""
    from pxr import Sdf, Vt

    copy = tmp_path / "dressing.usdc"
    copy.write_bytes((pantleg_outdir / "dressing.usdc").read_bytes())
    layer = Sdf.Layer.FindOrOpen(str(copy))
    data = dict(layer.customLayerData["usdgarment"])
    assert "usdgarment.dress.pose" in data["code"]
    data["code"] = {**dict(data["code"]), "usdgarment.dress.pose": "0" * 16}
    layer.customLayerData = {"usdgarment": data}
    layer.Save()
    with caplog.at_level(logging.WARNING, logger="usdgarment"):
        bake(copy, tmp_path / "frames", (1, 1), quiet=True)
    assert "written by other code of usdgarment.dress.pose" in caplog.text

    # An older Dressing without one of the arrays every pose uses.
    root = layer.GetPrimAtPath("/Dressing")
    info = dict(root.customData["usdgarment"])
    info["order"] = Vt.StringArray([s for s in info["order"] if s != "_c_posed_rest"])
    root.customData = {"usdgarment": info}
    root.RemoveProperty(root.attributes["state:_c_posed_rest"])
    layer.Save()
    with pytest.raises(InputError, match="cannot be posed by this usdgarment .*AttributeError"):
        bake(copy, tmp_path / "frames", (2, 2), quiet=True)
