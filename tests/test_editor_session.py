"""The editor's session: the sketch as page JSON, validation naming strokes, saving."""

import time
from pathlib import Path

import numpy as np
import pytest

from usdgarment.editor import EditSession
from usdgarment.errors import InputError
from usdgarment.usd import read_sketches

ROOT = Path(__file__).resolve().parents[1]


def _body_only_stage(tmp_path: Path, body: Path) -> Path:
    path = tmp_path / "dress.usda"
    path.write_text(
        '#usda 1.0\n(\n    defaultPrim = "Mannequin"\n    metersPerUnit = 0.01\n'
        f'    upAxis = "Y"\n)\n\ndef "Mannequin" (\n    prepend references = @{body}@\n)\n{{\n}}\n'
    )
    return path


@pytest.fixture
def session(tmp_path, test_body_stage):
    s = EditSession(_body_only_stage(tmp_path, test_body_stage))
    yield s
    s.close()


def _square(session, side="front"):
    P = np.array([[-15.0, 110.0], [15.0, 110.0], [15.0, 80.0], [-15.0, 80.0], [-15.0, 110.0]])
    return session.sheet.to_page(P, side).tolist()


def test_a_stage_without_a_sketch_opens_empty_named_after_the_file(session):
    data = session.sketch_json()
    assert data["name"] == "dress" and data["strokes"] == []
    assert data["settings"]["edgeLength"] == 2.0
    assert data["sheet"]["views"]["front"][2] == pytest.approx(session.sheet.view_width)
    assert session.template_svg.startswith(b"<?xml")


def test_save_writes_the_sketch_into_the_stage_and_only_there(session, tmp_path):
    before = sorted(p.name for p in tmp_path.iterdir())
    page = {
        "strokes": [
            {
                "name": "outline",
                "kind": "contour",
                "side": "front",
                "pin": True,
                "points": _square(session),
            }
        ],
        "settings": {"edgeLength": "3", "iterations": 2},
    }
    assert session.save(page)["strokes"] == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    (sk,) = read_sketches(session.stage)
    assert sk.name == "dress" and sk.edge_length == 3.0 and sk.iterations == 2
    (st,) = sk.strokes
    assert st.pin and st.kind == "contour" and st.prim == "/Sketches/dress/outline"
    np.testing.assert_allclose(
        st.points[:4], [[-15, 110], [15, 110], [15, 80], [-15, 80]], atol=1e-4
    )
    # the page gets back what was saved
    again = session.sketch_json()["strokes"][0]
    np.testing.assert_allclose(again["points"], _square(session), atol=1e-4)
    # saving again replaces the sketch (no stroke left over)
    page["strokes"][0]["name"] = "renamed"
    session.save(page)
    assert [s.prim for s in read_sketches(session.stage)[0].strokes] == ["/Sketches/dress/renamed"]


@pytest.mark.parametrize(
    "stroke,words",
    [
        ({"name": "open", "kind": "contour", "side": "front"}, "does not close"),
        ({"name": "odd", "kind": "hem", "side": "front"}, "kind"),
        ({"name": "far", "kind": "contour", "side": "back"}, "leaves the back view"),
    ],
)
def test_bad_strokes_are_input_errors_naming_the_stroke(session, stroke, words):
    pts = _square(session)
    stroke["points"] = pts[:3] if stroke["name"] == "open" else pts
    with pytest.raises(InputError) as info:
        session.save({"strokes": [stroke]})
    assert info.value.prim == f"#{stroke['name']}" and words in info.value.message
    assert read_sketches(session.stage) == []  # nothing written


def test_nothing_to_save_and_bad_settings(session):
    with pytest.raises(InputError, match="nothing to save"):
        session.save({"strokes": []})
    page = {
        "strokes": [{"name": "o", "kind": "contour", "side": "front", "points": _square(session)}]
    }
    with pytest.raises(InputError, match="fabric"):
        session.save({**page, "settings": {"fabric": "cardboard"}})
    with pytest.raises(InputError, match="wrap"):
        session.save({**page, "settings": {"wrap": "sideways"}})


def test_outputs_are_served_only_by_the_names_a_run_listed(session):
    assert session.output_file("report.json") is None
    assert session.output_file("../dress.usda") is None
    assert session.status() == {"state": "idle"}


@pytest.mark.slow
def test_a_failing_process_names_the_stroke_at_fault(session):
    seam = session.sheet.to_page(np.array([[-5.0, 100.0], [5.0, 90.0]]), "front").tolist()
    page = {
        "strokes": [
            {"name": "outline", "kind": "contour", "side": "front", "points": _square(session)},
            {"name": "floating", "kind": "seam", "side": "front", "points": seam},
        ],
        "settings": {"edgeLength": 3, "iterations": 0},
    }
    session.save(page)
    session.start_process()
    end = time.monotonic() + 120
    while session.status()["state"] == "running" and time.monotonic() < end:
        time.sleep(0.2)
    status = session.status()
    assert status["state"] == "failed" and status["exit"] == 2
    assert status["error"]["stroke"] == "floating"
    assert "/Sketches/dress/floating" in status["error"]["message"]
    assert session.output_file("report.json") is None
