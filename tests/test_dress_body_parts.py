"""Body parts of the bundled shirt and pant leg on skeletons of other conventions: the
same parts, axes and skin triangles whatever the joints are called or how many there are."""

import numpy as np
import pytest
from rig_variants import RIG, build

from usdgarment._resources import resource_dir
from usdgarment.body import cached_distance_field
from usdgarment.dress import body_parts
from usdgarment.errors import InputError
from usdgarment.sketch import sketch_garment
from usdgarment.usd import read_sketches
from usdgarment.usd.read_body import read_body


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rigs")
    base = read_body(RIG)
    field = cached_distance_field(base.points, base.faces, 1.0, cache_dir=None)  # shipped
    garments = {}
    for name in ("shirt", "pantleg"):
        (sketch,) = read_sketches(resource_dir("examples") / name / f"{name}.usda")
        garments[name] = sketch_garment(sketch, field, base.points)
    bodies = {k: read_body(build(k, folder / f"{k}.usda")) for k in ("mixamo53", "big", "noarms")}
    bodies["base"] = base
    return garments, bodies


def test_shirt_parts_on_the_bundled_rig(setup):
    garments, bodies = setup
    parts = body_parts(garments["shirt"], bodies["base"])
    assert [p.name for p in parts] == ["torso", "arm_l", "arm_r"]
    g = garments["shirt"]
    for p in parts[1:]:
        side = "left" if p.name == "arm_l" else "right"
        assert all(g.panel_names[i].startswith(f"sleeve_{side}") for i in p.panels)
        # the sleeve's axis runs from the cuff up to the shoulder: outwards to inwards
        assert np.sign(p.axis[0]) == (-1 if side == "left" else 1) and p.axis[1] > 0.3
    (leg,) = body_parts(garments["pantleg"], bodies["base"])
    assert leg.name == "leg_l" and leg.axis[1] > 0.95


@pytest.mark.parametrize("garment", ["shirt", "pantleg"])
def test_renamed_joints_change_nothing(setup, garment):
    garments, bodies = setup
    a = body_parts(garments[garment], bodies["base"])
    b = body_parts(garments[garment], bodies["mixamo53"])
    assert [(p.name, p.panels, p.joints) for p in a] == [(p.name, p.panels, p.joints) for p in b]
    for p, q in zip(a, b, strict=True):
        np.testing.assert_array_equal(p.axis, q.axis)
        np.testing.assert_array_equal(p.skin_faces, q.skin_faces)


def test_twist_and_end_joints_keep_the_parts(setup):
    garments, bodies = setup
    a = body_parts(garments["shirt"], bodies["base"])
    b = body_parts(garments["shirt"], bodies["big"])
    assert [(p.name, p.panels) for p in a] == [(p.name, p.panels) for p in b]
    for p, q in zip(a, b, strict=True):
        assert float(p.axis @ q.axis) > np.cos(np.radians(3.0)), p.name
        same = len(np.intersect1d(p.skin_faces, q.skin_faces))
        assert same >= 0.98 * max(len(p.skin_faces), len(q.skin_faces)), p.name


def test_a_skeleton_without_arms_is_bad_input_for_a_shirt(setup):
    garments, bodies = setup
    with pytest.raises(InputError, match="no left arm .*sleeve_left.*right arm") as info:
        body_parts(garments["shirt"], bodies["noarms"])
    assert info.value.prim == bodies["noarms"].skeleton_prim
    # the pant leg needs no arm
    assert [p.name for p in body_parts(garments["pantleg"], bodies["noarms"])] == ["leg_l"]


def test_a_joint_map_overrides_the_structure(setup):
    garments, bodies = setup
    body = bodies["mixamo53"]
    # naming the forearms as the upper arms: the arms then start at the elbows
    jm = {"upperarm_l": "mixamorig_LeftForeArm", "upperarm_r": "mixamorig_RightForeArm"}
    parts = {p.name: p for p in body_parts(garments["shirt"], body, joint_map=jm)}
    with pytest.raises(InputError, match="no joint named 'LeftArm'"):
        body_parts(garments["shirt"], body, joint_map={"upperarm_l": "LeftArm"})
    base = {p.name: p for p in body_parts(garments["shirt"], body)}
    # the upper arms now count as torso: the torso may follow all of them
    assert set(base["torso"].skin_faces) < set(parts["torso"].skin_faces)
