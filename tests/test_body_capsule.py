"""The procedural capsule test body: size, watertight parts, weights, skeleton."""

import numpy as np
import pytest
import trimesh

from usdgarment.body.capsule import CAPSULE_POSES, capsule_body


def test_size_and_orientation(capsule_arrays):
    b = capsule_arrays
    assert len(b.faces) < 2000
    assert b.points.shape[1] == 3 and b.faces.dtype == np.int64
    height = np.ptp(b.points[:, 1])
    assert 165.0 < height < 175.0
    assert b.points[:, 1].min() > -1.0  # standing on y = 0
    # facing +Z: the feet point forward, the left hand is at +X
    feet = b.points[b.capsule == b.capsule.max()]
    assert feet[:, 2].max() > 10.0 and feet[:, 2].min() > -10.0
    hand_l = b.points[:, 0].argmax()
    assert b.joint_names[b.joint_indices[hand_l, np.argmax(b.joint_weights[hand_l])]].endswith(
        "_l"
    )


def test_every_capsule_is_closed_and_outward(capsule_arrays):
    b = capsule_arrays
    for c in np.unique(b.capsule):
        faces = b.faces[np.all(b.capsule[b.faces] == c, axis=1)]
        m = trimesh.Trimesh(b.points, faces, process=False)
        m.remove_unreferenced_vertices()
        assert m.is_watertight
        assert m.volume > 0  # outward normals
    assert np.all(b.capsule[b.faces] == b.capsule[b.faces[:, :1]])


def test_weights_normalised_and_smooth(capsule_arrays):
    b = capsule_arrays
    assert b.joint_indices.shape == b.joint_weights.shape == (len(b.points), 4)
    np.testing.assert_allclose(b.joint_weights.sum(axis=1), 1.0, atol=1e-12)
    assert b.joint_weights.min() >= 0.0
    assert b.joint_indices.min() >= 0 and b.joint_indices.max() < len(b.joint_names)
    # smooth: some points blend two joints (not rigid per capsule)
    assert np.sum((b.joint_weights > 0.1).sum(axis=1) >= 2) > 50


def test_skeleton(capsule_arrays):
    b = capsule_arrays
    short = [n.rsplit("/", 1)[-1] for n in b.joint_names]
    for name in ("pelvis", "spine_01", "head", "upperarm_l", "lowerarm_r", "thigh_l", "calf_r"):
        assert name in short
    assert b.joint_parents[0] == -1 and np.all(b.joint_parents[1:] < np.arange(1, len(short)))
    for j, p in enumerate(b.joint_parents):
        if p >= 0:
            assert b.joint_names[j] == b.joint_names[p] + "/" + short[j]
    assert b.bind_transforms.shape == (len(short), 4, 4)
    assert {p[0] for p in CAPSULE_POSES} >= {"rest", "elbows_bent", "knees_bent"}


def test_deterministic_and_arguments():
    a, b = capsule_body(), capsule_body()
    assert np.array_equal(a.points, b.points) and np.array_equal(a.faces, b.faces)
    with pytest.raises(ValueError, match="n_around"):
        capsule_body(n_around=2)
