"""The demo cylinders (Fig. 6, Fig. 9) and their USD writer (usdgarment.usd.folds_demo)."""

import numpy as np
import pytest
from pxr import Usd, UsdGeom

from usdgarment.usd.folds_demo import folds_demo, write_folds_demo
from usdgarment.usd.validate import validate_stage

NAMES = [
    "fig6_diamond",
    "fig6_twist",
    "fig7_full_compression",
    "fig9_diamond_twist",
    "fig9_axis_twist",
    "fig9_bending",
]


def test_folds_demo_writes_valid_usd_and_pngs(tmp_path):
    paths = folds_demo(tmp_path / "out")
    assert sorted(p.name for p in paths) == sorted(
        [f"{n}.usda" for n in NAMES] + [f"{n}.png" for n in NAMES]
    )
    for name in NAMES:
        usd = tmp_path / "out" / f"{name}.usda"
        assert validate_stage(str(usd)) == []
        stage = Usd.Stage.Open(str(usd))
        assert UsdGeom.GetStageMetersPerUnit(stage) == pytest.approx(0.01)
        assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y
        mesh = UsdGeom.Mesh(stage.GetPrimAtPath(f"/FoldsDemo/{name}"))
        pts = np.asarray(mesh.GetPointsAttr().Get(stage.GetStartTimeCode()))
        idx = np.asarray(mesh.GetFaceVertexIndicesAttr().Get())
        assert idx.max() == len(pts) - 1 and np.all(np.isfinite(pts))
        png = (tmp_path / "out" / f"{name}.png").read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 1000
    bend = Usd.Stage.Open(str(tmp_path / "out" / "fig9_bending.usda"))
    attr = UsdGeom.Mesh(bend.GetPrimAtPath("/FoldsDemo/fig9_bending")).GetPointsAttr()
    times = attr.GetTimeSamples()
    assert len(times) == 7 and bend.GetEndTimeCode() == 6.0
    first, last = np.asarray(attr.Get(times[0])), np.asarray(attr.Get(times[-1]))
    assert np.abs(first - last).max() > 1.0  # it does bend


def test_writer_round_trip_and_errors(tmp_path):
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    F = np.array([[0, 1, 2]])
    path = write_folds_demo(tmp_path / "t.usda", [("tri", V, F)], colors=[(1.0, 0.0, 0.0)])
    stage = Usd.Stage.Open(str(path))
    assert stage.GetDefaultPrim().GetPath() == "/FoldsDemo"
    np.testing.assert_allclose(
        np.asarray(UsdGeom.Mesh.Get(stage, "/FoldsDemo/tri").GetPointsAttr().Get()), V
    )
    with pytest.raises(ValueError, match="prim name"):
        write_folds_demo(tmp_path / "u.usda", [("1 bad", V, F)])
    with pytest.raises(ValueError, match="F must"):
        write_folds_demo(tmp_path / "u.usda", [("tri", V, F + 5)])
    with pytest.raises(ValueError, match="V must"):
        write_folds_demo(tmp_path / "u.usda", [("tri", V[:, :2], F)])
