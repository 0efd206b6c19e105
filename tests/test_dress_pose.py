"""Dressing (Sec. 6.2) on the capsule test body with a two-panel tube around the torso."""

import numpy as np
import pytest

from usdgarment.body.distance_field import DistanceField
from usdgarment.dress import Dressing, penetration
from usdgarment.dress._tube import tube_garment
from usdgarment.dress.skin_weights import inv3_rows

# The torso capsule's cross-section is an ellipse of 15 x 10 cm: a tube of radius 13 cm
# cuts through its sides (the collision steps have work to do), one of 17 cm is clear.
# Both stay above the pelvis capsule, whose overlap with the torso the rest field cannot
# sign (the capsule body is a union of closed meshes).
R, R_LOOSE, Y0, Y1 = 13.0, 17.0, 106.0, 126.0


@pytest.fixture(scope="module")
def rest_field(test_body):
    return DistanceField.from_mesh(test_body.points, test_body.faces, voxel=1.0)


@pytest.fixture(scope="module")
def tube():
    return tube_garment(R, Y0, Y1)


@pytest.fixture(scope="module")
def dressing(test_body, rest_field, tube):
    g, pats = tube
    return Dressing(g, pats, test_body, rest_field, "cotton", clearance=0.2, posed_pass=False)


@pytest.fixture(scope="module")
def posed(dressing):
    return [dressing.pose(k) for k in range(dressing.n_poses)]


@pytest.fixture(scope="module")
def loose(test_body, rest_field):
    g, pats = tube_garment(R_LOOSE, Y0, Y1)
    d = Dressing(
        g, pats, test_body, rest_field, "cotton", clearance=0.2, posed_pass=False, subdiv=4
    )
    return d, [d.pose(k) for k in range(d.n_poses)]


def test_mesh_layout(dressing):
    assert dressing.faces.min() >= 0 and dressing.faces.max() < dressing.n_vertices
    assert dressing.pattern_uv.shape == (dressing.n_vertices, 2)
    assert dressing.panel_of_face.shape == (len(dressing.faces),)
    assert set(np.unique(dressing.panel_of_face)) == {0, 1}


def test_no_vertex_inside_posed_body(test_body, dressing, posed):
    """Independent check on the posed body mesh: nothing more than 3 mm inside."""
    for k, V in enumerate(posed):
        count, dmin = penetration(V, test_body.posed_points[k], test_body.faces)
        assert count == 0, (test_body.pose_names[k], count, dmin)
        assert dmin > -0.3


def test_tube_was_inside_before(test_body, dressing):
    """The rest control mesh (before collisions) penetrates, so the test above means something."""
    C = np.concatenate([c.reshape(-1, 3) for c in dressing.rest_controls])
    count, dmin = penetration(C, test_body.points, test_body.faces)
    assert count > 0 and dmin < -0.3


def _row_lengths(dressing, V):
    out = []
    for i, m in enumerate(dressing.meshes):
        NR, NC = m.grid_shape
        G = V[dressing.vertex_offsets[i] : dressing.vertex_offsets[i + 1]].reshape(NR, NC, -1)
        rows = G[:: m.subdiv * 2]  # the control rows at patch borders
        out.append(np.linalg.norm(np.diff(rows, axis=1), axis=2).sum(axis=1))
    return np.concatenate(out)


def test_thread_lengths_kept_when_not_stretched(loose):
    """Rows of the control mesh of a tube clear of the body keep their rest length
    (measured on the developable surface) within 2 % in every pose of the test body
    (rest, elbows, knees: the torso does not move; torso twist)."""
    dressing, posed = loose
    # The fabric length of each thread: the pattern is isometric to the developable panel.
    rest = _row_lengths(dressing, dressing.pattern_uv)
    for k in range(len(posed)):
        L = _row_lengths(dressing, posed[k])
        ratio = L / rest
        assert 0.98 < ratio.min() and ratio.max() < 1.02, (k, ratio.min(), ratio.max())
        # The control mesh's own rows (posed control points vs the developable surface).
        C = dressing.control_points(k)
        o = dressing.control_offsets
        for i, R in enumerate(dressing.rest_controls):
            P = C[o[i] : o[i + 1]].reshape(R.shape)
            r = np.linalg.norm(np.diff(P, axis=1), axis=2).sum(1) / np.linalg.norm(
                np.diff(R, axis=1), axis=2
            ).sum(1)
            assert 0.98 < r.min() and r.max() < 1.02, (k, i, r.min(), r.max())


def test_tight_tube_pushed_out_stretches_only_as_needed(dressing, posed):
    """The tight tube is pushed out around the 15 cm wide torso: its rows grow, but not
    beyond the perimeter of the body's cross-section plus the clearance (no blow-up)."""
    L = _row_lengths(dressing, posed[0])
    perimeter = np.pi * (3 * (15.2 + 10.2) - np.sqrt((3 * 15.2 + 10.2) * (15.2 + 3 * 10.2)))
    assert L.sum() / (len(L) / 2) < 1.1 * perimeter


def test_twist_turns_the_garment(test_body, posed, dressing):
    """torso_twist (pose 3) turns the top of the tube about the axis more than its bottom."""
    k = list(test_body.pose_names).index("torso_twist")
    V0, V1 = posed[0], posed[k]
    y = V0[:, 1]
    ang = np.arctan2(V1[:, 0], V1[:, 2]) - np.arctan2(V0[:, 0], V0[:, 2])
    ang = (ang + np.pi) % (2 * np.pi) - np.pi
    top, bottom = np.median(ang[y > Y1 - 3]), np.median(ang[y < Y0 + 3])
    assert abs(top - bottom) > np.radians(3)


def test_deterministic(test_body, rest_field, tube, posed):
    g, pats = tube
    d2 = Dressing(g, pats, test_body, rest_field, "cotton", clearance=0.2, posed_pass=False)
    np.testing.assert_array_equal(d2.pose(3), posed[3])


def test_seams_closed(dressing, posed):
    """The two side seams are welded: border columns of front and back coincide."""
    m0, m1 = dressing.meshes
    NR, NC0 = m0.grid_shape
    NC1 = m1.grid_shape[1]
    o = dressing.vertex_offsets
    for V in posed:
        A = V[o[0] : o[1]].reshape(NR, NC0, 3)
        B = V[o[1] : o[2]].reshape(NR, NC1, 3)
        gap = min(
            np.abs(A[:, -1] - B[:, 0]).max() + np.abs(A[:, 0] - B[:, -1]).max(),
            np.abs(A[:, -1] - B[:, -1]).max() + np.abs(A[:, 0] - B[:, 0]).max(),
        )
        assert gap < 1e-9


def test_gravity_and_sleeve_options(test_body, rest_field, tube):
    g, pats = tube
    with pytest.raises(ValueError, match="gravity"):
        Dressing(g, pats, test_body, rest_field, gravity=2.0)
    with pytest.raises(ValueError, match="k must be"):
        Dressing(g, pats, test_body, rest_field).pose(99)
    with pytest.raises(ValueError, match="exact_pass"):
        Dressing(g, pats, test_body, rest_field, exact_pass=True)


def test_st_uses_the_packing(dressing):
    from usdgarment.patterns.pack import pack

    pk = pack(list(dressing.patterns))
    st = dressing.st(pk)
    assert st.shape == (dressing.n_vertices, 2)
    assert st.min() >= -1e-9 and st.max() <= 1 + 1e-9
    # The same affine map as the patterns' own st.
    i = 1
    s = slice(dressing.vertex_offsets[i], dressing.vertex_offsets[i + 1])
    np.testing.assert_allclose(st[s], pk.scale * dressing.pattern_uv[s] + pk.offsets[i])


def test_gravity_makes_curtain_folds_keeping_thread_length(test_body, rest_field):
    """gravity pulls the loose tube towards the body across its axis: the control rings
    shrink (the paper's compression perpendicular to the axis), the buckling mesh throws
    axis-aligned folds, and the horizontal threads keep their length within 2 %."""
    g, pats = tube_garment(R_LOOSE, Y0, Y1)
    d0 = Dressing(g, pats, test_body, rest_field, gravity=0.0, posed_pass=False)
    d1 = Dressing(g, pats, test_body, rest_field, gravity=0.5, posed_pass=False)

    def ring(d):
        C = d.control_points(0)
        return np.hypot(C[:, 0], C[:, 2]).mean()

    assert ring(d1) < ring(d0) - 1.0
    rest = _row_lengths(d1, d1.pattern_uv)
    ratio = _row_lengths(d1, d1.pose(0)) / rest
    assert 0.98 < ratio.min() and ratio.max() < 1.02, (ratio.min(), ratio.max())


def test_pose_from_a_worker_thread(dressing, posed):
    """pose() hands work to the shared pool; called from one of its workers it runs that
    work itself (it would otherwise wait on itself) and gives the same points."""
    from usdgarment._threads import pool

    V = pool().submit(dressing.pose, 1).result(timeout=120)
    np.testing.assert_array_equal(V, posed[1])


def test_inv3_rows_inverts_every_matrix():
    """Step 4's inverse skinning transforms: (9, n) rows of 3x3 matrices in, their inverses
    as rows out, against numpy's LAPACK inverse (skinning-like matrices: rotations with
    some blend shrink and shear)."""
    rng = np.random.default_rng(4)
    Q, _ = np.linalg.qr(rng.normal(size=(500, 3, 3)))
    L = Q * rng.uniform(0.6, 1.2, size=(500, 1, 3)) + 0.1 * rng.normal(size=(500, 3, 3))
    inv = inv3_rows(np.ascontiguousarray(L.reshape(-1, 9).T)).T.reshape(-1, 3, 3)
    np.testing.assert_allclose(inv, np.linalg.inv(L), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(L @ inv, np.broadcast_to(np.eye(3), L.shape), atol=1e-9)


def _rotation(axis, degrees):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    t = np.radians(degrees)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(t) * K + (1 - np.cos(t)) * K @ K


def _nudged_body(body, k, joint, axis, degrees_list):
    """The body with poses: pose k, then pose k with ``joint`` (and its subtree) turned
    by each of ``degrees_list`` about ``axis`` through its posed place."""
    import dataclasses

    j = body.joint(joint)
    sub = [i for i in range(len(body.joint_names)) if _descends(body.joint_parents, i, j)]
    S0 = body.skinning_transforms[k]
    c = body.bind_transforms[j][3, :3] @ S0[j][:3, :3] + S0[j][3, :3]
    poses = [S0]
    for deg in degrees_list:
        T = np.eye(4)
        R = _rotation(axis, deg).T  # row vectors: p' = p R^T
        T[:3, :3] = R
        T[3, :3] = c - c @ R
        S = S0.copy()
        S[sub] = S0[sub] @ T
        poses.append(S)
    S = np.stack(poses)
    return dataclasses.replace(
        body,
        skinning_transforms=S,
        posed_points=np.repeat(body.posed_points[k : k + 1], len(S), axis=0),
        times=np.arange(len(S), dtype=float),
        pose_names=tuple(f"n{i}" for i in range(len(S))),
    )


def _descends(parents, i, j):
    while i >= 0:
        if i == j:
            return True
        i = int(parents[i])
    return False


@pytest.mark.parametrize("pose", ["rest", "torso_twist"])
def test_folds_are_lipschitz_in_the_pose(test_body, rest_field, tube, pose):
    """A joint (the spine) nudged by 0.1 degree moves every fold vertex a little, about as
    much as the body moves (steps 1-4 and the buckling mesh are a Lipschitz function of
    the pose: no push-out, mode or gain that switches), and about twice as much when
    nudged by 0.2 degree (no jump hidden below the step). At rest the gain of the
    buckling mesh's step 6 once jumped 0.45 cm for a nudge of 0.1 degree."""
    g, pats = tube
    k = list(test_body.pose_names).index(pose)
    body = _nudged_body(test_body, k, "spine_01", [0.0, 1.0, 0.0], [0.1, 0.2])
    d = Dressing(g, pats, body, rest_field, "cotton", clearance=0.2, posed_pass=False)
    V0, V1, V2 = (d.pose(i) for i in range(3))
    # The body's own step at the tube's top (126 cm), 0.1 degree about the spine joint.
    j = test_body.joint("spine_01")
    lever = Y1 - test_body.bind_transforms[j][3, 1]
    body_step = np.radians(0.1) * np.hypot(lever, R)
    step1 = np.linalg.norm(V1 - V0, axis=1).max()
    step2 = np.linalg.norm(V2 - V0, axis=1).max()
    assert 0.0 < step1 < 2.0 * body_step, (step1, body_step)
    assert 1.5 * step1 < step2 < 2.5 * step1, (step1, step2)


def test_frames_do_not_depend_on_other_frames(dressing, posed):
    """A frame is a function of its own pose: posed in reverse order, after a pickle round
    trip (as a farm worker gets the Dressing), it is the same bit for bit."""
    import pickle

    d2 = pickle.loads(pickle.dumps(dressing))
    for k in reversed(range(dressing.n_poses)):
        np.testing.assert_array_equal(d2.pose(k), posed[k])


def test_rest_fold_vertices_lie_on_their_pattern_places(loose):
    """At rest, clear of the body, every fold vertex is the lift of its own pattern
    coordinates onto the developable panel (the spline through the control points alone
    strays from it where the grid is coarse), so each panel has its pattern's area. (Border
    vertices follow the seam they are welded or attached to.)"""
    from usdgarment.dress import shot_metrics as sm
    from usdgarment.dress.to_3d import lift_control_grid

    d, _ = loose
    for i, pt in enumerate(d.patterns):
        NR, NC = d.meshes[i].grid_shape
        inner = (d.vertex_offsets[i] + np.arange(NR * NC).reshape(NR, NC))[1:-1, 1:-1].ravel()
        lifted = lift_control_grid(pt, d.pattern_uv[inner])
        np.testing.assert_allclose(d.rest_points[inner], lifted, atol=1e-6)
    ratios = sm.area_ratios(d.rest_points, d.faces, d.pattern_uv, d.panel_of_face)
    assert np.all(np.abs(ratios - 1.0) < 0.01), ratios


def test_release_outside_zero_to_one_is_refused():
    with pytest.raises(ValueError, match=r"release must be in \[0, 1\]"):
        Dressing.check_options(release=1.5)
    with pytest.raises(ValueError, match="release must be a number"):
        Dressing.check_options(release="yes")
    Dressing.check_options(release=0.95)
