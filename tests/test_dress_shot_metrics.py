"""usdgarment.dress.shot_metrics on hand-made cases."""

import numpy as np
import pytest

from usdgarment.dress import shot_metrics as sm

SQUARE_UV = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]])
SQUARE_F = np.array([[0, 1, 2], [0, 2, 3]])


def _lift(uv, sx=1.0, sy=1.0):
    return np.column_stack([uv[:, 0] * sx, uv[:, 1] * sy, np.zeros(len(uv))])


def test_area_and_edge_ratios_of_a_stretched_square():
    V = _lift(SQUARE_UV, 1.5, 1.0)
    pid = np.array([0, 0])
    np.testing.assert_allclose(sm.area_ratios(V, SQUARE_F, SQUARE_UV, pid), [1.5])
    E = sm.edge_ratios(V, SQUARE_F, SQUARE_UV)
    assert E.shape == (2, 3)
    # edge 0 of face 0 is (0,1), along x: stretched 1.5; edge 1 of face 1 is (2,3), also x
    np.testing.assert_allclose(E[0, 0], 1.5)
    np.testing.assert_allclose(E[1, 1], 1.5)
    # the vertical edge (3,0) keeps its length
    np.testing.assert_allclose(E[1, 2], 1.0)


def test_area_ratio_per_panel_and_rigid_invariance():
    uv = np.vstack([SQUARE_UV, SQUARE_UV + 5.0])
    F = np.vstack([SQUARE_F, SQUARE_F + 4])
    pid = np.array([3, 3, 7, 7])
    rng = np.random.default_rng(0)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    V = _lift(uv) @ Q.T + [1.0, -2.0, 3.0]
    np.testing.assert_allclose(sm.area_ratios(V, F, uv, pid), [1.0, 1.0])
    np.testing.assert_allclose(sm.edge_ratios(V, F, uv), 1.0)
    V2 = V.copy()
    V2[4:] = V[4] + 0.5 * (V[4:] - V[4])  # the second panel shrunk to half its size
    np.testing.assert_allclose(sm.area_ratios(V2, F, uv, pid), [1.0, 0.25])


def test_frame_steps_follow_the_body():
    rng = np.random.default_rng(1)
    B = np.cumsum(rng.normal(size=(5, 7, 3)), axis=0)
    # cloth that moves with its body points, plus a constant offset: no step beyond them
    np.testing.assert_allclose(sm.frame_steps(B + 2.0, B), 0.0, atol=1e-12)
    V = B.copy()
    V[3, 2] += [0.0, 3.0, 4.0]  # one vertex pops out for one frame
    S = sm.frame_steps(V, B)
    assert S.shape == (4, 7)
    np.testing.assert_allclose(S[2, 2], 5.0)
    np.testing.assert_allclose(S[3, 2], 5.0)
    assert np.count_nonzero(S > 1e-9) == 2
    summ = sm.step_summary(S)
    assert summ["max_cm"] == pytest.approx(5.0)
    assert summ["worst_pair"] in (2, 3)


def test_body_anchors_on_a_triangle_move_with_it():
    BV = np.array([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [0.0, 4.0, 0.0]])
    BF = np.array([[0, 1, 2]])
    P = np.array([[1.0, 1.0, 2.0], [10.0, 0.0, 0.0]])
    tri, bary = sm.body_anchors(P, BV, BF)
    np.testing.assert_array_equal(tri, [0, 0])
    np.testing.assert_allclose(bary[0], [0.5, 0.25, 0.25])
    np.testing.assert_allclose(bary[1], [0.0, 1.0, 0.0], atol=1e-12)
    posed = np.stack([BV, BV * 2.0 + 1.0])
    A = sm.anchor_points(posed, BF, tri, bary)
    np.testing.assert_allclose(A[1, 0], [3.0, 3.0, 1.0])
    np.testing.assert_allclose(A[0], sm.anchor_points(BV, BF, tri, bary))


def test_bad_input_names_the_argument():
    with pytest.raises(ValueError, match="folds"):
        sm.frame_steps(np.zeros((1, 3, 3)), np.zeros((1, 3, 3)))
    with pytest.raises(ValueError, match="UV"):
        sm.area_ratios(np.zeros((4, 3)), SQUARE_F, np.zeros((3, 2)), [0, 0])
    with pytest.raises(ValueError, match="F"):
        sm.edge_ratios(np.zeros((4, 3)), SQUARE_F + 2, SQUARE_UV)


def test_body_anchors_groups_restrict_the_triangles():
    # two parallel triangles, z = 0 and z = 10; the point at z = 4 is nearer the first
    BV = np.array([[0.0, 0, 0], [4, 0, 0], [0, 4, 0], [0, 0, 10], [4, 0, 10], [0, 4, 10]])
    BF = np.array([[0, 1, 2], [3, 4, 5]])
    P = np.array([[1.0, 1.0, 4.0], [1.0, 1.0, 4.0]])
    tri, bary = sm.body_anchors(P, BV, BF, groups=[(np.array([1]), np.array([1]))])
    np.testing.assert_array_equal(tri, [0, 1])
    np.testing.assert_allclose(sm.anchor_points(BV, BF, tri, bary)[:, 2], [0.0, 10.0])
    with pytest.raises(ValueError, match="groups"):
        sm.body_anchors(P, BV, BF, groups=[(np.array([0]), np.array([5]))])
