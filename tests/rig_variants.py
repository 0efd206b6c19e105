"""Skeletons of other conventions built from the bundled rig (for the body-part tests).

Each builder writes a body asset (``.usda``, same mesh, same poses) whose skeleton follows
another convention: Mixamo's names (53 joints, or 24 without fingers and with one twist
joint, or 65 with twist and end joints), anonymous names, or 100+ joints.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from usdgarment._resources import resource_dir
from usdgarment.usd.skeleton_edit import (
    drop_joints,
    insert_joints,
    read_skel,
    rename_joints,
    write_skel,
)

RIG = resource_dir("rigs") / "makehuman.usda"

_SIDE = {"l": "Left", "r": "Right"}
_FINGER = {
    "thumb": "Thumb",
    "index": "Index",
    "middle": "Middle",
    "ring": "Ring",
    "pinky": "Pinky",
}
_MIXAMO = {
    "Root": "Root",
    "pelvis": "Hips",
    "spine_01": "Spine",
    "spine_02": "Spine1",
    "spine_03": "Spine2",
    "neck_01": "Neck",
    "head": "Head",
    "clavicle": "Shoulder",
    "upperarm": "Arm",
    "lowerarm": "ForeArm",
    "hand": "Hand",
    "thigh": "UpLeg",
    "calf": "Leg",
    "foot": "Foot",
    "ball": "ToeBase",
}


def mixamo_name(name: str) -> str:
    """``upperarm_l`` -> ``mixamorig_LeftArm``, ``index_02_r`` -> ``mixamorig_RightHandIndex2``."""
    m = re.fullmatch(r"([a-z]+)(?:_0(\d))?_([lr])", name)
    if m is None:
        return "mixamorig_" + _MIXAMO[name]
    base, num, side = m.groups()
    if base in _FINGER:
        return f"mixamorig_{_SIDE[side]}Hand{_FINGER[base]}{num}"
    return f"mixamorig_{_SIDE[side]}{_MIXAMO[base]}"


def _mixamo_extra(name: str) -> str:
    """Mixamo's names for twist joints (``...ArmTwist``) and end joints (``..._End``)."""
    for suffix, tag in (("_twist1", "Twist"), ("_end", "_End")):
        if name.endswith(suffix):
            return mixamo_name(name[: -len(suffix)]) + tag
    return mixamo_name(name)


def _points():
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(str(RIG))
    return np.asarray(UsdGeom.Mesh(stage.GetPrimAtPath("/Mannequin/Body")).GetPointsAttr().Get())


def _is_finger(name: str) -> bool:
    return any(f in name for f in _FINGER) or "Hand" in name and name[-1].isdigit()


def build(kind: str, path: Path) -> Path:
    """Write skeleton variant ``kind`` of the bundled rig to ``path``; return ``path``.

    kinds: ``mixamo53`` (renamed), ``mixamo24`` (no fingers, a twist joint in the left
    upper arm: 24 joints), ``mixamo65`` (twist joints on arms and legs, end
    joints on fingers, head and toes), ``anon`` (every joint ``j000``...), ``big`` (100+:
    four twist joints per limb bone, one per spine bone, end joints), ``noarms`` (no
    clavicles or arms), ``nolegs`` (no legs), ``notoes`` (Mixamo names, no toe joints).
    """
    data = read_skel(RIG)
    pts = _points()
    limb_bones = [
        (f"{a}_{s}", f"{b}_{s}")
        for s in "lr"
        for a, b in (
            ("upperarm", "lowerarm"),
            ("lowerarm", "hand"),
            ("thigh", "calf"),
            ("calf", "foot"),
        )
    ]
    if kind == "mixamo53":
        rename_joints(data, mixamo_name)
    elif kind == "mixamo24":
        drop_joints(data, lambda n: any(f in n for f in _FINGER))
        insert_joints(data, twists=[("upperarm_l", "lowerarm_l", 1)], points=pts)
        rename_joints(
            data, lambda n: mixamo_name(n) if "twist" not in n else "mixamorig_LeftArmTwist"
        )
    elif kind == "mixamo65":
        insert_joints(data, twists=[(a, b, 1) for a, b in limb_bones], points=pts)
        ends = ["head", "ball_l", "ball_r", "middle_03_l"]
        insert_joints(data, ends=ends)
        rename_joints(data, _mixamo_extra)
    elif kind == "anon":
        rename_joints(data, {n: f"j{i:03d}" for i, n in enumerate(data.names)})
    elif kind == "big":
        spine = [
            ("pelvis", "spine_01"),
            ("spine_01", "spine_02"),
            ("spine_02", "spine_03"),
            ("neck_01", "head"),
        ]
        insert_joints(
            data,
            twists=[(a, b, 4) for a, b in limb_bones] + [(a, b, 1) for a, b in spine],
            points=pts,
        )
        ends = ["head", "ball_l", "ball_r"] + [f"{f}_03_{s}" for f in _FINGER for s in "lr"]
        insert_joints(data, ends=ends)
    elif kind == "notoes":
        drop_joints(data, lambda n: n.startswith("ball_"))
        rename_joints(data, _mixamo_extra)
    elif kind == "noarms":
        drop_joints(data, lambda n: n.startswith("clavicle"))
    elif kind == "nolegs":
        drop_joints(data, lambda n: n.startswith("thigh"))
    else:
        raise ValueError(kind)
    return write_skel(data, path)


def sketch_on(example: str, rig: Path, path: Path) -> Path:
    """A copy of ``examples/<example>/<example>.usda`` whose mannequin references ``rig``."""
    src = resource_dir("examples") / example / f"{example}.usda"
    text = src.read_text().replace("@../../rigs/makehuman.usda@", f"@{rig.resolve()}@")
    path.write_text(text)
    return path
