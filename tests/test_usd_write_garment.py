"""Tests for usdgarment.usd.write_garment: the scene layer (one renderable garment, the body
placed in cm, Y up whatever the input's units, up axis and ancestors)."""

from pathlib import Path

import numpy as np
import pytest
from pxr import Usd, UsdGeom

from usdgarment.usd.read_body import read_body
from usdgarment.usd.write_body import write_body_stage
from usdgarment.usd.write_garment import (
    MeshOutput,
    PanelOutput,
    body_placement,
    write_folds,
    write_garment,
    write_scene,
)


def renderable_meshes(stage: Usd.Stage, time: float | None = None) -> list[str]:
    """Paths of the Meshes a renderer draws at ``time``: visible, purpose default or render."""
    time = Usd.TimeCode.Default() if time is None else Usd.TimeCode(time)
    paths = []
    for prim in stage.Traverse():
        if not prim.IsA(UsdGeom.Mesh):
            continue
        img = UsdGeom.Imageable(prim)
        if img.ComputeVisibility(time) == UsdGeom.Tokens.invisible:
            continue
        if img.ComputePurpose() not in (UsdGeom.Tokens.default_, UsdGeom.Tokens.render):
            continue
        paths.append(str(prim.GetPath()))
    return paths


def _garment(outdir: Path, times) -> None:
    """A two-triangle garment (Surface and Folds) with folds samples at ``times``."""
    V = np.array([[0.0, 100.0, 10.0], [20.0, 100.0, 10.0], [0.0, 120.0, 10.0], [20, 120, 10]])
    F = np.array([[0, 1, 2], [1, 3, 2]])
    mesh = MeshOutput(V, F)
    panel = PanelOutput("front", np.arange(2), V[[0, 1, 3, 2], :2])
    write_garment(outdir / "garment.usda", mesh, [panel], folds=MeshOutput(V, F))
    write_folds(outdir / "folds.usda", np.asarray(times, float), np.repeat(V[None], len(times), 0))


def _scene(tmp_path: Path, body_path: Path, root: str, times) -> Usd.Stage:
    out = tmp_path / "out"
    out.mkdir()
    _garment(out, times)
    placement = body_placement(Usd.Stage.Open(str(body_path)), root)
    write_scene(
        out / "scene.usda",
        f"../{body_path.name}",
        root,
        start=float(min(times)),
        end=float(max(times)),
        placement=placement,
    )
    return Usd.Stage.Open(str(out / "scene.usda"))


def test_scene_renders_only_the_folds_and_garment_alone_shows_the_surface(
    tmp_path, capsule_arrays, test_body
):
    body = tmp_path / "body.usda"
    write_body_stage(body, capsule_arrays)
    scene = _scene(tmp_path, body, "/Body", test_body.times)
    for t in test_body.times:
        garment = [p for p in renderable_meshes(scene, t) if p.startswith("/Garment")]
        assert garment == ["/Garment/Folds"]
    assert scene.GetPrimAtPath("/Garment/Surface").IsA(UsdGeom.Mesh)  # kept for inspection
    alone = Usd.Stage.Open(str(tmp_path / "out" / "garment.usda"))
    assert sorted(renderable_meshes(alone)) == ["/Garment/Folds", "/Garment/Surface"]
    # The body of an input in cm, Y up, at the root: nothing authored on it.
    assert not scene.GetPrimAtPath("/Body").GetAttribute("xformOpOrder").HasAuthoredValue()


@pytest.mark.parametrize("units", [(1.0, "Z"), (0.001, "Y"), (0.0254, "Z")])
def test_scene_places_any_units_and_up_axis_on_the_garment(tmp_path, capsule_arrays, units):
    """A body in metres (mm, inches), Z up, under a transformed ancestor: in scene.usda it
    lies where read_body puts it (cm, Y up), which is where the garment is made."""
    mpu, up = units
    path = tmp_path / "body.usda"
    write_body_stage(
        path, capsule_arrays, root="/World/Character/Body", meters_per_unit=mpu, up_axis=up
    )
    stage = Usd.Stage.Open(str(path))
    world = UsdGeom.Xform.Define(stage, "/World")
    world.AddTranslateOp().Set((0.3 / mpu, 0.0, 0.0))  # 30 cm along x
    character = UsdGeom.Xform.Define(stage, "/World/Character")
    character.AddRotateYOp().Set(30.0)
    stage.GetRootLayer().Save()
    expected = read_body(path)

    scene = _scene(tmp_path, path, "/World/Character/Body", expected.times)
    assert UsdGeom.GetStageMetersPerUnit(scene) == 0.01
    in_scene = read_body(scene, body_prim="/Body")
    scale = np.abs(expected.points).max()
    np.testing.assert_allclose(in_scene.points, expected.points, rtol=0, atol=1e-5 * scale)
    np.testing.assert_allclose(
        in_scene.posed_points, expected.posed_points, rtol=0, atol=1e-5 * scale
    )
    assert sorted(renderable_meshes(scene)) == ["/Body/Mesh", "/Garment/Folds"]


def test_a_body_that_resets_the_transform_stack_keeps_only_the_unit_conversion(
    tmp_path, capsule_arrays
):
    path = tmp_path / "body.usda"
    write_body_stage(path, capsule_arrays, root="/World/Body", meters_per_unit=1.0, up_axis="Z")
    stage = Usd.Stage.Open(str(path))
    UsdGeom.Xform.Define(stage, "/World").AddTranslateOp().Set((5.0, 0.0, 0.0))
    body = UsdGeom.Xformable(stage.GetPrimAtPath("/World/Body"))
    body.SetResetXformStack(True)
    body.AddTranslateOp().Set((0.0, 0.0, 0.2))
    stage.GetRootLayer().Save()
    expected = read_body(path)
    scene = _scene(tmp_path, path, "/World/Body", expected.times)
    in_scene = read_body(scene, body_prim="/Body")
    np.testing.assert_allclose(in_scene.points, expected.points, rtol=0, atol=1e-4)
    order = scene.GetPrimAtPath("/Body").GetAttribute("xformOpOrder").Get()
    assert list(order) == ["xformOp:transform:usdgarmentPlacement", "xformOp:translate"]


@pytest.mark.parametrize("units", [(0.01, "Y"), (1.0, "Z")])
def test_blender_imports_one_garment_on_the_body(tmp_path, capsule_arrays, units):
    """Blender's USD importer with its defaults (it skips guide prims): per frame one
    garment mesh, the folds, and the body where read_body puts it (Blender: metres, Z up)."""
    bpy = pytest.importorskip("bpy")
    mpu, up = units
    path = tmp_path / "body.usda"
    write_body_stage(path, capsule_arrays, meters_per_unit=mpu, up_axis=up)
    expected = read_body(path)
    _scene(tmp_path, path, "/Body", expected.times)

    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.wm.usd_import(filepath=str(tmp_path / "out" / "scene.usda"))
    scene = bpy.context.scene
    meshes = {o.name: o for o in scene.objects if o.type == "MESH"}
    assert sorted(meshes) == ["Folds", "Mesh"]
    for frame in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(frame)
        shown = [o for o in meshes.values() if not o.hide_render and o.visible_get()]
        assert sorted(o.name for o in shown) == ["Folds", "Mesh"]
    scene.frame_set(scene.frame_start)
    graph = bpy.context.evaluated_depsgraph_get()
    body = meshes["Mesh"].evaluated_get(graph)
    P = np.array([tuple(body.matrix_world @ v.co) for v in body.to_mesh().vertices])
    # Blender's metres, Z up -> cm, Y up (x, y, z) = 100 (x, z, -y).
    P_cm = 100.0 * np.stack([P[:, 0], P[:, 2], -P[:, 1]], axis=1)
    lo, hi = expected.posed_points[0].min(axis=0), expected.posed_points[0].max(axis=0)
    np.testing.assert_allclose(P_cm.min(axis=0), lo, atol=0.05)
    np.testing.assert_allclose(P_cm.max(axis=0), hi, atol=0.05)


@pytest.mark.slow
def test_a_metres_z_up_copy_of_an_example_gets_its_body_on_the_garment(tmp_path):
    """The pant leg example rewritten in metres, Z up (body and sketch, rest pose only):
    ``process`` reads it in cm, Y up, and its scene.usda puts the body back there, round the
    garment; the copy at the stage's own scale would be 100 times too small and lying."""
    from example_copies import metres_z_up_copy
    from scipy.spatial import cKDTree

    from usdgarment._resources import resource_dir
    from usdgarment.pipeline import process

    body = read_body(resource_dir("examples") / "pantleg" / "pantleg.usda")
    copy = metres_z_up_copy("pantleg", tmp_path, iterations=2)
    assert 'upAxis = "Z"' in copy.read_text()

    out = tmp_path / "out"
    process(copy, out, quiet=True)
    scene = Usd.Stage.Open(str(out / "scene.usda"))
    in_scene = read_body(scene, body_prim="/Mannequin")
    np.testing.assert_allclose(in_scene.points, body.points, rtol=0, atol=1e-3)
    folds = scene.GetPrimAtPath("/Garment/Folds").GetAttribute("points")
    P = np.asarray(folds.Get(folds.GetTimeSamples()[0]), np.float64)
    gap = cKDTree(in_scene.points).query(P)[0]
    assert gap.max() < 10.0  # the pant leg round the leg, in the scene's cm
