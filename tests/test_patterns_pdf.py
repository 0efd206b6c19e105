"""write_pdf: pieces nested at 1:1, A4 / Letter tiling with overlap marks and no empty
sheet, or one page for a plotter roll; deterministic bytes."""

import re
import shutil
import subprocess

import pytest
from test_patterns_fixtures import flat_garment, rect_garment

from usdgarment.patterns import make_pattern, make_pieces, sheet_grid, write_pdf
from usdgarment.patterns.pdf import _window, nested_layout, used_sheets


def _page_count(data: bytes) -> int:
    return len(re.findall(rb"/Type\s*/Page\b(?!s)", data))


def test_sheet_grid_hand_cases():
    # Window 190 x 277 mm, 15 mm overlap: steps of 175 x 262 mm.
    assert sheet_grid(190.0, 277.0) == (1, 1)
    assert sheet_grid(191.0, 277.0) == (1, 2)
    assert sheet_grid(365.0, 539.0) == (2, 2)
    assert sheet_grid(365.1, 539.1) == (3, 3)


def test_page_count_for_a_known_piece(tmp_path):
    # A 40 x 60 cm piece, 1 cm allowance: cut line 42 x 62 cm; the drawing adds 3 mm
    # margins, the marker 5 mm gaps: 436 x 636 mm -> 3 columns x 3 rows.
    g = rect_garment(40.0, 60.0)
    pat = make_pattern(g, 0, g.split_panel(0).V[:, :2], grain=[0.0, 1.0, 0.0])
    path = tmp_path / "all.pdf"
    assert write_pdf([pat], path) == 9
    assert _page_count(path.read_bytes()) == 9


def test_pdf_is_byte_identical_across_writes(tmp_path):
    g = flat_garment()
    pats = [make_pattern(g, p, g.split_panel(p).V[:, :2]) for p in range(2)]
    a, b = tmp_path / "a.pdf", tmp_path / "b.pdf"
    n = write_pdf(pats, a)
    write_pdf(pats, b)
    assert a.read_bytes() == b.read_bytes()
    # Two 16 x 12 cm pieces: with their allowances and gaps each is wider than one sheet's
    # window (190 mm), so two columns; they sit side by side on one row of two sheets.
    assert _page_count(a.read_bytes()) == n == 2


@pytest.mark.skipif(shutil.which("pdftoppm") is None, reason="needs poppler's pdftoppm")
def test_pages_render(tmp_path):
    g = rect_garment(25.0, 30.0)
    pat = make_pattern(g, 0, g.split_panel(0).V[:, :2])
    write_pdf([pat], tmp_path / "p.pdf")
    subprocess.run(
        ["pdftoppm", "-r", "20", "-png", str(tmp_path / "p.pdf"), str(tmp_path / "pg")],
        check=True,
        timeout=60,
    )
    assert len(list(tmp_path.glob("pg*.png"))) == 4


def _pieces():
    g = rect_garment(60.0, 70.0)
    pats = [make_pattern(g, 0, g.split_panel(0).V[:, :2], grain=[0.0, 1.0, 0.0])]
    f = flat_garment()
    pats += [make_pattern(f, p, f.split_panel(p).V[:, :2], grain=[0.0, 1.0, 0.0]) for p in (0, 1)]
    for k in (1, 2):  # small ones
        r = rect_garment(8.0 * k, 10.0, name=f"tab{k}")
        pats.append(make_pattern(r, 0, r.split_panel(0).V[:, :2], grain=[0.0, 1.0, 0.0]))
    return make_pieces(pats, pieces="all")


@pytest.mark.parametrize("paper", ["a4", "letter"])
def test_no_sheet_is_empty_and_every_piece_is_printed(tmp_path, paper):
    import shapely

    pieces = _pieces()
    n = write_pdf(pieces, tmp_path / "p.pdf", paper=paper)
    assert _page_count((tmp_path / "p.pdf").read_bytes()) == n
    win_w, win_h, step_w, step_h = _window(paper)
    for cols in (4, 5):
        drawings, marker = nested_layout(pieces, win_w + (cols - 1) * step_w)
        rows = sheet_grid(marker.width, marker.length, paper)[0]
        used = used_sheets(drawings, rows, cols, paper)
        shapes = shapely.union_all([shapely.Polygon(d.cut_line()) for d in drawings])
        windows = shapely.union_all(
            [
                shapely.box(c * step_w, r * step_h, c * step_w + win_w, r * step_h + win_h)
                for r, c in used
            ]
        )
        # The used sheets show every piece whole, and each shows some piece.
        assert shapes.difference(windows).area < 1e-6 * shapes.area
        for r, c in used:
            box = shapely.box(c * step_w, r * step_h, c * step_w + win_w, r * step_h + win_h)
            assert box.intersection(shapes).area > 0
    # Nested, the pieces take fewer sheets than tiled one by one.
    alone = sum(write_pdf([p], tmp_path / "one.pdf", paper=paper) for p in pieces)
    assert n < alone


def test_letter_pages_are_letter_and_roll_is_one_long_page(tmp_path):
    pieces = _pieces()
    write_pdf(pieces, tmp_path / "l.pdf", paper="letter")
    box = re.search(rb"/MediaBox\s*\[([^\]]*)\]", (tmp_path / "l.pdf").read_bytes())
    w, h = (float(v) for v in box.group(1).split()[2:])
    assert (w, h) == pytest.approx((612.0, 792.0), abs=0.01)  # 8.5 x 11 in, points
    assert write_pdf(pieces, tmp_path / "r.pdf", roll_cm=150) == 1
    data = (tmp_path / "r.pdf").read_bytes()
    assert _page_count(data) == 1
    box = re.search(rb"/MediaBox\s*\[([^\]]*)\]", data)
    w, h = (float(v) for v in box.group(1).split()[2:])
    assert w == pytest.approx(1500.0 * 72 / 25.4, abs=0.01)
    # The marker's length: at least the pieces' area spread over the roll's width.
    area_mm2 = sum(p.pattern.area for p in pieces) * 100.0
    assert h * 25.4 / 72 > area_mm2 / 1500.0
    with pytest.raises(ValueError, match="roll"):
        write_pdf(pieces, tmp_path / "x.pdf", roll_cm=10)
    with pytest.raises(ValueError, match="does not fit"):  # the 60 cm piece on a 40 cm roll
        write_pdf(pieces, tmp_path / "x.pdf", roll_cm=40)
    with pytest.raises(ValueError, match="paper"):
        write_pdf(pieces, tmp_path / "x.pdf", paper="a3")


def test_empty_is_rejected(tmp_path):
    with pytest.raises(ValueError, match="empty"):
        write_pdf([], tmp_path / "x.pdf")
