"""Spine, arms and legs from the skeleton's structure (usdgarment.body.skeleton), on the
bundled rig and on skeletons of other conventions built from it (tests/rig_variants.py)."""

import numpy as np
import pytest
from rig_variants import RIG, build, mixamo_name

from usdgarment.body import JOINT_MAP_KEYS, skeleton_structure
from usdgarment.body.skeleton import parse_joint_map
from usdgarment.usd.read_body import read_body

KINDS = ("mixamo53", "mixamo24", "mixamo65", "anon", "big", "noarms", "nolegs", "notoes")


@pytest.fixture(scope="module")
def bodies(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rigs")
    out = {"base": read_body(RIG)}
    for kind in KINDS:
        out[kind] = read_body(build(kind, folder / f"{kind}.usda"))
    return out


def _structure(body, joint_map=None):
    return skeleton_structure(
        body.joint_parents,
        body.bind_transforms[:, 3, :3],
        names=body.joint_names,
        joint_map=joint_map,
    )


def _short(body):
    return [n.rsplit("/", 1)[-1] for n in body.joint_names]


def _named(body, s):
    """The structure with joint names instead of indices."""
    n = _short(body)
    return {
        "spine": [n[j] for j in s.spine],
        **{k: {n[j] for j in v} for k, v in s.limbs.items()},
        **{f"shoulder_{k}": n[j] for k, j in s.shoulder.items()},
        **{f"elbow_{k}": n[j] for k, j in s.elbow.items()},
    }


def test_bundled_rig(bodies):
    got = _named(bodies["base"], _structure(bodies["base"]))
    assert got["spine"] == [
        "Root",
        "pelvis",
        "spine_01",
        "spine_02",
        "spine_03",
        "neck_01",
        "head",
    ]
    assert got["shoulder_arm_l"] == "upperarm_l" and got["elbow_arm_l"] == "lowerarm_l"
    assert got["shoulder_arm_r"] == "upperarm_r" and got["elbow_arm_r"] == "lowerarm_r"
    assert got["leg_l"] == {"thigh_l", "calf_l", "foot_l", "ball_l"}
    assert got["leg_r"] == {"thigh_r", "calf_r", "foot_r", "ball_r"}
    fingers = {
        f"{f}_0{i}_l" for f in ("thumb", "index", "middle", "ring", "pinky") for i in (1, 2, 3)
    }
    assert got["arm_l"] == {"upperarm_l", "lowerarm_l", "hand_l"} | fingers
    s = _structure(bodies["base"])
    n = _short(bodies["base"])
    assert s.category[n.index("clavicle_l")] == "torso"
    assert n[s.pelvis] == "pelvis"


@pytest.mark.parametrize("kind", ["mixamo53", "anon"])
def test_renaming_changes_nothing_but_names(bodies, kind):
    a, b = _structure(bodies["base"]), _structure(bodies[kind])
    assert a.spine == b.spine and a.pelvis == b.pelvis
    assert a.limbs == b.limbs and a.shoulder == b.shoulder and a.elbow == b.elbow
    assert a.category == b.category


@pytest.mark.parametrize("kind", ["mixamo24", "mixamo65", "big", "notoes"])
def test_fingers_toes_twist_and_end_joints(bodies, kind):
    """Dropped fingers or toes, twist joints and end joints: the same joints play the same
    roles."""
    body = bodies[kind]
    names = _short(body)
    assert {"mixamo24": 24, "mixamo65": 65, "big": 102, "notoes": 51}[kind] == len(names)
    got = _named(body, _structure(body))
    base = _named(bodies["base"], _structure(bodies["base"]))
    rename = {"big": lambda n: n}.get(kind, mixamo_name)
    for side in "lr":
        assert got[f"shoulder_arm_{side}"] == rename(base[f"shoulder_arm_{side}"])
        assert got[f"elbow_arm_{side}"] == rename(base[f"elbow_arm_{side}"])
        for limb in (f"arm_{side}", f"leg_{side}"):
            kept = {rename(n) for n in base[limb]} & set(names)
            assert kept <= got[limb]
            # every extra joint of the limb is one inserted into it (twist, end)
            assert all(_inserted(n) for n in got[limb] - kept), limb
    assert [n for n in got["spine"] if not _inserted(n)] == [rename(n) for n in base["spine"]]


def _inserted(name):
    return "twist" in name.lower() or name.lower().endswith("_end")


def test_missing_limbs(bodies):
    assert _structure(bodies["noarms"]).missing(["arm_l", "arm_r", "leg_l"]) == ["arm_l", "arm_r"]
    s = _structure(bodies["nolegs"])
    assert s.missing(["leg_l", "leg_r", "arm_l"]) == ["leg_l", "leg_r"] and s.pelvis == -1


def _stick(mirror=1.0):
    """A 20-joint stick figure in a T pose (cm): root, 5 spine, 2 x (clavicle, 3 arm, 2
    finger), 2 x 3 leg; ``mirror`` -1 swaps its left and right by position only."""
    joints = [
        ("root", -1, (0, 100, 0)),
        ("s1", 0, (0, 110, 0)),
        ("s2", 1, (0, 125, 0)),
        ("s3", 2, (0, 140, 0)),
        ("neck", 3, (0, 150, 0)),
        ("head", 4, (0, 165, 0)),
    ]
    for side, sx in (("a", 1.0), ("b", -1.0)):
        base = len(joints)
        joints += [
            (f"c{side}", 3, (sx * 3, 142, 0)),
            (f"u{side}", base, (sx * 17, 142, 0)),
            (f"e{side}", base + 1, (sx * 45, 142, 0)),
            (f"w{side}", base + 2, (sx * 70, 142, 0)),
            (f"f{side}", base + 3, (sx * 78, 142, 0)),
        ]
    for side, sx in (("a", 1.0), ("b", -1.0)):
        base = len(joints)
        joints += [
            (f"t{side}", 0, (sx * 9, 95, 0)),
            (f"k{side}", base, (sx * 9, 50, 0)),
            (f"a{side}", base + 1, (sx * 9, 8, 0)),
            (f"o{side}", base + 2, (sx * 9, 2, 12)),
        ]
    names = [j[0] for j in joints]
    parents = np.array([j[1] for j in joints])
    pos = np.array([j[2] for j in joints], float) * np.array([mirror, 1.0, 1.0])
    return names, parents, pos


def test_left_and_right_come_from_the_rest_position():
    names, parents, pos = _stick()
    s = skeleton_structure(parents, pos)
    assert {names[j] for j in s.limbs["arm_l"]} == {"ua", "ea", "wa", "fa"}
    assert {names[j] for j in s.limbs["leg_r"]} == {"tb", "kb", "ab", "ob"}
    m = skeleton_structure(*_stick(-1.0)[1:])
    assert m.limbs["arm_l"] == s.limbs["arm_r"] and m.limbs["leg_l"] == s.limbs["leg_r"]
    assert names[s.shoulder["arm_l"]] == "ua" and names[s.elbow["arm_l"]] == "ea"


def test_joint_map_overrides_the_search():
    names, parents, pos = _stick()
    # call the elbow the shoulder: the arm then starts there
    s = skeleton_structure(
        parents, pos, names=names, joint_map={"upperarm_l": "ea", "head": "neck"}
    )
    assert {names[j] for j in s.limbs["arm_l"]} == {"ea", "wa", "fa"}
    assert [names[j] for j in s.spine] == ["root", "s1", "s2", "s3", "neck"]
    assert {names[j] for j in s.limbs["arm_r"]} == {"ub", "eb", "wb", "fb"}
    with pytest.raises(ValueError, match="no joint named 'nope'"):
        skeleton_structure(parents, pos, names=names, joint_map={"thigh_l": "nope"})


def test_parse_joint_map():
    text = '{"upperarm_l": "mixamorig:LeftArm", "thigh_r": "R_thigh"}'
    assert parse_joint_map(text) == {"upperarm_l": "mixamorig:LeftArm", "thigh_r": "R_thigh"}
    for bad, msg in (("{", "not JSON"), ('["a"]', "JSON object"), ('{"arm": "x"}', "unknown")):
        with pytest.raises(ValueError, match=msg):
            parse_joint_map(bad)
    assert set(JOINT_MAP_KEYS) == {"head", "upperarm_l", "upperarm_r", "thigh_l", "thigh_r"}


def test_bad_skeleton_arrays():
    with pytest.raises(ValueError, match="before their children"):
        skeleton_structure([1, -1], np.zeros((2, 3)))
    with pytest.raises(ValueError, match="positions"):
        skeleton_structure([-1, 0], np.zeros((3, 3)))


def test_joint_map_attribute_on_the_sketch(tmp_path):
    from pxr import Sdf, Usd

    from usdgarment.errors import InputError
    from usdgarment.usd import read_sketches

    stage = Usd.Stage.Open(str(RIG.parent.parent / "examples" / "pantleg" / "pantleg.usda"))
    layer = stage.Flatten()
    path = tmp_path / "mapped.usda"
    layer.Export(str(path))
    stage = Usd.Stage.Open(str(path))
    (sketch_prim,) = [p for p in stage.Traverse() if p.GetTypeName() == "GarmentSketch"]
    attr = sketch_prim.CreateAttribute("garment:jointMap", Sdf.ValueTypeNames.String)
    attr.Set('{"thigh_l": "thigh_l"}')
    stage.Save()
    (sketch,) = read_sketches(path)
    assert sketch.extra["joint_map"] == {"thigh_l": "thigh_l"}
    attr.Set('{"knee": "calf_l"}')
    stage.Save()
    with pytest.raises(InputError, match="garment:jointMap: unknown joint map keys"):
        read_sketches(path)
