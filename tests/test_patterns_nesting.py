"""nest: skyline placement of the pieces' boxes on a strip, no overlap, deterministic."""

import numpy as np
import pytest

from usdgarment.patterns import nest


def _overlap(C, S, gap):
    k = len(S)
    for i in range(k):
        for j in range(i):
            if (
                C[i, 0] < C[j, 0] + S[j, 0] + gap - 1e-9
                and C[j, 0] < C[i, 0] + S[i, 0] + gap - 1e-9
                and C[i, 1] < C[j, 1] + S[j, 1] + gap - 1e-9
                and C[j, 1] < C[i, 1] + S[i, 1] + gap - 1e-9
            ):
                return True
    return False


@pytest.mark.parametrize("seed", range(6))
def test_random_boxes_fit_without_overlap(seed):
    rng = np.random.default_rng(seed)
    S = rng.uniform(20.0, 300.0, (int(rng.integers(1, 25)), 2))
    m = nest(S, 700.0, gap=5.0)
    C = m.corners
    assert not _overlap(C, S, 5.0)
    assert C.min() >= 5.0 - 1e-9 and (C[:, 0] + S[:, 0]).max() <= 695.0 + 1e-9
    assert m.length == pytest.approx((C[:, 1] + S[:, 1]).max() + 5.0)
    # Not wasteful: no longer than the boxes stacked one per row, and at least their area.
    assert m.length <= S[:, 1].sum() + 5.0 * (len(S) + 1)
    assert m.length * 690.0 >= (S[:, 0] * S[:, 1]).sum()
    again = nest(S, 700.0, gap=5.0)
    np.testing.assert_array_equal(again.corners, C)


def test_hand_case_two_side_by_side():
    m = nest([[100.0, 50.0], [100.0, 40.0], [200.0, 10.0]], 220.0, gap=5.0)
    np.testing.assert_allclose(m.corners, [[5.0, 5.0], [110.0, 5.0], [5.0, 60.0]])
    assert m.length == pytest.approx(75.0)


def test_too_wide_or_bad_sizes():
    with pytest.raises(ValueError, match="does not fit"):
        nest([[500.0, 10.0]], 400.0)
    with pytest.raises(ValueError, match="positive"):
        nest([[0.0, 10.0]], 400.0)
    with pytest.raises(ValueError, match="empty"):
        nest(np.zeros((0, 2)), 400.0)


def test_outlines_interlock_where_boxes_cannot():
    import shapely

    from usdgarment.patterns.nesting import nest_outlines

    upper = np.array([[0.0, 0.0], [200.0, 0.0], [0.0, 200.0]])  # y down: the upper-left half
    lower = np.array([[200.0, 0.0], [200.0, 200.0], [0.0, 200.0]])
    sizes = [[200.0, 200.0], [200.0, 200.0]]
    boxes = nest(sizes, 215.0, gap=5.0)
    m = nest_outlines([[upper], [lower]], sizes, 215.0, gap=5.0)
    assert boxes.length == pytest.approx(415.0)
    assert m.length < 0.7 * boxes.length
    a, b = (shapely.Polygon(P + m.corners[i]) for i, P in enumerate((upper, lower)))
    assert a.distance(b) >= 2.5
    for P, c in ((upper, m.corners[0]), (lower, m.corners[1])):
        Q = P + c
        assert Q.min() >= 5.0 - 1e-9 and Q[:, 0].max() <= 210.0 + 1e-9
    again = nest_outlines([[upper], [lower]], sizes, 215.0, gap=5.0)
    np.testing.assert_array_equal(again.corners, m.corners)
    # Wider than the strip: no placement.
    assert nest_outlines([[upper * 2]], [[400.0, 400.0]], 215.0) is None
