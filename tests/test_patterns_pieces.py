"""make_pieces: mirror pairs, cut on fold, border kinds and allowances, labels."""

import dataclasses
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from test_patterns_fixtures import flat_garment, rect_garment, tube_garment

from usdgarment.patterns import edge_kinds, make_pattern, make_pieces, mirror_partner, write_svg
from usdgarment.patterns.pieces import fold_half
from usdgarment.sketch import GarmentMesh

NS = {"s": "http://www.w3.org/2000/svg"}


def _flat(g, p, **kw):
    return make_pattern(g, p, g.split_panel(p).V[:, :2], **kw)


def _svg_polygons(path):
    root = ET.parse(path).getroot()
    out = {}
    for style in ("cut", "seam"):
        pts = root.find(f"s:g[@id='{style}']/s:polygon", NS).get("points").split()
        out[style] = np.array([[float(v) for v in p.split(",")] for p in pts])
    return out, [t.text for t in root.iter("{http://www.w3.org/2000/svg}text")]


def test_mirror_partners_become_one_piece_cut_twice():
    g = flat_garment(dart=False)  # "left" is "right" mirrored through x = 0
    pats = [_flat(g, p, grain=[0.0, 1.0, 0.0]) for p in range(2)]
    assert mirror_partner(pats[0], pats[1]) and mirror_partner(pats[1], pats[0])
    pieces = make_pieces(pats, garment="g", size="M", fabric="denim")
    assert len(pieces) == 1
    (pc,) = pieces
    assert (pc.name, pc.quantity, pc.mirror, pc.panels) == ("left", 2, True, ("left", "right"))
    assert pc.cut_text == "cut 2 (mirror)"
    # --pieces all: one piece per panel, cut once each.
    both = make_pieces(pats, pieces="all")
    assert [(p.name, p.quantity, p.mirror) for p in both] == [
        ("left", 1, False),
        ("right", 1, False),
    ]
    # A dart on one side only: two pieces.
    g2 = flat_garment(dart=True)
    pats2 = [_flat(g2, p, grain=[0.0, 1.0, 0.0]) for p in range(2)]
    assert len(make_pieces(pats2)) == 2
    # One side moved 3 cm off the plane: no longer mirror images.
    moved = GarmentMesh(
        g.V + np.where(g.V[:, :1] > 0, [0.0, 0.0, 3.0], 0.0), g.F, g.panel, g.panel_names, g.seams
    )
    pats3 = [_flat(moved, p, grain=[0.0, 1.0, 0.0]) for p in range(2)]
    assert not mirror_partner(pats3[0], pats3[1])
    with pytest.raises(ValueError, match="pieces"):
        make_pieces(pats, pieces="some")


def _centred_rect(w=30.0, h=40.0):
    g = rect_garment(w, h, n=6, name="front")
    return GarmentMesh(g.V - [w / 2, 0.0, 0.0], g.F, g.panel, g.panel_names, g.seams)


def test_symmetric_panel_is_cut_on_the_fold():
    g = _centred_rect()
    pat = _flat(g, 0, grain=[0.0, 1.0, 0.0])
    half, line = fold_half(pat)
    assert half.area == pytest.approx(pat.area / 2)
    # The fold line: the vertical line of symmetry, 40 cm long, straight, on the border.
    assert np.linalg.norm(line[1] - line[0]) == pytest.approx(40.0)
    assert abs(line[1, 0] - line[0, 0]) < 1e-9
    folds = [s for s in half.segments if s.kind == "fold"]
    assert len(folds) == 1
    np.testing.assert_allclose(half.UV[folds[0].vertices][:, 0], line[0, 0], atol=1e-9)
    # Every 3D point of the half is on the x >= 0 side.
    assert half.V[:, 0].min() >= -1e-9
    (pc,) = make_pieces([pat], pieces="fold")
    assert pc.on_fold and pc.cut_text == "cut 1 on fold" and pc.allowances["fold"] == 0.0
    assert pc.pattern.area == pytest.approx(half.area)
    # By default the panel stays whole, marked with the line it may be folded on.
    (marked,) = make_pieces([pat])
    assert marked.pattern is pat and not marked.on_fold
    assert marked.cut_text == "cut 1 (or on fold)"
    np.testing.assert_allclose(marked.fold, line)
    (whole,) = make_pieces([pat], pieces="all")
    assert not whole.on_fold and whole.fold is None
    # Off-centre: no fold.
    off = GarmentMesh(g.V + [2.0, 0.0, 0.0], g.F, g.panel, g.panel_names, g.seams)
    assert fold_half(_flat(off, 0, grain=[0.0, 1.0, 0.0])) is None


def test_fold_piece_drawing_has_no_allowance_on_the_fold(tmp_path):
    (pc,) = make_pieces([_flat(_centred_rect(), 0, grain=[0.0, 1.0, 0.0])], pieces="fold")
    write_svg(pc, tmp_path / "f.svg")
    poly, texts = _svg_polygons(tmp_path / "f.svg")
    cut, seam = poly["cut"], poly["seam"]
    # 15 cm wide half: 10 mm allowance on the open side and at top (free border) and
    # bottom (hem, 30 mm), none on the fold.
    assert np.ptp(seam[:, 0]) == pytest.approx(150.0)
    assert np.ptp(cut[:, 0]) == pytest.approx(160.0)
    assert "CUT ON FOLD" in texts and "cut 1 on fold" in texts


def _tube(name="leg", sleeve=False):
    g = tube_garment(rings=4, sectors=12, radius=6.0, height=20.0)
    V, F = g.V, g.F
    if sleeve:  # along +x from x = 10 to 30: the far ring is the cuff
        V = np.stack([V[:, 1] + 10.0, V[:, 0] + 140.0, V[:, 2]], 1)
        F = F[:, ::-1]
    else:
        V = V + [0.0, 60.0, 0.0]
    return GarmentMesh(V, F, g.panel, (name,), g.seams)


def test_border_kinds_from_where_they_lie():
    leg = _tube()
    pat = make_pattern(leg, 0, _unrolled(leg), grain=[0.0, 1.0, 0.0])
    kinds = dict(zip([s.kind for s in pat.segments], edge_kinds(pat), strict=False))
    got = sorted(edge_kinds(pat))
    assert got == ["hem", "seam", "seam", "waist"], kinds
    low = [s for s, k in zip(pat.segments, edge_kinds(pat), strict=True) if k == "hem"][0]
    assert pat.V[low.vertices, 1].max() == pytest.approx(60.0)  # the bottom ring
    sleeve = _tube("sleeve_left_front", sleeve=True)
    sp = make_pattern(sleeve, 0, _unrolled(sleeve))
    cuff = [s for s, k in zip(sp.segments, edge_kinds(sp), strict=True) if k == "cuff"]
    assert len(cuff) == 1 and sp.V[cuff[0].vertices, 0].min() == pytest.approx(30.0)
    assert "hem" not in edge_kinds(sp)


def _unrolled(g):
    """Exact flattening of the tube cut at its seam (the cylinder unrolled)."""
    pm = g.split_panel(0)
    V = pm.V
    axis = 0 if np.ptp(V[:, 0]) > np.ptp(V[:, 1]) + 1.0 else 1
    other = [k for k in range(3) if k != axis]
    c = V[:, other].mean(axis=0)
    ang = np.arctan2(V[:, other[1]] - c[1], V[:, other[0]] - c[0])
    # The seam is at angle 0 (sin 0, cos 0 in the fixture): unwrap from there.
    seam = np.isin(pm.vertices, np.unique(g.seams[0].edges))
    ang = np.mod(ang - ang[seam][0], 2 * np.pi)
    # The two copies of the seam vertices: one at 0, one at 2 pi.
    cnt = np.bincount(pm.vertices, minlength=pm.vertices.max() + 1)
    dup = cnt[pm.vertices] > 1
    first = np.zeros(len(V), bool)
    seen = set()
    for i in np.flatnonzero(dup):
        if pm.vertices[i] not in seen:
            seen.add(pm.vertices[i])
            first[i] = True
    ang[dup & first] = 0.0
    ang[dup & ~first] = 2 * np.pi
    UV = np.stack([6.0 * ang, V[:, axis]], 1)
    return UV


def test_hem_allowance_and_labels(tmp_path):
    leg = _tube()
    pat = make_pattern(leg, 0, _unrolled(leg), grain=[0.0, 1.0, 0.0])
    # (whole: the fixture's tube is its own mirror image and would be cut on the fold)
    (pc,) = make_pieces(
        [pat],
        pieces="all",
        allowances={"hem": 4.0},
        garment="trousers",
        size="M38",
        fabric="denim",
    )
    write_svg(pc, tmp_path / "leg.svg")
    poly, texts = _svg_polygons(tmp_path / "leg.svg")
    cut, seam = poly["cut"], poly["seam"]
    # Page y runs down: the hem (bottom) has 40 mm, the waist (top) 10 mm, corners square.
    assert seam[:, 1].max() + 40.0 == pytest.approx(cut[:, 1].max(), abs=0.5)
    assert seam[:, 1].min() - 10.0 == pytest.approx(cut[:, 1].min(), abs=0.5)
    for want in ("garment: trousers", "size: M38", "fabric: denim", "cut 1"):
        assert want in texts
    assert "hem (4.0 cm allowance)" in texts and "waist (1.0 cm allowance)" in texts
    with pytest.raises(ValueError, match="hem"):
        make_pieces([pat], allowances={"hem": -1.0})
    with pytest.raises(ValueError, match="border kind"):
        make_pieces([pat], allowances={"sleeve": 1.0})


def test_pair_sewn_along_a_straight_seam_is_one_piece_on_the_fold(tmp_path):
    g = flat_garment(dart=False)  # "left" and "right" mirrored, sewn along x = 0
    pats = [_flat(g, p, grain=[0.0, 1.0, 0.0]) for p in range(2)]
    (pc,) = make_pieces(pats, pieces="fold")
    assert pc.on_fold and pc.quantity == 1 and not pc.mirror
    assert pc.panels == ("left", "right") and pc.cut_text == "cut 1 on fold"
    assert "fold" in pc.kinds and "seam" not in pc.kinds
    assert np.linalg.norm(pc.fold[1] - pc.fold[0]) == pytest.approx(12.0)
    write_svg(pc, tmp_path / "pair.svg")
    poly, texts = _svg_polygons(tmp_path / "pair.svg")
    # No allowance along the fold (the right side of "left"), 1 cm elsewhere.
    assert np.ptp(poly["cut"][:, 0]) == pytest.approx(np.ptp(poly["seam"][:, 0]) + 10.0)
    assert "CUT ON FOLD" in texts
    # A bent seam does not fold.
    bent = [_flat(g, p, grain=[0.0, 1.0, 0.0]) for p in range(2)]
    UV = bent[0].UV.copy()
    seam = next(s for s in bent[0].segments if s.kind == "seam")
    UV[seam.vertices[len(seam.vertices) // 2], 0] += 1.0
    bent[0] = dataclasses.replace(bent[0], UV=UV)
    (pc2,) = make_pieces(bent, pieces="fold")
    assert not pc2.on_fold and pc2.cut_text == "cut 2 (mirror)"
