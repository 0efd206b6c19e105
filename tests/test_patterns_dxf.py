"""write_dxf: ASTM D6673 / AAMA DXF read back with ezdxf: layers, blocks, sizes, text."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from test_patterns_fixtures import cone_garment, flat_garment, rect_garment

from usdgarment.patterns import balance_notches, make_pattern, make_pieces, write_dxf, write_svg
from usdgarment.sketch import GarmentMesh

ezdxf = pytest.importorskip("ezdxf")
NS = {"s": "http://www.w3.org/2000/svg"}


def _area(P):
    Q = np.roll(P, -1, axis=0)
    return 0.5 * abs(np.sum(P[:, 0] * Q[:, 1] - Q[:, 0] * P[:, 1]))


def _perimeter(P):
    return np.linalg.norm(P - np.roll(P, -1, axis=0), axis=1).sum()


def _pieces():
    g = flat_garment()
    pats = [make_pattern(g, p, g.split_panel(p).V[:, :2], grain=[0.0, 1.0, 0.0]) for p in range(2)]
    flatten = pytest.importorskip("usdgarment.flatten")
    c = cone_garment()
    pm = c.split_panel(0)
    pats.append(make_pattern(c, 0, flatten.abf(pm.V, pm.F), grain=[0.0, 1.0, 0.0]))
    r = rect_garment(30.0, 40.0, n=6, name="front")  # centred on x = 0: cut on the fold
    r = GarmentMesh(r.V - [15.0, 0.0, 0.0], r.F, r.panel, r.panel_names, r.seams)
    pats.append(make_pattern(r, 0, r.split_panel(0).V[:, :2], grain=[0.0, 1.0, 0.0]))
    return make_pieces(
        pats, pieces="fold", garment="test", size="M", fabric="cotton", allowances={"hem": 2.0}
    )


def test_blocks_layers_and_sizes_match_the_svg(tmp_path):
    from ezdxf import recover

    pieces = _pieces()
    assert [p.on_fold for p in pieces] == [False, False, False, True]
    path = tmp_path / "garment.dxf"
    write_dxf(pieces, path, style="test")
    doc, auditor = recover.readfile(str(path))
    assert not auditor.has_errors
    assert not doc.audit().has_errors
    assert doc.dxfversion == "AC1009"
    msp = doc.modelspace()
    texts = [e.dxf.text for e in msp.query("TEXT")]
    assert "UNITS: METRIC" in texts and "ANSI/AAMA VERSION: 1.0.0" in texts
    inserts = [e.dxf.name for e in msp.query("INSERT")]
    assert inserts == [p.name for p in pieces]
    for piece in pieces:
        block = doc.blocks.get(piece.name)
        by_layer = {}
        for e in block:
            by_layer.setdefault(e.dxf.layer, []).append(e)
        cut = [e for e in by_layer["1"] if e.dxftype() == "POLYLINE"]
        assert len(cut) == 1 and cut[0].is_closed
        B = np.array([tuple(v.dxf.location)[:2] for v in cut[0].vertices])
        # The same piece in its SVG: length within 0.1 mm, area within 0.1 %.
        write_svg(piece, tmp_path / f"{piece.name}.svg")
        root = ET.parse(tmp_path / f"{piece.name}.svg").getroot()
        pts = root.find("s:g[@id='cut']/s:polygon", NS).get("points").split()
        S = np.array([[float(v) for v in p.split(",")] for p in pts])
        assert abs(_perimeter(B) - _perimeter(S)) <= 0.1
        assert abs(_area(B) - _area(S)) <= 1e-3 * _area(S)
        # Millimetres: the cut line encloses the pattern (cm^2 * 100) and more.
        assert _area(B) > 100.0 * piece.pattern.area
        assert len(by_layer["8"]) >= 1  # the sewing line
        assert len(by_layer["7"]) == 1 and by_layer["7"][0].dxftype() == "LINE"
        notches = by_layer.get("4", [])
        want = sum(2 if n.double else 1 for n in balance_notches(piece.pattern))
        assert all(e.dxftype() == "LINE" for e in notches) and len(notches) == want
        labels = [e.dxf.text for e in by_layer["15"]]
        assert f"Piece Name: {piece.name}" in labels
        assert f"Quantity: {piece.quantity}" in labels
        assert "Size: M" in labels and "Style Name: test" in labels
        # The fold of a piece cut on the fold is its mirror line (AAMA layer 6).
        mirror = [e for e in by_layer.get("6", []) if e.dxftype() == "LINE"]
        assert len(mirror) == (1 if piece.on_fold else 0)
        if piece.on_fold:
            a, b = (np.array(tuple(v)[:2]) for v in (mirror[0].dxf.start, mirror[0].dxf.end))
            assert np.linalg.norm(b - a) == pytest.approx(400.0, abs=1e-3)  # 40 cm, in mm
        darts = {s.name for s in piece.pattern.segments if s.kind == "dart"}
        drills = [e for e in by_layer.get("13", []) if e.dxftype() == "POINT"]
        assert len(drills) == len(darts)
        for e in drills:  # inside the cut line
            x, y = tuple(e.dxf.location)[:2]
            assert B[:, 0].min() < x < B[:, 0].max() and B[:, 1].min() < y < B[:, 1].max()


def test_file_is_deterministic(tmp_path):
    pieces = _pieces()
    write_dxf(pieces, tmp_path / "a.dxf")
    write_dxf(pieces, tmp_path / "b.dxf")
    assert (tmp_path / "a.dxf").read_bytes() == (tmp_path / "b.dxf").read_bytes()


def test_empty_is_rejected(tmp_path):
    with pytest.raises(ValueError, match="empty"):
        write_dxf([], tmp_path / "x.dxf")
