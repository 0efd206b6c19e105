"""The command line: inspect, exit statuses, and no partial output on bad input."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pxr import Usd, UsdGeom

from usdgarment.cli import main
from usdgarment.usd import write_sketch


def _stage_with_sketch(tmp_path: Path, test_body_stage: Path, strokes) -> Path:
    path = tmp_path / "input.usda"
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    body = stage.DefinePrim("/Body")
    body.GetReferences().AddReference(str(test_body_stage))
    write_sketch(stage, "/Sketches/skirt", strokes, body="/Body")
    stage.GetRootLayer().Save()
    return path


def test_inspect_lists_body_poses_and_sketches(tmp_path, test_body_stage, capsys):
    square = np.array([[-20.0, 110.0], [20.0, 110.0], [20.0, 70.0], [-20.0, 70.0], [-20.0, 110.0]])
    path = _stage_with_sketch(tmp_path, test_body_stage, [("outline", "contour", "front", square)])
    assert main(["inspect", str(path)]) == 0
    text = capsys.readouterr().out
    for word in ("elbows_bent", "knees_bent", "/Sketches/skirt", "contour"):
        assert word in text


def test_missing_input_is_exit_2_naming_the_file(tmp_path, capsys):
    out = tmp_path / "out"
    missing = tmp_path / "nope.usda"
    assert main(["process", str(missing), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert "nope.usda" in err
    assert not out.exists()


def test_unknown_stroke_kind_is_exit_2_naming_the_prim_and_leaves_no_output(
    tmp_path, test_body_stage, capsys
):
    line = np.array([[-20.0, 110.0], [20.0, 110.0]])
    path = _stage_with_sketch(tmp_path, test_body_stage, [("bad", "contour", "front", line)])
    stage = Usd.Stage.Open(str(path))
    stage.GetPrimAtPath("/Sketches/skirt/bad").GetAttribute("garment:stroke:kind").Set("pleat")
    stage.GetRootLayer().Save()
    out = tmp_path / "out"
    assert main(["process", str(path), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert "/Sketches/skirt/bad" in err and "input.usda" in err
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out.")]


def test_stage_without_skeleton_is_exit_2(tmp_path, capsys):
    path = tmp_path / "empty.usda"
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.Mesh.Define(stage, "/Mesh")
    stage.GetRootLayer().Save()
    out = tmp_path / "out"
    assert main(["process", str(path), "-o", str(out), "-q"]) == 2
    assert "empty.usda" in capsys.readouterr().err
    assert not out.exists()


def test_existing_output_is_kept_when_input_is_bad(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("previous run")
    assert main(["process", str(tmp_path / "missing.usda"), "-o", str(out), "-q"]) == 2
    assert (out / "keep.txt").read_text() == "previous run"


@pytest.mark.parametrize("args", [["--help"], ["process", "--help"]])
def test_console_script_help(args):
    done = subprocess.run(
        [sys.executable, "-m", "usdgarment.cli", *args], capture_output=True, text=True
    )
    assert done.returncode == 0
    assert "usdgarment" in done.stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--fabric", "nonsense"], "unknown fabric 'nonsense'"),
        (["--iterations", "-1"], "--iterations must be >= 0"),
        (["--sketch", "nope"], "no GarmentSketch named 'nope'"),
    ],
)
def test_bad_options_are_exit_2_before_any_work(tmp_path, capsys, args, message):
    from usdgarment._resources import resource_dir

    example = resource_dir("examples") / "pantleg" / "pantleg.usda"
    out = tmp_path / "out"
    assert main(["process", str(example), "-o", str(out), "-q", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and "pantleg.usda" in err
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--gravity", "2"], "folds option gravity must be in [0, 1], got 2.0"),
        (["--bend-spread", "-1"], "folds option bend_spread must be >= 0 cm"),
        (["--sleeve-push", "nan"], "folds option sleeve_push must be finite"),
    ],
)
def test_bad_folds_flags_are_exit_2_before_any_work(tmp_path, capsys, args, message):
    from usdgarment._resources import resource_dir

    example = resource_dir("examples") / "pantleg" / "pantleg.usda"
    bake = ["bake", str(example), "--frames", "1-2", "-o"]
    for command in (["process", str(example), "-o"], bake):
        out = tmp_path / "out"
        assert main([*command, str(out), "-q", *args]) == 2
        assert message in capsys.readouterr().err
        assert not out.exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--hem", "-1"], "--hem must be in [0, 20] cm"),
        (["--roll", "10"], "--roll must be a roll width in [30, 500] cm"),
    ],
)
def test_bad_pattern_flags_are_exit_2_before_any_work(tmp_path, capsys, args, message):
    from usdgarment._resources import resource_dir

    example = resource_dir("examples") / "pantleg" / "pantleg.usda"
    out = tmp_path / "out"
    assert main(["process", str(example), "-o", str(out), "-q", *args]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_folds_flags_are_parsed_for_process_and_bake():
    from usdgarment.cli import _folds_options, _parser

    args = _parser().parse_args(
        ["process", "-o", "x", "--gravity", "0.5", "--sleeve-push", "3", "--exact-pass", "never"]
    )
    assert _folds_options(args) == {"gravity": 0.5, "sleeve_push": 3.0, "exact_pass": "never"}
    args = _parser().parse_args(["bake", "--frames", "1", "-o", "x", "--bend-spread", "0"])
    assert _folds_options(args) == {"bend_spread": 0.0}
    with pytest.raises(SystemExit) as stop:
        _parser().parse_args(["process", "--exact-pass", "sometimes"])
    assert stop.value.code == 2
