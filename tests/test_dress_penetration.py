"""penetration: the independent inside check (Sec. 6.2) on a hand-computed box, and
the pant leg's poses against the straightforward full check."""

import json

import igl
import numpy as np
import pytest
import trimesh

from usdgarment.dress import penetration


@pytest.fixture(scope="module")
def box():
    m = trimesh.creation.box(extents=(10.0, 10.0, 10.0))
    return np.asarray(m.vertices, float), np.asarray(m.faces, np.int64)


def test_box_depths(box):
    V, F = box
    P = np.array([[0.0, 0, 0], [0, 0, 4.5], [0, 0, 4.8], [0, 0, 6.0], [7.0, 7.0, 0.0]])
    count, dmin = penetration(P, V, F)
    assert count == 2  # the centre (5 cm deep) and 5 mm deep; 2 mm deep is tolerated
    assert dmin == pytest.approx(-5.0, abs=1e-9)  # exact


def test_near_surface_is_exact(box):
    V, F = box
    count, dmin = penetration(np.array([[1.0, 2.0, 4.6]]), V, F)
    assert count == 1 and dmin == pytest.approx(-0.4, abs=1e-9)


def test_errors(box):
    V, F = box
    with pytest.raises(ValueError, match="points"):
        penetration(np.zeros((0, 3)), V, F)
    with pytest.raises(ValueError, match="eps"):
        penetration(np.zeros((1, 3)), V, F, eps=-1.0)


def _full(P, V, F, eps=0.3):
    """The straightforward check: every point's exact distance and winding number."""
    d2, _, _ = igl.point_mesh_squared_distance(P, V, F)
    u = np.sqrt(np.maximum(d2, 0.0))
    d = np.where(igl.fast_winding_number(V, F, P) >= 0.5, -u, u)
    return int(np.count_nonzero(d < -eps)), float(d.min())


@pytest.fixture(scope="module")
def pantleg_poses(pantleg_outdir):
    """The pant leg's folds in every pose (folds.usda) and the mannequin in the same poses."""
    from pxr import Usd

    from usdgarment._resources import resource_dir
    from usdgarment.usd.scene import read_scene

    body = read_scene(resource_dir("examples") / "pantleg" / "pantleg.usda").body
    stage = Usd.Stage.Open(str(pantleg_outdir / "folds.usda"))
    attr = stage.GetPrimAtPath("/Garment/Folds").GetAttribute("points")
    times = attr.GetTimeSamples()
    assert np.allclose(times, body.times)
    points = [np.asarray(attr.Get(t), np.float64) for t in times]
    return points, [np.asarray(V, np.float64) for V in body.posed_points], body.faces


def test_the_check_of_every_pose_is_the_full_check(pantleg_poses, pantleg_outdir):
    points, bodies, F = pantleg_poses
    F64 = np.ascontiguousarray(F, np.int64)
    # process's report rows are the check of the written poses
    rows = json.loads((pantleg_outdir / "report.json").read_text())["poses"]
    expect = [_full(P, V, F64) for P, V in zip(points, bodies, strict=True)]
    assert [r["penetrating_vertices"] for r in rows] == [c for c, _ in expect]
    assert [r["min_distance_cm"] for r in rows] == [round(m, 4) for _, m in expect]
    # two poses pushed 1.5 cm into the body along the normals, so that the count and
    # the negative minimum are exercised as well as the outside case
    for k in (1, 4):
        P, V = points[k], bodies[k]
        _, _, C = igl.point_mesh_squared_distance(P, V, F64)
        P = P + 1.5 * (C - P) / np.linalg.norm(C - P, axis=1, keepdims=True).clip(1e-9)
        full = _full(P, V, F64)
        assert full[0] > 0 and full[1] < -0.3  # the pushed pose is inside
        assert penetration(P, V, F) == full  # exactly the same numbers
