"""template, export-svg and import-svg from the command line, on the bundled examples."""

import json
import re
from pathlib import Path

import numpy as np
import pytest

from usdgarment.cli import main
from usdgarment.usd import read_sketches

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
RIG = ROOT / "rigs" / "makehuman.usda"


def test_template_writes_the_svg_sheet_and_two_pngs(tmp_path, test_body_stage, capsys):
    out = tmp_path / "tpl"
    assert main(["template", str(test_body_stage), "-o", str(out), "-q"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["back.png", "front.png", "template.svg"]
    text = (out / "template.svg").read_text()
    assert 'inkscape:label="front contour"' in text and "<desc>" in text
    first = {p.name: p.read_bytes() for p in out.iterdir()}
    assert main(["template", str(test_body_stage), "-o", str(out), "-q"]) == 0
    assert {p.name: p.read_bytes() for p in out.iterdir()} == first  # byte-identical


@pytest.mark.parametrize("name", sorted(p.name for p in EXAMPLES.iterdir() if p.is_dir()))
def test_export_then_import_keeps_every_stroke_within_0_01_cm(tmp_path, name):
    src = EXAMPLES / name / f"{name}.usda"
    svg = tmp_path / f"{name}.svg"
    again = tmp_path / f"{name}.usda"
    assert main(["export-svg", str(src), "-o", str(svg), "-q"]) == 0
    assert main(["import-svg", str(svg), "--body", str(RIG), "-o", str(again), "-q"]) == 0
    (a,) = read_sketches(src)
    (b,) = read_sketches(again)
    assert [s.prim.rsplit("/", 1)[1] for s in b.strokes] == [
        s.prim.rsplit("/", 1)[1] for s in a.strokes
    ]
    for sa, sb in zip(a.strokes, b.strokes, strict=True):
        assert (sa.kind, sa.side, sa.pin) == (sb.kind, sb.side, sb.pin)
        assert np.abs(sb.points - sa.points).max() <= 0.01
    for key in ("fabric", "iterations", "wrap", "offset", "edge_length", "name"):
        assert getattr(a, key) == getattr(b, key), key
    assert b.body == "/Mannequin"


def test_import_into_an_existing_stage_replaces_its_sketch(tmp_path):
    stage = tmp_path / "bra.usda"
    stage.write_text(
        (EXAMPLES / "bra" / "bra.usda").read_text().replace("../../rigs", str(RIG.parent))
    )
    svg = tmp_path / "bra.svg"
    assert main(["export-svg", str(stage), "-o", str(svg), "-q"]) == 0
    text = svg.read_text().replace('iterations="15"', 'iterations="7"')
    svg.write_text(text)
    assert main(["import-svg", str(svg), "-o", str(stage), "-q"]) == 0
    (sk,) = read_sketches(stage)
    assert sk.iterations == 7 and len(sk.strokes) == len(
        read_sketches(EXAMPLES / "bra" / "bra.usda")[0].strokes
    )


def test_bad_svg_is_exit_2_naming_the_element_and_leaves_no_output(tmp_path, capsys):
    svg = tmp_path / "bad.svg"
    svg.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" '
        'xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape">'
        '<g id="layer9" inkscape:groupmode="layer" inkscape:label="sleeves">'
        '<path id="p1" d="M 600,800 h 50"/></g></svg>'
    )
    out = tmp_path / "out.usda"
    assert main(["import-svg", str(svg), "--body", str(RIG), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert "bad.svg" in err and "#layer9" in err and "unknown layer 'sleeves'" in err
    assert not out.exists()
    assert list(tmp_path.iterdir()) == [svg]


def test_import_without_a_body_is_exit_2(tmp_path, capsys):
    svg = tmp_path / "skirt.svg"
    assert main(["export-svg", str(EXAMPLES / "skirt" / "skirt.usda"), "-o", str(svg), "-q"]) == 0
    assert main(["import-svg", str(svg), "-o", str(tmp_path / "new.usda"), "-q"]) == 2
    assert "--body" in capsys.readouterr().err
    nobody = tmp_path / "nobody.usda"
    nobody.write_text('#usda 1.0\n\ndef Xform "World"\n{\n}\n')
    assert (
        main(["import-svg", str(svg), "--body", str(nobody), "-o", str(tmp_path / "n.usda")]) == 2
    )
    assert "SkelRoot" in capsys.readouterr().err


def _report(outdir: Path) -> dict:
    return json.loads((outdir / "report.json").read_text())


@pytest.mark.slow
@pytest.mark.parametrize("name", ["bra", "skirt"])
def test_a_round_tripped_example_processes_to_the_same_garment(tmp_path, name):
    src = EXAMPLES / name / f"{name}.usda"
    svg = tmp_path / f"{name}.svg"
    again = tmp_path / "again" / f"{name}.usda"
    assert main(["export-svg", str(src), "-o", str(svg), "-q"]) == 0
    assert main(["import-svg", str(svg), "--body", str(RIG), "-o", str(again), "-q"]) == 0
    assert main(["process", str(src), "-o", str(tmp_path / "a"), "-q"]) == 0
    assert main(["process", str(again), "-o", str(tmp_path / "b"), "-q"]) == 0
    ra, rb = _report(tmp_path / "a"), _report(tmp_path / "b")
    assert [(p["name"], p["faces"]) for p in ra["panels"]] == [
        (p["name"], p["faces"]) for p in rb["panels"]
    ]
    for pa, pb in zip(ra["panels"], rb["panels"], strict=True):
        for key in ("stretch_before", "shear_before", "stretch_after", "shear_after"):
            assert pb[key] == pytest.approx(pa[key], rel=1e-9, abs=1e-12), key


def test_import_into_a_stage_whose_sketch_lives_in_another_layer_is_refused(tmp_path, capsys):
    stage = tmp_path / "wrapper.usda"
    stage.write_text(f"#usda 1.0\n(\n    subLayers = [@{EXAMPLES / 'skirt' / 'skirt.usda'}@]\n)\n")
    svg = tmp_path / "skirt.svg"
    assert main(["export-svg", str(stage), "-o", str(svg), "-q"]) == 0
    before = stage.read_text()
    assert main(["import-svg", str(svg), "-o", str(stage), "-q"]) == 2
    assert "also authored in" in capsys.readouterr().err
    assert stage.read_text() == before


def test_curves_in_a_transformed_layer_flatten_within_0_05_cm(tmp_path):
    from usdgarment.drawing import read_drawing, sheet_for_body
    from usdgarment.usd import read_body

    sheet = sheet_for_body(read_body(RIG).points)
    # a closed outline of two cubic Beziers drawn at half scale inside a scale(2) group
    x0, y0 = sheet.front_x0 / 2, (sheet.y0 - 1000) / 2
    d = f"M {x0 - 100},{y0} C {x0 - 100},{y0 - 80} {x0 + 100},{y0 - 80} {x0 + 100},{y0} "
    d += f"C {x0 + 100},{y0 + 80} {x0 - 100},{y0 + 80} {x0 - 100},{y0} Z"
    svg = (
        '<svg xmlns="http://www.w3.org/2000/svg" '
        'xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape">'
        '<g inkscape:groupmode="layer" inkscape:label="front contour" transform="scale(2)">'
        f'<path id="blob" d="{d}"/></g></svg>'
    )
    drawing = read_drawing(svg, file="blob.svg", sheet=sheet)
    (s,) = drawing.strokes
    # the exact first curve in world cm: control points through scale(2) and the sheet
    ctrl = np.array([[x0 - 100, y0], [x0 - 100, y0 - 80], [x0 + 100, y0 - 80], [x0 + 100, y0]])
    C = sheet.to_world(2 * ctrl, "front")
    t = np.linspace(0, 1, 4001)[:, None]
    exact = (1 - t) ** 3 * C[0] + 3 * (1 - t) ** 2 * t * C[1] + 3 * (1 - t) * t**2 * C[2]
    exact = exact + t**3 * C[3]
    P = s.points
    A, B = P[:-1], P[1:]
    AB = B - A
    tt = np.clip(np.einsum("qsk,sk->qs", exact[:, None] - A, AB) / (AB**2).sum(1), 0, 1)
    dist = np.linalg.norm(exact[:, None] - (A + tt[..., None] * AB), axis=2).min(axis=1)
    assert dist.max() <= 0.05
    assert len(P) < 200  # adaptive, not a fixed fine step


def test_export_of_a_stroke_off_the_sheet_is_exit_2_naming_its_prim(tmp_path, capsys):
    stage = tmp_path / "far.usda"
    text = (EXAMPLES / "bra" / "bra.usda").read_text().replace("../../rigs", str(RIG.parent))
    # the first point of the first stroke moved far off the front view's sheet
    stage.write_text(re.sub(r"points = \[\(-?[0-9.]+", "points = [(-95", text, count=1))
    (sk,) = read_sketches(stage)
    assert np.vstack([s.points for s in sk.strokes])[:, 0].min() < -90
    out = tmp_path / "far.svg"
    assert main(["export-svg", str(stage), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert "far.usda" in err and "/Sketches/bra/" in err and "leaves the front view" in err
    assert not out.exists()


def test_import_never_overwrites_the_body_stage(tmp_path, test_body_stage, capsys):
    body = tmp_path / "body.usda"
    body.write_text(test_body_stage.read_text())
    svg = tmp_path / "t.svg"
    svg.write_text("<svg/>")
    before = body.read_bytes()
    assert main(["import-svg", str(svg), "--body", str(body), "-o", str(body), "-q"]) == 2
    assert "body stage itself" in capsys.readouterr().err
    assert body.read_bytes() == before
