"""balance_notches / drill_holes: matching marks at equal arc lengths on both pieces."""

import numpy as np
import pytest
from test_patterns_fixtures import cone_garment, flat_garment

from usdgarment.patterns import balance_notches, drill_holes, make_pattern
from usdgarment.patterns.notches import NOTCH_SPACING_CM, is_back, seam_polyline
from usdgarment.sketch import GarmentMesh


def _arc_of(P, X):
    """Arc length along polyline P (k,2) of the point of P nearest to X (2,)."""
    A, D = P[:-1], np.diff(P, axis=0)
    t = np.clip(((X - A) * D).sum(1) / (D * D).sum(1), 0.0, 1.0)
    dist = np.linalg.norm(A + t[:, None] * D - X, axis=1)
    k = int(np.argmin(dist))
    L = np.concatenate([[0.0], np.cumsum(np.linalg.norm(D, axis=1))])
    assert dist[k] < 1e-9  # on the seam line
    return L[k] + t[k] * np.linalg.norm(D[k])


def _patterns(names=("left", "right"), stretch=1.0):
    g = flat_garment(nx=4, ny=26, h=2.0, dart=False)  # the seam is 52 cm long
    g = GarmentMesh(g.V, g.F, g.panel, names, g.seams)
    out = []
    for p in range(2):
        UV = g.split_panel(p).V[:, :2].copy()
        if p == 1:  # a flattening 0.4 % long along the seam, and turned
            UV[:, 1] *= stretch
            c, s = np.cos(0.3), np.sin(0.3)
            UV = UV @ np.array([[c, s], [-s, c]])
        out.append(make_pattern(g, p, UV))
    return out


@pytest.mark.parametrize("stretch", [1.0, 1.004])
def test_pairs_match_in_arc_length_on_both_pieces(stretch):
    a, b = _patterns(stretch=stretch)
    na, nb = balance_notches(a), balance_notches(b)
    assert [n.kind for n in na] == [n.kind for n in nb]
    assert [n.kind for n in na] == ["end", "balance", "balance", "balance", "end"]
    arcs = []
    for pat, notches in ((a, na), (b, nb)):
        seg = next(s for s in pat.segments if s.kind == "seam")
        P, L3 = seam_polyline(pat, seg.vertices)
        assert L3 == pytest.approx(52.0)
        arcs.append([_arc_of(P, n.point) for n in notches])
        # At most 15 cm apart, at both ends.
        gaps = np.diff(arcs[-1])
        assert gaps.max() <= NOTCH_SPACING_CM + 1e-9
        assert arcs[-1][0] == pytest.approx(0.0, abs=1e-9)
        assert arcs[-1][-1] == pytest.approx(np.linalg.norm(np.diff(P, axis=0), axis=1).sum())
        # The normal points out of the piece: the notch's far end is outside the outline.
        for n in notches:
            assert abs(np.linalg.norm(n.normal) - 1.0) < 1e-12
    # Balance notches of a pair: within 1 mm of each other in arc length.
    pa, pb = np.array(arcs[0][1:-1]), np.array(arcs[1][1:-1])
    assert np.abs(pa - pb).max() <= 0.1
    # The same 3D place (the seam's 3D points at those arc lengths are shared).
    np.testing.assert_allclose(pa, [13.0, 26.0, 39.0], atol=1e-9)


def test_notches_point_out_of_the_piece():
    a, _ = _patterns()
    for n in balance_notches(a):
        # Just outside along the normal: outside the outline (even-odd test).
        X = n.point + 0.01 * n.normal
        P = a.outline(0)
        Q = np.roll(P, -1, axis=0)
        up = (P[:, 1] > X[1]) != (Q[:, 1] > X[1])
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = P[:, 0] + (X[1] - P[:, 1]) * (Q[:, 0] - P[:, 0]) / (Q[:, 1] - P[:, 1])
        assert (up & (X[0] < xc)).sum() % 2 == 0


def test_back_pieces_get_double_balance_notches():
    assert is_back("back") and is_back("sleeve_left_back") and not is_back("backpack")
    a, b = _patterns(names=("sleeve_left_back", "back"))
    for pat in (a, b):
        kinds = [(n.kind, n.double) for n in balance_notches(pat)]
        assert kinds == [("end", False)] + [("balance", True)] * 3 + [("end", False)]
    a, b = _patterns(names=("front", "back"))  # front to back: single notches
    assert not any(n.double for n in balance_notches(b))


def test_dart_legs_notched_and_drill_hole_inside_the_point():
    flatten = pytest.importorskip("usdgarment.flatten")
    g = cone_garment()
    pm = g.split_panel(0)
    pat = make_pattern(g, 0, flatten.abf(pm.V, pm.F), grain=[0.0, 1.0, 0.0])
    darts = [n for n in balance_notches(pat) if n.kind == "dart"]
    legs = {s.leg: s.vertices for s in pat.segments if s.kind == "dart"}
    mouth = [pat.UV[legs[1][0]], pat.UV[legs[2][-1]]]
    assert len(darts) == 2
    for m in mouth:  # one notch at each leg's end on the seam line
        assert min(np.linalg.norm(n.point - m) for n in darts) < 1e-12
    holes = drill_holes(pat)
    assert [h[0] for h in holes] == ["dart_c"]
    apex = pat.UV[legs[1][-1]]
    hole = holes[0][1]
    assert np.linalg.norm(hole - apex) == pytest.approx(1.0)
    # On the dart's centre line: as far from both legs' mouths.
    assert np.linalg.norm(hole - mouth[0]) == pytest.approx(np.linalg.norm(hole - mouth[1]))


def test_bad_spacing():
    a, _ = _patterns()
    with pytest.raises(ValueError, match="spacing"):
        balance_notches(a, spacing=0.0)
