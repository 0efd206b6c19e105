"""Mannequins made to measure (usdgarment.body.mannequin) and the bundled size run."""

import numpy as np
import pytest

from usdgarment._resources import resource_dir
from usdgarment.body import measure_body
from usdgarment.body.mannequin import bone_frames, fit_mannequin, load_shape_space
from usdgarment.body.measurements import arm_vertices
from usdgarment.usd.read_body import read_body
from usdgarment.usd.write_body import make_mannequin_stage

RIGS = resource_dir("rigs")
SIZES = {
    "women_s": (168, 86, 68, 94),
    "women_m": (168, 92, 74, 100),
    "women_l": (168, 98, 80, 106),
    "women_xl": (168, 104, 86, 112),
    "men_s": (180, 92, 80, 94),
    "men_m": (180, 100, 88, 100),
    "men_l": (180, 108, 96, 106),
    "men_xl": (180, 116, 104, 112),
}


@pytest.fixture(scope="module")
def base():
    return read_body(RIGS / "makehuman.usda")


def test_shape_space_reproduces_the_bundled_rig(base):
    space = load_shape_space()
    np.testing.assert_array_equal(space.base.astype(np.float32), base.points.astype(np.float32))
    W = bone_frames(space.joint_heads, space.joint_tails, space.joint_rolls)
    np.testing.assert_allclose(W, base.bind_transforms, atol=1e-4)
    assert (RIGS / "makehuman_shapes.npz").stat().st_size < 3e6


@pytest.mark.parametrize(
    ("sex", "height", "chest", "waist", "hips"),
    [("male", 180, 104, 88, 102), ("female", 160, 82, 64, 90), ("female", 175, 100, 84, 110)],
)
def test_fit_meets_the_request(base, sex, height, chest, waist, hips):
    made = fit_mannequin(
        height=height,
        chest=chest,
        waist=waist,
        hips=hips,
        sex=sex,
        faces=base.faces,
        arms=arm_vertices(base),
    )
    m = made.measurements
    assert abs(m.height - height) < 0.5
    for got, want in ((m.chest, chest), (m.waist, waist), (m.hips, hips)):
        assert abs(got - want) < 1.0
    # ISO landmarks in anatomical order
    assert m.crotch_y < m.hips_y < m.waist_y < m.chest_y < m.height


def test_unreachable_or_bad_requests(base):
    kw = {"faces": base.faces, "arms": arm_vertices(base)}
    with pytest.raises(ValueError, match="cannot reach a chest girth of 200"):
        fit_mannequin(height=170, chest=200, waist=80, hips=100, **kw)
    with pytest.raises(ValueError, match="sex"):
        fit_mannequin(height=170, chest=90, waist=80, hips=100, sex="other", **kw)
    with pytest.raises(ValueError, match="height"):
        fit_mannequin(height=-1, chest=90, waist=80, hips=100, **kw)


def test_written_mannequin_keeps_poses_and_measures_the_same(tmp_path, base):
    path = tmp_path / "body.usda"
    made = make_mannequin_stage(path, height=180, chest=104, waist=88, hips=102, sex="male")
    body = read_body(path)
    assert body.pose_names == base.pose_names and body.joint_names == base.joint_names
    m = measure_body(body)
    assert abs(m.chest - 104) < 1 and abs(m.waist - 88) < 1 and abs(m.hips - 102) < 1
    assert m.as_dict() == made.measurements.as_dict()
    # the feet stay on the ground in every pose (within 2.5 cm, as the bundled rig)
    lowest = body.posed_points[:, :, 1].min(axis=1)
    assert np.all(np.abs(lowest - base.posed_points[:, :, 1].min(axis=1)) < 2.5)
    # deterministic: the same request writes the same bytes
    again = tmp_path / "again.usda"
    make_mannequin_stage(again, height=180, chest=104, waist=88, hips=102, sex="male")
    assert again.read_bytes() == path.read_bytes()


@pytest.mark.parametrize("name", list(SIZES))
def test_size_run(name):
    body = read_body(RIGS / "sizes" / f"{name}.usdc")
    m = measure_body(body)
    height, chest, waist, hips = SIZES[name]
    assert abs(m.height - height) < 0.5
    assert abs(m.chest - chest) < 1 and abs(m.waist - waist) < 1 and abs(m.hips - hips) < 1
    assert len(body.times) == 10
