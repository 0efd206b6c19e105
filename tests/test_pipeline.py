"""End to end on the real mannequin: ``usdgarment process`` on the pant leg (the smallest
bundled example) meets the OUTDIR contract, validates, is deterministic, and bake +
assemble gives the single-pass folds."""

import json
import re
from pathlib import Path

import numpy as np
import pytest
from pxr import Sdf, Usd, UsdGeom

from usdgarment._resources import resource_dir
from usdgarment.bake import assemble, bake
from usdgarment.errors import InputError
from usdgarment.pipeline import process
from usdgarment.usd import validate_stage

EXAMPLE = resource_dir("examples") / "pantleg" / "pantleg.usda"


@pytest.fixture(scope="module")
def outdir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("process") / "out"
    process(EXAMPLE, out, quiet=True)
    return out


def test_outdir_holds_the_contract_files(outdir):
    for name in ("garment.usda", "folds.usda", "scene.usda", "report.json"):
        assert (outdir / name).is_file(), name
    report = json.loads((outdir / "report.json").read_text())
    names = [p["name"] for p in report["panels"]]
    for name in names:
        assert (outdir / "patterns" / f"{name}.svg").is_file()
    assert (outdir / "patterns" / "all.pdf").is_file()
    assert (outdir / "patterns" / "garment.dxf").is_file()
    # The pant leg: one piece, cut once, with a hem and a waist, on a few A4 sheets (its
    # true-size pattern with allowances fills 12-13 tiles of A4's printable area).
    (piece,) = report["patterns"]["pieces"]
    assert piece["quantity"] == 1 and {"hem", "waist", "seam"} <= set(piece["borders"])
    assert report["patterns"]["paper"] == "a4" and 1 <= report["patterns"]["sheets"] <= 16
    assert not [p for p in outdir.parent.iterdir() if p.name.startswith(".out.")]


def test_dxf_audits_clean_and_each_block_is_its_svg(outdir):
    import xml.etree.ElementTree as ET

    from ezdxf import recover

    doc, auditor = recover.readfile(str(outdir / "patterns" / "garment.dxf"))
    assert not auditor.has_errors and not doc.audit().has_errors
    blocks = [b for b in doc.blocks if not b.name.startswith("*")]
    assert blocks
    for block in blocks:
        (cut,) = [e for e in block if e.dxftype() == "POLYLINE" and e.dxf.layer == "1"]
        B = np.array([tuple(v.dxf.location)[:2] for v in cut.vertices])
        root = ET.parse(outdir / "patterns" / f"{block.name}.svg").getroot()
        ns = {"s": "http://www.w3.org/2000/svg"}
        pts = root.find("s:g[@id='cut']/s:polygon", ns).get("points").split()
        S = np.array([[float(v) for v in p.split(",")] for p in pts])

        def length(P):
            return np.linalg.norm(P - np.roll(P, -1, axis=0), axis=1).sum()

        def area(P):
            Q = np.roll(P, -1, axis=0)
            return 0.5 * abs(np.sum(P[:, 0] * Q[:, 1] - Q[:, 0] * P[:, 1]))

        assert abs(length(B) - length(S)) <= 0.1  # mm
        assert abs(area(B) - area(S)) <= 1e-3 * area(S)


def test_every_written_stage_validates(outdir):
    for name in ("garment.usda", "folds.usda", "scene.usda"):
        assert validate_stage(outdir / name) == [], name


def test_garment_layer_structure(outdir):
    stage = Usd.Stage.Open(str(outdir / "garment.usda"))
    assert stage.GetDefaultPrim().GetPath() == "/Garment"
    assert Usd.ModelAPI(stage.GetDefaultPrim()).GetKind() == "component"
    assert UsdGeom.GetStageMetersPerUnit(stage) == 0.01
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/Garment/Surface"))
    n_faces = len(mesh.GetFaceVertexCountsAttr().Get())
    pv = UsdGeom.PrimvarsAPI(mesh)
    st = np.asarray(pv.GetPrimvar("st").Get())
    assert pv.GetPrimvar("st").GetInterpolation() == UsdGeom.Tokens.faceVarying
    assert st.shape == (3 * n_faces, 2)
    assert st.min() >= 0.0 and st.max() <= 1.0
    pattern = pv.GetPrimvar("pattern")
    assert pattern.GetInterpolation() == UsdGeom.Tokens.faceVarying
    subsets = UsdGeom.Subset.GetGeomSubsets(mesh, UsdGeom.Tokens.face, "garmentPanel")
    assert UsdGeom.Subset.GetFamilyType(mesh, "garmentPanel") == UsdGeom.Tokens.partition
    faces = np.sort(np.concatenate([np.asarray(s.GetIndicesAttr().Get()) for s in subsets]))
    np.testing.assert_array_equal(faces, np.arange(n_faces))
    for s in subsets:
        curve = stage.GetPrimAtPath(f"/Garment/Patterns/{s.GetPrim().GetName()}")
        assert curve.IsA(UsdGeom.BasisCurves)
        assert np.all(np.asarray(UsdGeom.BasisCurves(curve).GetPointsAttr().Get())[:, 2] == 0)
    assert stage.GetPrimAtPath("/Garment/Folds").IsA(UsdGeom.Mesh)


def test_scene_renders_one_garment_mesh(outdir):
    """scene.usda draws the posed folds only; garment.usda alone still shows the surface."""

    def drawn(stage):
        return [
            str(p.GetPath())
            for p in stage.Traverse()
            if p.IsA(UsdGeom.Mesh)
            and str(p.GetPath()).startswith("/Garment/")
            and UsdGeom.Imageable(p).ComputeVisibility() != UsdGeom.Tokens.invisible
            and UsdGeom.Imageable(p).ComputePurpose()
            in (UsdGeom.Tokens.default_, UsdGeom.Tokens.render)
        ]

    assert drawn(Usd.Stage.Open(str(outdir / "scene.usda"))) == ["/Garment/Folds"]
    alone = Usd.Stage.Open(str(outdir / "garment.usda"))
    assert sorted(drawn(alone)) == ["/Garment/Folds", "/Garment/Surface"]


def test_folds_play_for_every_pose_and_stay_out_of_the_body(outdir):
    from usdgarment.body import signed_distance
    from usdgarment.usd import read_body

    body = read_body(EXAMPLE)
    scene = Usd.Stage.Open(str(outdir / "scene.usda"))
    assert scene.GetStartTimeCode() == body.times.min()
    assert scene.GetEndTimeCode() == body.times.max()
    assert scene.GetPrimAtPath("/Mannequin/Body")
    points = scene.GetPrimAtPath("/Garment/Folds").GetAttribute("points")
    assert sorted(points.GetTimeSamples()) == list(body.times)
    report = json.loads((outdir / "report.json").read_text())
    assert [row["time"] for row in report["poses"]] == list(body.times)
    rest = np.asarray(points.Get(body.times[0]), dtype=np.float64)
    from scipy.spatial import cKDTree

    under = cKDTree(body.points).query(rest)[1]  # body vertex under each fold vertex
    for k, t in enumerate(body.times):
        P = np.asarray(points.Get(t), dtype=np.float64)
        assert np.isfinite(P).all()
        d = signed_distance(P, body.posed_points[k], body.faces)
        assert report["poses"][k]["penetrating_vertices"] == int(np.count_nonzero(d < -0.3))
        assert (d >= -0.3).all(), body.pose_names[k]  # no fold vertex 3 mm inside
        body_moves = np.linalg.norm(body.posed_points[k][under] - body.points[under], axis=1)
        if body_moves.max() > 5.0:  # where the legs move, the folds follow
            assert np.linalg.norm(P - rest, axis=1).max() > 0.5 * body_moves.max()


def test_seams_sew_up(outdir):
    report = json.loads((outdir / "report.json").read_text())
    assert report["seams"]
    for seam in report["seams"]:
        la, lb = seam["length_cm"]
        assert abs(la - lb) <= 0.02 * max(la, lb), seam


def _same_files(outdir, again):
    files = sorted(p.relative_to(outdir) for p in outdir.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(again) for p in again.rglob("*") if p.is_file())
    for rel in files:
        a, b = (outdir / rel).read_bytes(), (again / rel).read_bytes()
        if rel.name == "report.json":  # timings differ; everything else must not
            ra, rb = json.loads(a), json.loads(b)
            ra.pop("timings_s"), rb.pop("timings_s")
            assert ra == rb
        else:
            assert a == b, rel


@pytest.mark.slow
def test_same_input_gives_byte_identical_files(outdir, tmp_path, monkeypatch):
    """Again with a new distance-field cache folder, and once more: the same bytes as the
    module's run. The bundled mannequin's field is shipped, so the folder stays empty."""
    monkeypatch.setenv("USDGARMENT_CACHE", str(tmp_path / "cache"))
    process(EXAMPLE, tmp_path / "cold", quiet=True)
    assert not list((tmp_path / "cache").glob("distance-field-*.npz"))
    process(EXAMPLE, tmp_path / "warm", quiet=True)
    _same_files(outdir, tmp_path / "cold")
    _same_files(outdir, tmp_path / "warm")


def test_cache_folder_from_the_environment(monkeypatch, tmp_path):
    from usdgarment.pipeline import cache_dir

    monkeypatch.setenv("USDGARMENT_CACHE", str(tmp_path))
    assert cache_dir() == tmp_path
    monkeypatch.setenv("USDGARMENT_CACHE", "off")
    assert cache_dir() is None
    monkeypatch.delenv("USDGARMENT_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_dir() == tmp_path / "xdg" / "usdgarment"


@pytest.mark.slow
def test_bake_and_assemble_equal_the_single_pass(outdir, tmp_path):
    frames = tmp_path / "frames"
    bake(EXAMPLE, frames, (1, 3), quiet=True)
    bake(EXAMPLE, frames, (4, 9), quiet=True)
    bake(EXAMPLE, frames, (0, 0), quiet=True)
    assembled = outdir.parent / "assembled"
    assembled.mkdir()
    for name in ("garment.usda", "scene.usda"):
        (assembled / name).write_bytes((outdir / name).read_bytes())
    assemble(frames, assembled / "folds.usda", quiet=True)
    a = Usd.Stage.Open(str(outdir / "scene.usda"))
    b = Usd.Stage.Open(str(assembled / "scene.usda"))
    pa = a.GetPrimAtPath("/Garment/Folds").GetAttribute("points")
    pb = b.GetPrimAtPath("/Garment/Folds").GetAttribute("points")
    for t in pa.GetTimeSamples():
        np.testing.assert_array_equal(np.asarray(pa.Get(t)), np.asarray(pb.Get(t)))
    assert validate_stage(assembled / "folds.usda") == []


def test_assemble_names_missing_frames(tmp_path):
    from usdgarment.errors import InputError

    frames = tmp_path / "frames"
    bake(EXAMPLE, frames, (0, 1), quiet=True)
    (frames / "folds.0001.usdc").rename(frames / "folds.0003.usdc")
    with pytest.raises(InputError, match="frames 1, 2 are missing"):
        assemble(frames, quiet=True)


@pytest.mark.slow
def test_folds_options_reach_the_folds_the_report_and_bake(outdir, tmp_path):
    """``process(folds=...)`` (the CLI's --bend-spread, --exact-pass, ...) changes the posed
    folds, is recorded in report.json and garment.usda, and ``bake`` with the same options
    gives those folds."""
    options = {"bend_spread": 0.0, "exact_pass": "always"}
    out = tmp_path / "out"
    report = process(EXAMPLE, out, quiet=True, folds=options)
    assert report["folds"] == {
        "gravity": 0.0,
        "sleeve_push": 0.0,
        "bend_spread": 0.0,
        "exact_pass": "always",
    }
    garment = Usd.Stage.Open(str(out / "garment.usda"))
    custom = garment.GetDefaultPrim().GetCustomData()
    assert custom["usdgarment"]["folds"]["bend_spread"] == 0.0
    default = json.loads((outdir / "report.json").read_text())["folds"]
    assert default["bend_spread"] == 6.0 and default["exact_pass"] == "auto"
    assert all(p["penetrating_vertices"] == 0 for p in report["poses"])

    knees = next(p["time"] for p in report["poses"] if p["name"] == "knees_bent")
    points = {}
    for name, folder in (("default", outdir), ("options", out)):
        stage = Usd.Stage.Open(str(folder / "folds.usda"))
        attr = stage.GetPrimAtPath("/Garment/Folds").GetAttribute("points")
        points[name] = np.asarray(attr.Get(knees))
    # The knee bend is no longer spread along the leg: the folds move by centimetres.
    assert np.abs(points["options"] - points["default"]).max() > 1.0

    frames = tmp_path / "frames"
    (path,) = bake(EXAMPLE, frames, (knees, knees), quiet=True, folds=options)
    baked_stage = Usd.Stage.Open(str(path))
    baked = baked_stage.GetPrimAtPath("/Garment/Folds").GetAttribute("points")
    np.testing.assert_array_equal(np.asarray(baked.Get(knees)), points["options"])


def test_bad_folds_options_are_input_errors_before_any_work(tmp_path):
    for options, message in (
        ({"gravity": 2.0}, "gravity must be in [0, 1]"),
        ({"bend_spread": -1.0}, "bend_spread must be >= 0"),
        ({"sleeve_push": float("nan")}, "sleeve_push must be finite"),
        ({"exact_pass": "sometimes"}, "exact_pass must be 'auto', 'always' or 'never'"),
        ({"gravty": 0.5}, "unknown folds option(s) ['gravty']"),
    ):
        with pytest.raises(InputError, match=re.escape(message)):
            process(EXAMPLE, tmp_path / "out", quiet=True, folds=options)
        with pytest.raises(InputError, match=re.escape(message)):
            bake(EXAMPLE, tmp_path / "frames", (1, 2), quiet=True, folds=options)
    assert not (tmp_path / "out").exists() and not (tmp_path / "frames").exists()


@pytest.mark.slow
def test_assemble_refuses_frames_baked_with_other_settings(tmp_path):
    """A farm folder where one frame was baked with other folds options: the clips would
    not be one shot, so assemble names the frame and the setting instead of joining them."""
    frames = tmp_path / "frames"
    bake(EXAMPLE, frames, (1, 2), quiet=True)
    (odd,) = bake(EXAMPLE, frames, (3, 3), quiet=True, folds={"bend_spread": 0.0})
    layer = Sdf.Layer.FindOrOpen(str(odd))
    assert layer.customLayerData["usdgarment"]["folds"]["bend_spread"] == 0.0
    message = r"frames 3 were baked .*folds\.bend_spread: 6\.0 vs 0\.0"
    with pytest.raises(InputError, match=message):
        assemble(frames, tmp_path / "folds.usda", quiet=True)
    assert not (tmp_path / "folds.usda").exists()
    bake(EXAMPLE, frames, (3, 3), quiet=True)  # baked again with the others' options
    assert assemble(frames, tmp_path / "folds.usda", quiet=True).is_file()


def test_bake_of_a_written_scene_gives_its_folds(outdir, tmp_path):
    """``bake scene.usda`` (the issue's SCENE_OR_INPUT): the input and settings recorded in
    the garment make the same folds as the process run that wrote the scene, and its
    frames join with frames baked from the input itself."""
    frames = tmp_path / "frames"
    bake(outdir / "scene.usda", frames, (1, 2), quiet=True)
    bake(EXAMPLE, frames, (3, 3), quiet=True)
    single = Usd.Stage.Open(str(outdir / "folds.usda"))
    pa = single.GetPrimAtPath("/Garment/Folds").GetAttribute("points")
    for f in (1, 2, 3):
        layer = Usd.Stage.Open(str(frames / f"folds.{f:04d}.usdc"))
        pb = layer.GetPrimAtPath("/Garment/Folds").GetAttribute("points")
        np.testing.assert_array_equal(np.asarray(pb.Get(f)), np.asarray(pa.Get(f)))
    assert assemble(frames, tmp_path / "folds.usda", quiet=True).is_file()


def test_bake_of_a_scene_without_its_input_is_an_input_error(outdir, tmp_path):
    """A scene moved without the stage it was made from (whose mannequin poses the
    garment): exit 2 naming the recorded garment."""
    for name in ("garment.usda", "dressing.usdc"):
        (tmp_path / name).write_bytes((outdir / name).read_bytes())
    layer = Sdf.Layer.FindOrOpen(str(tmp_path / "dressing.usdc"))
    data = dict(layer.customLayerData["usdgarment"])
    gone = str(tmp_path / "gone.usda")
    data["settings"] = {**dict(data["settings"]), "input": gone}
    data["body"] = {**dict(data["body"]), "file": gone}  # the stage of its mannequin
    layer.customLayerData = {"usdgarment": data}
    layer.Save()
    with pytest.raises(InputError, match="gone.usda.* is gone") as error:
        bake(tmp_path / "garment.usda", tmp_path / "frames", (1, 1), quiet=True)
    assert error.value.file == str(tmp_path / "dressing.usdc")


def test_outputs_are_readable_by_the_studio(outdir, tmp_path):
    """OUTDIR (made with mkdtemp, 0700) and the baked frames (mkstemp, 0600) get the modes
    of an ordinary mkdir and open under the process's umask, so the farm's user and the
    next artist can read them."""
    import os
    import stat

    mask = os.umask(0o022)
    os.umask(mask)
    assert stat.S_IMODE(os.stat(outdir).st_mode) == 0o777 & ~mask
    (frame,) = bake(EXAMPLE, tmp_path / "frames", (1, 1), quiet=True)
    assert stat.S_IMODE(os.stat(frame).st_mode) == 0o666 & ~mask


def test_baking_twice_gives_byte_identical_frames(tmp_path):
    """Frames are binary crate layers (a third of the ASCII size); the same input baked
    twice gives the same bytes."""
    (a,) = bake(EXAMPLE, tmp_path / "a", (2, 2), quiet=True)
    (b,) = bake(EXAMPLE, tmp_path / "b", (2, 2), quiet=True)
    assert a.suffix == ".usdc" and a.read_bytes()[:8] == b"PXR-USDC"
    assert a.read_bytes() == b.read_bytes()


def test_inspect_of_a_written_scene_says_what_made_it(outdir):
    from usdgarment.usd import describe_stage

    text = describe_stage(outdir / "scene.usda")
    assert f"garment: written by usdgarment process from {EXAMPLE.resolve()}" in text
    assert "sketch /Sketches/pantleg" in text and "bend_spread 6.0" in text
    assert "garment:" not in describe_stage(EXAMPLE)  # an input stage: its sketches instead
