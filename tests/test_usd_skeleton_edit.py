"""Skeleton edits (usdgarment.usd.skeleton_edit): renaming and inserting joints keep what
the skinned mesh does in every pose; dropping joints hands their weights to an ancestor."""

import numpy as np
import pytest
from rig_variants import RIG

from usdgarment.usd.read_body import read_body
from usdgarment.usd.skeleton_edit import (
    drop_joints,
    insert_joints,
    read_skel,
    rename_joints,
    write_skel,
)


@pytest.fixture(scope="module")
def base():
    return read_body(RIG)


def test_rename_and_insert_keep_the_posed_mesh(tmp_path, base):
    data = read_skel(RIG)
    points = base.points
    rename_joints(data, {"upperarm_l": "L_arm"})
    insert_joints(data, twists=[("L_arm", "lowerarm_l", 2)], ends=["head"], points=points)
    body = read_body(write_skel(data, tmp_path / "edited.usda"))
    names = [n.rsplit("/", 1)[-1] for n in body.joint_names]
    assert len(names) == 56
    assert names[names.index("L_arm") + 1] == "L_arm_twist1"
    assert body.joint_names[names.index("lowerarm_l")].endswith(
        "L_arm/L_arm_twist1/L_arm_twist2/lowerarm_l"
    )
    np.testing.assert_allclose(body.posed_points, base.posed_points, atol=1e-3)
    # the twist joints took the weights of the lower part of the upper arm
    w = np.zeros(len(names))
    np.add.at(w, body.joint_indices.ravel(), body.joint_weights.ravel())
    assert w[names.index("L_arm_twist2")] > 0 and w[names.index("head_end")] == 0


def test_drop_hands_weights_to_the_kept_ancestor(tmp_path, base):
    data = read_skel(RIG)
    drop_joints(data, lambda n: n.startswith("hand_"))
    body = read_body(write_skel(data, tmp_path / "nohands.usda"))
    names = [n.rsplit("/", 1)[-1] for n in body.joint_names]
    assert len(names) == 53 - 2 * 16 and not any(n.startswith(("hand", "index")) for n in names)
    np.testing.assert_allclose(body.joint_weights.sum(axis=1), 1.0, atol=1e-6)
    # a fingertip vertex now follows the forearm, exactly as the forearm's own vertices
    old = [n.rsplit("/", 1)[-1] for n in base.joint_names]
    tip = int(np.argmax(base.points[:, 0]))  # the left fingertips stick out farthest
    assert old[base.joint_indices[tip, 0]].endswith("_l")
    assert names[body.joint_indices[tip, 0]] == "lowerarm_l"
