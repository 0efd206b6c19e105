"""Tests for usdgarment.body.skinning (Sec. 6.2)."""

import numpy as np
import pytest
import trimesh

from usdgarment.body import linear_blend_skin, transfer_weights


def _rigid(angle, axis, t):
    """Row-vector 4x4 rigid transform: rotation about axis by angle, then translation."""
    R = trimesh.transformations.rotation_matrix(angle, axis)[:3, :3]
    M = np.eye(4)
    M[:3, :3] = R.T  # row vectors: p' = p @ R^T
    M[3, :3] = t
    return M


def _capsule_body():
    """A capsule 40 cm tall along Y with smooth weights over 3 joints by height."""
    m = trimesh.creation.capsule(height=30.0, radius=5.0, count=[12, 12])
    V = np.asarray(m.vertices)[:, [0, 2, 1]]  # axis Z -> Y
    F = np.asarray(m.faces, dtype=np.int64)
    y = (V[:, 1] - V[:, 1].min()) / np.ptp(V[:, 1])
    centres = np.array([0.0, 0.5, 1.0])
    raw = np.exp(-(((y[:, None] - centres[None]) / 0.3) ** 2))
    raw /= raw.sum(axis=1, keepdims=True)
    idx = np.tile(np.arange(3), (V.shape[0], 1))
    # Pad to 4 influences with an unused slot, as a rig with k = 4 would.
    idx = np.concatenate([idx, np.zeros((V.shape[0], 1), dtype=np.int64)], axis=1)
    w = np.concatenate([raw, np.zeros((V.shape[0], 1))], axis=1)
    return V, F, idx, w


def _dense(idx, w, n_joints):
    out = np.zeros((idx.shape[0], n_joints))
    np.add.at(out, (np.repeat(np.arange(idx.shape[0]), idx.shape[1]), idx.reshape(-1)), w.ravel())
    return out


def test_identical_rigid_transforms_equal_the_rigid_map():
    rng = np.random.default_rng(0)
    P = rng.normal(size=(50, 3)) * 10
    idx = rng.integers(0, 5, (50, 4))
    w = rng.random((50, 4))
    w /= w.sum(axis=1, keepdims=True)
    M = _rigid(0.7, [1.0, 2.0, 0.5], [3.0, -2.0, 5.0])
    out = linear_blend_skin(P, idx, w, np.tile(M, (5, 1, 1)))
    np.testing.assert_allclose(out, P @ M[:3, :3] + M[3, :3], atol=1e-12)


def test_hand_computed_translation_blend():
    P = np.array([[1.0, 2.0, 3.0]])
    T0 = np.eye(4)
    T1 = np.eye(4)
    T1[3, :3] = [4.0, 0.0, -8.0]
    out = linear_blend_skin(P, [[0, 1]], [[0.25, 0.75]], np.stack([T0, T1]))
    np.testing.assert_allclose(out, [[4.0, 2.0, -3.0]])


def test_batch_of_poses_matches_each_pose():
    V, _, idx, w = _capsule_body()
    poses = np.stack(
        [
            np.stack([_rigid(0.1 * (t + j), [0, 0, 1], [t, j, 0]) for j in range(3)])
            for t in range(4)
        ]
    )
    batch = linear_blend_skin(V, idx, w, poses)
    assert batch.shape == (4, V.shape[0], 3)
    for t in range(4):
        np.testing.assert_allclose(batch[t], linear_blend_skin(V, idx, w, poses[t]))


def test_lbs_bad_input():
    P = np.zeros((2, 3))
    M = np.tile(np.eye(4), (2, 1, 1))
    with pytest.raises(ValueError, match="joint_weights"):
        linear_blend_skin(P, [[0], [1]], [[1.0, 0.0], [1.0, 0.0]], M)
    with pytest.raises(ValueError, match="joint_indices"):
        linear_blend_skin(P, [[0], [2]], [[1.0], [1.0]], M)
    with pytest.raises(ValueError, match="transforms"):
        linear_blend_skin(P, [[0], [1]], [[1.0], [1.0]], np.eye(4))


def test_body_vertex_weights_transfer_to_itself():
    V, F, idx, w = _capsule_body()
    ti, tw = transfer_weights(V, V, F, idx, w, k=4)
    np.testing.assert_allclose(_dense(ti, tw, 3), _dense(idx, w, 3), atol=1e-12)
    np.testing.assert_allclose(tw.sum(axis=1), 1.0)
    assert (np.diff(tw, axis=1) <= 1e-15).all()  # sorted by decreasing weight


def test_offset_point_takes_barycentric_blend_of_its_face():
    V, F, idx, w = _capsule_body()
    f = 100
    a, b, c = V[F[f]]
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n)
    bary = np.array([0.2, 0.3, 0.5])
    P = (bary @ V[F[f]] + 0.5 * n)[None]  # half a cm off the face, along its normal
    ti, tw = transfer_weights(P, V, F, idx, w, k=3)
    expected = bary @ _dense(idx[F[f]], w[F[f]], 3)
    np.testing.assert_allclose(_dense(ti, tw, 3)[0], expected / expected.sum(), atol=1e-9)


def test_transfer_keeps_k_largest_and_renormalises():
    V, F, idx, w = _capsule_body()
    P = np.random.default_rng(1).normal(size=(200, 3)) * np.array([6.0, 15.0, 6.0])
    P[:, 1] += V[:, 1].mean()
    ti, tw = transfer_weights(P, V, F, idx, w, k=2)
    assert ti.shape == tw.shape == (200, 2)
    np.testing.assert_allclose(tw.sum(axis=1), 1.0)
    full_i, full_w = transfer_weights(P, V, F, idx, w, k=3)
    dense = _dense(full_i, full_w, 3)
    top2 = np.sort(dense, axis=1)[:, ::-1][:, :2]
    np.testing.assert_allclose(tw, top2 / top2.sum(axis=1, keepdims=True), atol=1e-12)


def test_transfer_uses_the_exact_closest_triangle():
    V, F, idx, w = _capsule_body()
    P = np.random.default_rng(2).uniform(-12.0, 12.0, (300, 3))
    P[:, 1] += V[:, 1].mean()
    mesh = trimesh.Trimesh(V, F, process=False)
    _, _, tri = trimesh.proximity.closest_point(mesh, P)
    Q = trimesh.triangles.points_to_barycentric(
        V[F[tri]], trimesh.triangles.closest_point(V[F[tri]], P)
    )
    expected = np.einsum("pc,pcj->pj", Q, _dense(idx, w, 3)[F[tri]])
    ti, tw = transfer_weights(P, V, F, idx, w, k=4)
    np.testing.assert_allclose(
        _dense(ti, tw, 3), expected / expected.sum(1, keepdims=True), atol=1e-6
    )


def test_transfer_bad_input():
    V, F, idx, w = _capsule_body()
    with pytest.raises(ValueError, match="joint_weights"):
        transfer_weights(V[:3], V, F, idx, w[:-1])
    with pytest.raises(ValueError, match="k"):
        transfer_weights(V[:3], V, F, idx, w, k=0)
    with pytest.raises(ValueError, match="P"):
        transfer_weights(V[:3, :2], V, F, idx, w)
