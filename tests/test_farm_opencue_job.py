"""usdgarment.farm.opencue_job: the OpenCue job (pyoutline's specification) bakes the
approved garment in chunks and then assembles it; run as a render node would run it
(tokens substituted), its folds are process's."""

import os
import shlex
import subprocess
import sys
import xml.etree.ElementTree as Et
from pathlib import Path

import numpy as np
import pytest
from pxr import Usd

from usdgarment.cli import main
from usdgarment.errors import InputError
from usdgarment.farm import opencue_job

REPO = Path(__file__).resolve().parents[1]
COMMAND = f"{shlex.quote(sys.executable)} -m usdgarment.cli"


def _layers(spec: Path) -> dict[str, Et.Element]:
    root = Et.fromstring(spec.read_text())
    return {layer.get("name"): layer for layer in root.iter("layer")}


def _chunks(frame_range: str, chunk: int) -> list[tuple[int, int]]:
    """OpenCue's chunks of a ``A-B`` range: runs of ``chunk`` frames, the last shorter."""
    a, b = (int(x) for x in frame_range.split("-"))
    return [(f, min(f + chunk - 1, b)) for f in range(a, b + 1, chunk)]


def _render_node(cmd: str, start: int, end: int) -> None:
    """Run a layer's command as RQD does: frame tokens substituted, in a shell."""
    cmd = cmd.replace("#FRAME_START#", str(start)).replace("#FRAME_END#", str(end))
    cmd = cmd.replace("#IFRAME#", str(start))
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
    }
    done = subprocess.run(cmd, shell=True, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, (cmd, done.stderr)


@pytest.mark.slow
def test_the_job_run_as_a_farm_would_gives_the_folds_of_process(pantleg_outdir, tmp_path):
    job = tmp_path / "job.xml"
    frames_dir = tmp_path / "frames"
    assert (
        main(
            [
                "opencue",
                str(pantleg_outdir / "scene.usda"),
                "--frames",
                "0-9",
                "--chunk",
                "4",
                "-o",
                str(job),
                "--frames-dir",
                str(frames_dir),
                "--command",
                COMMAND,
                "-q",
            ]
        )
        == 0
    )
    root = Et.fromstring(job.read_text())
    layers = _layers(job)
    assert list(layers) == ["bake", "assemble"]
    bake, assemble = layers["bake"], layers["assemble"]
    assert bake.findtext("range") == "0-9" and bake.findtext("chunk") == "4"
    assert "#FRAME_START#-#FRAME_END#" in bake.findtext("cmd")
    (depend,) = root.iter("depend")
    assert depend.get("type") == "LAYER_ON_LAYER"
    assert (depend.findtext("deplayer"), depend.findtext("onlayer")) == ("assemble", "bake")

    chunks = _chunks(bake.findtext("range"), int(bake.findtext("chunk")))
    assert chunks == [(0, 3), (4, 7), (8, 9)]
    for start, end in reversed(chunks):  # render nodes take chunks in any order
        _render_node(bake.findtext("cmd"), start, end)
    _render_node(assemble.findtext("cmd"), 0, 0)

    assembled = frames_dir / "folds.usda"
    a = Usd.Stage.Open(str(pantleg_outdir / "folds.usda"))
    b = Usd.Stage.Open(str(assembled))
    pa = a.GetPrimAtPath("/Garment/Folds").GetAttribute("points")
    pb = b.GetPrimAtPath("/Garment/Folds").GetAttribute("points")
    times = pa.GetTimeSamples()
    assert len(times) == 10
    for t in times:
        np.testing.assert_array_equal(np.asarray(pb.Get(t)), np.asarray(pa.Get(t)))


def test_the_spec_is_deterministic_and_says_where_things_go(pantleg_outdir, tmp_path):
    specs = []
    for name in ("a.xml", "b.xml"):
        out = opencue_job(pantleg_outdir / "scene.usda", (1, 8), 3, tmp_path / name)
        specs.append(out.read_text())
    assert specs[0] == specs[1]
    layers = _layers(tmp_path / "a.xml")
    frames = pantleg_outdir.resolve() / "frames"
    assert shlex.split(layers["bake"].findtext("cmd")) == [
        "usdgarment",
        "bake",
        str((pantleg_outdir / "scene.usda").resolve()),
        "--frames",
        "#FRAME_START#-#FRAME_END#",
        "-o",
        str(frames),
        "-q",
    ]
    assert shlex.split(layers["assemble"].findtext("cmd")) == [
        "usdgarment",
        "assemble",
        str(frames),
        "--frames",
        "1-8",
        "-q",
    ]
    assert not frames.exists()  # writing the job bakes nothing


def test_bad_jobs_are_input_errors(pantleg_outdir, tmp_path):
    from usdgarment.pipeline import default_input

    scene = pantleg_outdir / "scene.usda"
    job = tmp_path / "job.xml"
    with pytest.raises(InputError, match="run usdgarment process INPUT -o OUTDIR first"):
        opencue_job(default_input(), (1, 2), 1, job)
    with pytest.raises(InputError, match="frames 10-240 of 1-240 are not pose time codes"):
        opencue_job(scene, (1, 240), 24, job)
    with pytest.raises(InputError, match="--chunk must be at least 1"):
        opencue_job(scene, (1, 2), 0, job)
    with pytest.raises(InputError, match="whole frames"):
        opencue_job(scene, (1.5, 2), 1, job)
    assert not job.exists()


def test_submit_launches_the_outline_or_says_why_not(pantleg_outdir, tmp_path, monkeypatch):
    """--submit hands the outline to pyoutline's launcher (simple commands, no pycuerun
    wrapper); a Cuebot that cannot be reached is exit 2, after the job file is written."""
    import outline.cuerun

    calls = []

    class Job:
        def name(self):
            return "testing-default-usdgarment-bake-out"

    def launch(self, use_pycuerun=True):
        calls.append((self.get_outline().get_name(), use_pycuerun))
        return [Job()]

    monkeypatch.setattr(outline.cuerun.OutlineLauncher, "launch", launch)
    opencue_job(pantleg_outdir / "scene.usda", (1, 2), 1, tmp_path / "job.xml", submit=True)
    assert calls == [("usdgarment-bake-out", False)]

    def refuse(self, use_pycuerun=True):
        raise ConnectionError("failed to connect to all addresses")

    monkeypatch.setattr(outline.cuerun.OutlineLauncher, "launch", refuse)
    with pytest.raises(InputError, match="could not be submitted.*CUEBOT_HOSTS"):
        opencue_job(pantleg_outdir / "scene.usda", (1, 2), 1, tmp_path / "b.xml", submit=True)
    assert (tmp_path / "b.xml").is_file()
