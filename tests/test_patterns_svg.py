"""write_svg: 1:1 scale in mm, scale bar of 100 mm, seam labels, offset cut line."""

import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from test_patterns_fixtures import cone_garment, flat_garment, rect_garment

from usdgarment.patterns import make_pattern, write_svg

NS = {"s": "http://www.w3.org/2000/svg"}


def _points(el):
    return np.array([[float(v) for v in p.split(",")] for p in el.get("points").split()])


def _write(tmp_path, pat, **kw):
    path = tmp_path / f"{pat.name}.svg"
    write_svg(pat, path, **kw)
    return path, ET.parse(path).getroot()


def test_document_is_in_mm_and_scale_bar_is_100mm(tmp_path):
    g = rect_garment(30.0, 20.0)
    pat = make_pattern(g, 0, g.split_panel(0).V[:, :2], grain=[0.0, 1.0, 0.0])
    _, root = _write(tmp_path, pat)
    w, h = root.get("width"), root.get("height")
    assert w.endswith("mm") and h.endswith("mm")
    vb = [float(v) for v in root.get("viewBox").split()]
    assert vb[:2] == [0.0, 0.0] and vb[2:] == [float(w[:-2]), float(h[:-2])]
    bar = root.find(".//s:line[@id='scale-bar']", NS)
    length = np.hypot(
        float(bar.get("x2")) - float(bar.get("x1")), float(bar.get("y2")) - float(bar.get("y1"))
    )
    assert length == pytest.approx(100.0, abs=1e-9)
    # The seam line is the pattern at 1:1: 300 x 200 mm; the cut line 10 mm outside it.
    seam = _points(root.find("s:g[@id='seam']/s:polygon", NS))
    cut = _points(root.find("s:g[@id='cut']/s:polygon", NS))
    np.testing.assert_allclose(np.ptp(seam, axis=0), [300.0, 200.0], atol=1e-9)
    np.testing.assert_allclose(np.ptp(cut, axis=0), [320.0, 220.0], atol=1e-9)
    np.testing.assert_allclose(cut.min(0), seam.min(0) - 10.0, atol=1e-9)


def test_seam_labels_name_the_joined_panel(tmp_path):
    g = flat_garment()
    texts = {}
    for p in range(2):
        pat = make_pattern(g, p, g.split_panel(p).V[:, :2], grain=[0.0, 1.0, 0.0])
        _, root = _write(tmp_path, pat)
        texts[pat.name] = [t.text for t in root.iter("{http://www.w3.org/2000/svg}text")]
        # A notch 10 mm long (the seam allowance) at both ends of the 12 cm seam (shorter
        # than 15 cm: no balance notch between), and one on each leg of the dart.
        notches = [_points(n) for n in root.findall("s:g[@id='notch']/s:polyline", NS)]
        assert len(notches) == (2 if pat.name == "left" else 4)
        assert [np.linalg.norm(n[1] - n[0]) for n in notches] == pytest.approx(
            [10.0] * len(notches)
        )
    assert "seam side: sew to right (12.0 cm)" in texts["left"]
    assert "seam side: sew to left (12.0 cm)" in texts["right"]
    assert "dart dart_r" in texts["right"] and "GRAIN" in texts["right"]
    assert "left" in texts["left"] and "right" in texts["right"]


def test_dart_wedge_cut_line_is_simple_and_encloses_the_piece(tmp_path):
    flatten = pytest.importorskip("usdgarment.flatten")
    g = cone_garment()
    pm = g.split_panel(0)
    pat = make_pattern(g, 0, flatten.abf(pm.V, pm.F), grain=[0.0, 1.0, 0.0])
    path, root = _write(tmp_path, pat, seam_allowance_cm=1.5)
    cut = _points(root.find("s:g[@id='cut']/s:polygon", NS))
    darts = root.findall("s:g[@id='dart']/s:polyline", NS)
    assert len(darts) == 2
    # No two non-adjacent edges of the cut line cross.
    from usdgarment.patterns._drawing import _first_crossing

    assert _first_crossing(cut) is None
    # Every dart point lies inside the cut line (even-odd ray test).
    for P in (_points(d) for d in darts):
        x, y = P[:, :1], P[:, 1:]
        a, b = cut, np.roll(cut, -1, axis=0)
        up = (a[:, 1] > y) != (b[:, 1] > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
        assert ((up & (x < xc)).sum(1) % 2 == 1).all()
    # Deterministic text with fixed formatting.
    first = path.read_bytes()
    write_svg(pat, path, seam_allowance_cm=1.5)
    assert path.read_bytes() == first
    assert not re.search(rb"\d\.\d{4,}", first)


def test_bad_seam_allowance(tmp_path):
    g = rect_garment(10.0, 10.0)
    pat = make_pattern(g, 0, g.split_panel(0).V[:, :2])
    with pytest.raises(ValueError, match="seam_allowance_cm"):
        write_svg(pat, tmp_path / "x.svg", seam_allowance_cm=-1.0)


def _dist_to_polygon(X, P):
    A, D = P, np.roll(P, -1, axis=0) - P
    t = np.clip(((X[:, None] - A) * D).sum(-1) / (D * D).sum(-1), 0.0, 1.0)
    return np.linalg.norm(X[:, None] - (A + t[..., None] * D), axis=-1).min(axis=1)


def _inside(X, P):
    a, b = P, np.roll(P, -1, axis=0)
    x, y = X[:, :1], X[:, 1:]
    up = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return (up & (x < xc)).sum(axis=1) % 2 == 1


def test_seam_allowance_offset_on_random_star_polygons():
    """The cut line is simple, holds the piece, and keeps the allowance everywhere (corners
    mitred or squared, never cut inside the allowance) even around notches narrower than 2 d,
    with one allowance or one per edge."""
    from usdgarment.patterns._drawing import _area, _first_crossing, offset_polygon

    rng = np.random.default_rng(7)
    for _ in range(40):
        k = int(rng.integers(5, 40))
        th = np.sort(rng.uniform(0.0, 2 * np.pi, k))
        r = rng.uniform(3.0, 10.0, k)
        P = np.stack([r * np.cos(th), r * np.sin(th)], axis=1)
        d = float(rng.uniform(0.2, 2.0))
        for dd in (d, rng.uniform(0.2, 2.0, k)):
            Q = offset_polygon(P, dd)
            assert _first_crossing(Q) is None and _area(Q) > _area(P)
            assert _dist_to_polygon(Q, P).min() >= np.min(dd) - 1e-9
            assert _inside(P * (1 - 1e-6), Q).all()
    # A square: the exact mitred square, 2 d larger.
    sq = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]])
    np.testing.assert_allclose(np.ptp(offset_polygon(sq, 1.0), axis=0), [6.0, 6.0])
    # A hem of 3 cm on the bottom edge, 1 cm elsewhere: square corners, 4 points.
    Q = offset_polygon(sq, [3.0, 1.0, 1.0, 1.0])
    assert len(Q) == 4
    np.testing.assert_allclose(Q.min(0), [-1.0, -3.0])
    np.testing.assert_allclose(Q.max(0), [5.0, 5.0])
    # A sharp spike is squared off at twice the allowance from its tip, not rounded.
    spike = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 1.0]])
    Q = offset_polygon(spike, 1.0)
    # (a mitre would reach 1 / sin(2.9 deg) = 20 cm past the tip)
    assert 10.0 + 1.0 < Q[:, 0].max() <= 10.0 + 2.5
