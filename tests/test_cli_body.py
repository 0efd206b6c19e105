"""The command line with other characters: joint maps, skeletons without limbs, and a
closed pipe."""

import json
import os
import subprocess
import sys

import pytest
from rig_variants import RIG, build, sketch_on

from usdgarment.cli import main

ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}


def test_inspect_into_a_closed_pipe_is_quiet():
    """`usdgarment inspect X | head -1`: no traceback, no 'internal error', exit 141."""
    reader = subprocess.Popen(
        [sys.executable, "-m", "usdgarment.cli", "inspect", str(RIG)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=ENV,
    )
    reader.stdout.close()  # what head does once it has its lines: here before any
    err = reader.stderr.read().decode()
    assert reader.wait(timeout=120) == 141
    assert err == ""


def test_shirt_on_a_skeleton_without_arms_is_exit_2(tmp_path, capsys):
    stage = sketch_on("shirt", build("noarms", tmp_path / "noarms.usda"), tmp_path / "in.usda")
    out = tmp_path / "out"
    assert main(["process", str(stage), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert "/Mannequin/Skeleton" in err and "no left arm" in err and "joint map" in err
    assert not out.exists()


def test_bad_joint_map_file_is_exit_2(tmp_path, capsys):
    bad = tmp_path / "map.json"
    bad.write_text(json.dumps({"left_arm": "LeftArm"}))
    assert main(["process", str(RIG), "-o", str(tmp_path / "o"), "--joint-map", str(bad)]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "unknown joint map keys ['left_arm']" in err


def test_joint_map_naming_an_unknown_joint_is_exit_2(tmp_path, capsys):
    from usdgarment._resources import resource_dir

    jm = tmp_path / "map.json"
    jm.write_text(json.dumps({"upperarm_l": "mixamorig_LeftArm"}))
    shirt = resource_dir("examples") / "shirt" / "shirt.usda"
    assert main(["process", str(shirt), "-o", str(tmp_path / "o"), "--joint-map", str(jm)]) == 2
    err = capsys.readouterr().err
    assert "/Mannequin/Skeleton" in err and "no joint named 'mixamorig_LeftArm'" in err


@pytest.mark.slow
def test_shirt_on_a_24_joint_mixamo_skeleton(tmp_path):
    """The issue's reproduction: exit 1 (zero-length control edge) before."""
    stage = sketch_on("shirt", build("mixamo24", tmp_path / "m24.usda"), tmp_path / "in.usda")
    out = tmp_path / "out"
    assert main(["process", str(stage), "-o", str(out), "-q"]) == 0
    report = json.loads((out / "report.json").read_text())
    assert len(report["panels"]) == 6
    assert all(p["penetrating_vertices"] == 0 for p in report["poses"])


@pytest.mark.slow
def test_mannequin_command(tmp_path, capsys):
    out = tmp_path / "body.usda"
    args = ["--height", "180", "--chest", "104", "--waist", "88", "--hips", "102"]
    assert main(["mannequin", *args, "--sex", "male", "-o", str(out), "-q"]) == 0
    assert capsys.readouterr().err == ""
    assert main(["inspect", str(out)]) == 0
    text = capsys.readouterr().out
    assert "height: 180.0 cm" in text
    line = next(x for x in text.splitlines() if "measurements" in x)
    for value in ("chest 104.0 cm", "hips 102.0 cm"):
        assert value in line
    bad = tmp_path / "bad.usda"
    assert (
        main(
            [
                "mannequin",
                "--height",
                "170",
                "--chest",
                "300",
                "--waist",
                "80",
                "--hips",
                "100",
                "-o",
                str(bad),
            ]
        )
        == 2
    )
    assert "cannot reach a chest girth of 300" in capsys.readouterr().err
    assert not bad.exists() and not list(tmp_path.glob(".bad*"))
