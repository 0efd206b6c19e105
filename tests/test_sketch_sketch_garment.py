"""sketch_garment on the procedural capsule body (Sec. 3): panels, topology, offset, seams."""

import numpy as np
import pytest

from usdgarment.body import DistanceField
from usdgarment.body.capsule import capsule_body
from usdgarment.errors import InputError
from usdgarment.sketch import Sketch, Stroke, disk_report, sketch_garment

OFFSET = 0.5


@pytest.fixture(scope="module")
def body():
    c = capsule_body()
    return c, DistanceField.from_mesh(c.points, c.faces, voxel=1.5)


def _stroke(name, kind, pts, side="front", pin=False):
    return Stroke(f"/S/{name}", kind, side, np.asarray(pts, float), pin)


# the capsule torso is 15 cm wide (x) at the waist, the pelvis 17 cm, the thighs reach 16.5
SIDE = [(16.8, 104.0), (19.0, 96.0), (19.8, 88.0), (20.6, 76.0), (22.0, 64.0), (23.0, 60.0)]


def _mirror(P):
    return [(-x, y) for x, y in P]


def skirt(seams=True, darts=True, edge=2.5, **kw):
    s = [
        _stroke("waist", "contour", [(-16.8, 104.0), (0.0, 104.3), (16.8, 104.0)], pin=True),
        _stroke("side_left", "contour", SIDE),
        _stroke("hem", "contour", [(23.0, 60.0), (0.0, 60.0), (-23.0, 60.0)]),
        _stroke("side_right", "contour", _mirror(SIDE)[::-1]),
    ]
    if seams:
        s += [_stroke("seam_left", "seam", SIDE), _stroke("seam_right", "seam", _mirror(SIDE))]
    if darts:
        s += [
            _stroke("dart_fl", "dart", [(7.0, 104.2), (7.3, 96.0)]),
            _stroke("dart_fr", "dart", [(-7.0, 104.2), (-7.3, 96.0)]),
            _stroke("dart_bl", "dart", [(7.0, 104.2), (7.3, 95.0)], side="back"),
        ]
    s += kw.pop("extra", [])
    return Sketch("/S", "test.usda", "S", tuple(s), edge_length=edge, offset=OFFSET, **kw)


def pantleg(edge=3.0):
    outer = [(16.8, 100.0), (19.5, 93.0), (19.8, 85.0), (18.5, 72.0), (18.0, 62.0)]
    inner = [(-0.5, 62.0), (0.5, 72.0), (1.0, 80.0)]
    s = [
        _stroke("waist", "contour", [(0.5, 100.0), (16.8, 100.0)], pin=True),
        _stroke("outer", "contour", outer),
        _stroke("hem", "contour", [(18.0, 62.0), (-0.5, 62.0)]),
        _stroke("inner", "contour", inner),
        _stroke("rise", "contour", [(1.0, 80.0), (0.6, 90.0), (0.5, 100.0)]),
        _stroke("inseam", "seam", inner),
    ]
    return Sketch("/P", "test.usda", "P", tuple(s), edge_length=edge, offset=OFFSET)


def front_piece(edge=2.0):
    """A front-only bodice over the capsule torso, split by a centre seam."""
    s = [
        _stroke("top", "contour", [(-10.0, 128.0), (0.0, 127.0), (10.0, 128.0)]),
        _stroke("side_l", "contour", [(10.0, 128.0), (10.0, 114.0)]),
        _stroke("band", "contour", [(10.0, 114.0), (-10.0, 114.0)], pin=True),
        _stroke("side_r", "contour", [(-10.0, 114.0), (-10.0, 128.0)]),
        _stroke("centre", "seam", [(0.0, 127.0), (0.0, 114.0)]),
    ]
    return Sketch("/B", "test.usda", "B", tuple(s), edge_length=edge, offset=OFFSET, wrap="front")


def _edge_faces(F):
    n = int(F.max()) + 1
    E = np.sort(np.stack([F, np.roll(F, -1, axis=1)], axis=2).reshape(-1, 2), axis=1)
    return E[:, 0] * n + E[:, 1], n


def _dihedral(V, F):
    N = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    key, _ = _edge_faces(F)
    o = np.argsort(key, kind="stable")
    s = np.flatnonzero(key[o][1:] == key[o][:-1])
    f1, f2 = o[s] // 3, o[s + 1] // 3
    return np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", N[f1], N[f2]), -1, 1)))


@pytest.fixture(scope="module")
def skirt_mesh(body):
    return sketch_garment(skirt(), body[1])


def test_skirt_panels_seams_and_darts(skirt_mesh):
    g = skirt_mesh
    assert g.panel_names == ("front", "back")
    seams = {s.name: s for s in g.seams}
    assert {s.kind for s in g.seams if s.name.startswith("seam")} == {"seam"}
    assert seams["seam_left"].panels == (0, 1) and seams["seam_right"].panels == (0, 1)
    assert seams["dart_fl"].panels == (0, 0) and seams["dart_bl"].panels == (1, 1)
    assert all(seams[d].kind == "dart" for d in ("dart_fl", "dart_fr", "dart_bl"))
    # front faces face +z, back faces -z (normals away from the body)
    N = np.cross(g.V[g.F[:, 1]] - g.V[g.F[:, 0]], g.V[g.F[:, 2]] - g.V[g.F[:, 0]])
    assert np.mean(N[g.panel == 0, 2] > 0) > 0.9
    assert np.mean(N[g.panel == 1, 2] < 0) > 0.9


def test_every_panel_is_a_disk(skirt_mesh):
    for p in range(len(skirt_mesh.panel_names)):
        ok, chi, loops = disk_report(skirt_mesh, p)
        assert ok, (skirt_mesh.panel_names[p], chi, loops)


def test_seams_are_welded(skirt_mesh):
    g = skirt_mesh
    key, n = _edge_faces(g.F)
    facep = np.repeat(g.panel, 3)
    for s in g.seams:
        assert len(s.edges) >= 3
        # edges chain end to end
        assert np.all(s.edges[1:, 0] == s.edges[:-1, 1])
        kk = np.sort(s.edges, axis=1)
        for k in kk[:, 0] * n + kk[:, 1]:
            ps = facep[key == k]
            if s.kind == "seam":  # one face of each panel shares the welded edge
                assert sorted(ps.tolist()) == [0, 1]
            else:  # a dart edge is interior to its panel
                assert ps.tolist() == [s.panels[0]] * 2


def test_dart_runs_from_the_border_to_the_apex(skirt_mesh):
    g = skirt_mesh
    d = next(s for s in g.seams if s.name == "dart_fl")
    start, apex = g.V[d.edges[0, 0]], g.V[d.edges[-1, 1]]
    assert start[1] > apex[1] + 6
    # the start is on the garment border: cutting the dart keeps one boundary loop
    assert disk_report(g, 0)[0]


def test_offset_and_smoothness(body, skirt_mesh):
    g = skirt_mesh
    assert body[1].sample(g.V).min() >= OFFSET - 0.05
    ang = _dihedral(g.V, g.F)
    assert ang.max() < 60.0
    assert np.percentile(ang, 99) < 30.0


def test_pins_are_the_waist(skirt_mesh):
    g = skirt_mesh
    assert len(g.pinned) > 10
    assert np.all(np.abs(g.V[g.pinned, 1] - 104.15) < 1.0)


def test_deterministic(body, skirt_mesh):
    g2 = sketch_garment(skirt(), body[1])
    np.testing.assert_array_equal(g2.F, skirt_mesh.F)
    np.testing.assert_array_equal(g2.V, skirt_mesh.V)


def test_face_count_follows_edge_length(body, skirt_mesh):
    coarse = sketch_garment(skirt(edge=5.0), body[1])
    ratio = len(skirt_mesh.F) / len(coarse.F)
    assert 3.0 < ratio < 5.5  # about (5 / 2.5)^2 = 4


def test_pantleg_is_one_tube_panel_cut_at_the_inseam(body):
    g = sketch_garment(pantleg(), body[1])
    assert g.panel_names == ("leg_left",)
    (s,) = g.seams
    assert s.name == "inseam" and s.kind == "seam" and s.panels == (0, 0)
    assert disk_report(g, 0) == (True, 1, 1)
    # welded tube: the inseam edges are shared by two faces before cutting
    key, n = _edge_faces(g.F)
    kk = np.sort(s.edges, axis=1)
    assert all(np.count_nonzero(key == k) == 2 for k in kk[:, 0] * n + kk[:, 1])
    assert body[1].sample(g.V).min() >= OFFSET - 0.05
    # it wraps around the thigh: front and back copies on both sides of the leg axis z = 0
    assert g.V[:, 2].max() > 7 and g.V[:, 2].min() < -7


def test_front_only_garment(body):
    g = sketch_garment(front_piece(), body[1])
    assert g.panel_names == ("left_front", "right_front")
    assert g.seams[0].panels == (0, 1)
    assert (g.V[:, 2] > 0).mean() > 0.95
    for p in range(2):
        assert disk_report(g, p)[0]
    assert body[1].sample(g.V).min() >= OFFSET - 0.05


# ------------------------------------------------------------------ bad input


def _raises(sketch, field, prim, words):
    with pytest.raises(InputError) as e:
        sketch_garment(sketch, field)
    assert e.value.prim == prim
    assert words in e.value.message
    return e.value


def test_tube_without_seam_is_not_a_disk(body):
    e = _raises(skirt(seams=False, darts=False), body[1], "/S", "not a topological disk")
    assert "'body'" in e.message


def test_open_contour(body):
    sk = skirt()
    hem = _stroke("hem", "contour", [(23.0, 60.0), (0.0, 60.0), (-20.0, 60.0)])
    strokes = tuple(hem if s.prim == "/S/hem" else s for s in sk.strokes)
    sk = Sketch("/S", "t.usda", "S", strokes, edge_length=2.5)
    e = _raises(sk, body[1], "/S/hem", "does not close")
    assert e.file == "t.usda"


def test_self_crossing_stroke(body):
    bad = [(16.8, 104.0), (19.0, 96.0), (17.0, 96.0), (19.5, 100.0), (20.6, 76.0), (23.0, 60.0)]
    sk = skirt(seams=False, darts=False)
    strokes = tuple(
        _stroke("side_left", "contour", bad) if s.prim == "/S/side_left" else s for s in sk.strokes
    )
    _raises(Sketch("/S", "t", "S", strokes), body[1], "/S/side_left", "crosses itself")


def test_seam_not_border_to_border(body):
    extra = [_stroke("half", "seam", [(0.0, 104.3), (0.0, 80.0)])]
    _raises(skirt(extra=extra), body[1], "/S/half", "border to border")


def test_dart_outside_any_panel(body):
    extra = [_stroke("far", "dart", [(40.0, 100.0), (40.0, 90.0)])]
    _raises(skirt(extra=extra), body[1], "/S/far", "outside any panel")
    extra = [_stroke("back_bra", "dart", [(0.0, 127.0), (0.0, 120.0)], side="back")]
    sk = front_piece()
    sk = Sketch("/B", "t", "B", sk.strokes + tuple(extra), wrap="front")
    _raises(sk, body[1], "/S/back_bra", "outside any panel")


def test_sketch_off_the_body(body):
    s = [
        _stroke("a", "contour", [(60.0, 20.0), (70.0, 20.0), (70.0, 40.0)]),
        _stroke("b", "contour", [(70.0, 40.0), (60.0, 40.0), (60.0, 20.0)]),
    ]
    _raises(Sketch("/Off", "t", "Off", tuple(s)), body[1], "/Off", "entirely off the body")


def test_stroke_with_one_point(body):
    extra = [_stroke("dot", "dart", [(5.0, 100.0)])]
    _raises(skirt(extra=extra), body[1], "/S/dot", "at least two")


def test_edge_length_far_too_small(body):
    _raises(skirt(edge=0.02), body[1], "/S", "too small")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_jittered_sketches_stay_valid(body, seed):
    """Hand-drawn strokes wobble: small seeded jitter keeps two disks off the body."""
    rng = np.random.default_rng(seed)
    sk = skirt(edge=3.0)
    strokes = []
    for s in sk.strokes:
        P = s.points.copy()
        P[1:-1] += rng.normal(0.0, 0.3, P[1:-1].shape)
        strokes.append(Stroke(s.prim, s.kind, s.side, P, s.pin))
    # the seams follow their (jittered) silhouettes
    by = {s.prim: s for s in strokes}
    strokes = [
        Stroke(s.prim, s.kind, s.side, by["/S/side_left"].points, s.pin)
        if s.prim == "/S/seam_left"
        else Stroke(s.prim, s.kind, s.side, by["/S/side_right"].points[::-1], s.pin)
        if s.prim == "/S/seam_right"
        else s
        for s in strokes
    ]
    g = sketch_garment(Sketch("/S", "t", "S", tuple(strokes), edge_length=3.0), body[1])
    assert g.panel_names == ("front", "back")
    assert all(disk_report(g, p)[0] for p in range(2))
    assert body[1].sample(g.V).min() >= 0.5 - 0.05
    assert _dihedral(g.V, g.F).max() < 75.0


def _shifted(dx, edge=2.5):
    sk = skirt(darts=False, edge=edge)
    moved = tuple(Stroke(s.prim, s.kind, s.side, s.points + [dx, 0.0], s.pin) for s in sk.strokes)
    return Sketch("/S", "test.usda", "S", moved, edge_length=edge, offset=OFFSET)


def test_off_centre_skirt_takes_its_seamed_sides_as_silhouettes(body):
    """Drawn 5 cm off centre, one side line lies 3 cm over the hips (a boundary line by
    the classification alone); the side seam along it makes it a silhouette and the skirt
    is made, out of the body."""
    c, field = body
    from usdgarment.sketch import body_view, chain_contour, classify_contour

    sk = _shifted(-5.0)
    pieces = chain_contour(sk)
    view = body_view(field, [-40.0, 40.0], [40.0, 120.0])
    names = [sk.strokes[p.stroke].prim for p in pieces]
    assert not classify_contour(pieces, view)[names.index("/S/side_left")]
    g = sketch_garment(sk, field)
    assert g.panel_names == ("front", "back")
    assert float(field.sample(g.V).min()) > OFFSET - 0.1
    assert {s.name for s in g.seams} >= {"seam_left", "seam_right"}


def test_side_deep_inside_the_body_names_the_contour_stroke(body):
    """Deeper than a few cm inside the outline: refused, naming the contour stroke (not
    the seam), how deep it lies inside the silhouette, and that it must lie outside."""
    e = _raises(_shifted(-9.0), body[1], "/S/side_left", "inside the body's silhouette")
    assert "must lie outside" in e.message and "/S/seam_left" in e.message
    depth = float(e.message.split("up to ")[1].split(" cm")[0])
    assert 4.0 < depth < 12.0
