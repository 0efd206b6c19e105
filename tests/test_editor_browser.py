"""The editor in a real browser: Debian's chromium, headless, driven by selenium.

Skipped only when chromium (or its driver, or selenium) is not installed. The page is
driven with synthetic pointer events through the WebDriver actions API.
"""

import shutil
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from usdgarment.editor import EditSession, make_server
from usdgarment.usd import read_sketches

webdriver = pytest.importorskip("selenium.webdriver")
from selenium.webdriver.chrome.options import Options  # noqa: E402
from selenium.webdriver.chrome.service import Service  # noqa: E402
from selenium.webdriver.common.actions.action_builder import ActionBuilder  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.common.keys import Keys  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
RIG = ROOT / "rigs" / "makehuman.usda"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")
pytestmark = pytest.mark.skipif(
    not (CHROMIUM and DRIVER), reason="Debian's chromium and chromium-driver are not installed"
)


def _body_stage(folder: Path, name: str) -> Path:
    path = folder / f"{name}.usda"
    path.write_text(
        '#usda 1.0\n(\n    defaultPrim = "Mannequin"\n    metersPerUnit = 0.01\n'
        f'    upAxis = "Y"\n)\n\ndef "Mannequin" (\n    prepend references = @{RIG}@\n)\n{{\n}}\n'
    )
    return path


@pytest.fixture(scope="module")
def browser():
    opts = Options()
    opts.binary_location = CHROMIUM
    for arg in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--window-size=1500,1000",
        "--force-device-scale-factor=1",
    ):
        opts.add_argument(arg)
    driver = webdriver.Chrome(service=Service(DRIVER), options=opts)
    yield driver
    driver.quit()


@pytest.fixture
def editor(tmp_path, browser):
    """An editor session on a body-only stage ``skirt.usda``, served and loaded."""
    session = EditSession(_body_stage(tmp_path, "skirt"))
    srv = make_server(session, "127.0.0.1", 0)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    browser.get(f"http://127.0.0.1:{srv.server_address[1]}/")
    _wait(lambda: browser.execute_script("return document.body.dataset.ready") == "1", 30)
    yield session, browser
    srv.shutdown()
    srv.server_close()
    session.close()


def _wait(cond, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return
        time.sleep(0.2)
    raise AssertionError("timed out")


def _client(driver, page_points):
    return [
        driver.execute_script("return usdgarmentEditor.pageToClient(...arguments)", *p)
        for p in page_points
    ]


def _draw(driver, page_points):
    """One stroke: pointer down at the first point, through the others, up at the last."""
    pts = _client(driver, page_points)
    actions = ActionBuilder(driver)
    actions.pointer_action.move_to_location(int(round(pts[0][0])), int(round(pts[0][1])))
    actions.pointer_action.pointer_down()
    for x, y in pts[1:]:
        actions.pointer_action.move_to_location(int(round(x)), int(round(y)))
    actions.pointer_action.pointer_up()
    actions.perform()


def _click(driver, element_id):
    driver.find_element(By.ID, element_id).click()


def _kind(driver, kind):
    driver.find_element(By.CSS_SELECTOR, f'input[name="kind"][value="{kind}"]').click()


def _type(driver, element_id, text):
    box = driver.find_element(By.ID, element_id)
    box.send_keys(Keys.CONTROL, "a")
    box.send_keys(str(text) + "\n")


def _rename(driver, name):
    _type(driver, "stroke-name", name)


def _set(driver, element_id, value):
    _type(driver, element_id, value)


def _strokes(driver):
    return driver.execute_script("return usdgarmentEditor.state.strokes")


def _zoom_front(driver, session, lo, hi):
    """Show the world box lo..hi (cm) of the front view."""
    (x0, y1), (x1, y0) = session.sheet.to_page(np.array([lo, hi]), "front")
    driver.execute_script("usdgarmentEditor.setView(...arguments)", x0, y0, x1 - x0, y1 - y0)


def test_the_templates_show(editor, tmp_path):
    session, driver = editor
    shot = tmp_path / "editor.png"  # kept in pytest's tmp folder, to look at
    driver.save_screenshot(str(shot))
    import OpenImageIO as oiio

    img = oiio.ImageBuf(str(shot))
    px = np.asarray(img.get_pixels(oiio.UINT8))[..., :3].astype(int)
    # body-coloured (the template's beige shading) pixels in each half of the canvas
    canvas = driver.find_element(By.ID, "canvas").rect
    beige = (px[..., 0] > px[..., 2] + 15) & (px[..., 0] > 120) & (px[..., 1] > 100)
    y0, y1 = int(canvas["y"]), int(canvas["y"] + canvas["height"])
    x0, xm = int(canvas["x"]), int(canvas["x"] + canvas["width"] / 2)
    left = beige[y0:y1, x0:xm].mean()
    right = beige[y0:y1, xm : int(canvas["x"] + canvas["width"])].mean()
    assert left > 0.03 and right > 0.03, (left, right)
    # the front and back labels of the sheet are there
    src = driver.execute_script("return document.getElementById('template').getAttribute('href')")
    assert src == "/template.svg" and b"BACK view" in session.template_svg


@pytest.mark.slow
def test_draw_move_delete_mirror_and_undo(editor):
    session, driver = editor
    _zoom_front(driver, session, (-40, 60), (40, 120))
    P = session.sheet.to_page(np.array([[5.0, 100.0], [15.0, 90.0], [25.0, 80.0]]), "front")
    _kind(driver, "seam")
    _draw(driver, P.tolist())
    (s,) = _strokes(driver)
    assert s["kind"] == "seam" and s["side"] == "front"
    np.testing.assert_allclose(s["points"][0], P[0], atol=1.5)  # mm: a pixel or so
    np.testing.assert_allclose(s["points"][-1], P[-1], atol=1.5)
    _rename(driver, "cut_left")
    _click(driver, "mirror")
    a, b = _strokes(driver)
    assert b["name"] == "cut_right" and b["kind"] == "seam"
    np.testing.assert_allclose(
        np.array(b["points"])[:, 0], 2 * session.sheet.front_x0 - np.array(a["points"])[:, 0]
    )
    _click(driver, "undo")
    assert len(_strokes(driver)) == 1
    # move the first point
    _click(driver, "mode-move")
    first = np.array(_strokes(driver)[0]["points"][0])
    target = first + [0.0, 40.0]
    _draw(driver, [first.tolist(), (first + [0, 20]).tolist(), target.tolist()])
    moved = np.array(_strokes(driver)[0]["points"][0])
    np.testing.assert_allclose(moved, target, atol=1.5)
    # delete a point
    n = len(_strokes(driver)[0]["points"])
    _click(driver, "mode-delete")
    _draw(driver, [moved.tolist(), moved.tolist()])
    assert len(_strokes(driver)[0]["points"]) == n - 1
    _click(driver, "undo")
    assert len(_strokes(driver)[0]["points"]) == n


def test_a_bad_stroke_gets_its_message_next_to_it(editor, tmp_path):
    session, driver = editor
    _zoom_front(driver, session, (-40, 60), (40, 120))
    P = session.sheet.to_page(np.array([[-20.0, 105.0], [20.0, 105.0], [22.0, 70.0]]), "front")
    _draw(driver, P.tolist())
    _click(driver, "save")
    _wait(lambda: driver.find_elements(By.ID, "note-contour_1"), 10)
    note = driver.find_element(By.ID, "note-contour_1")
    assert "does not close" in note.text and note.is_displayed()
    stroke = driver.find_element(By.ID, "stroke-contour_1").rect
    # the note sits by the stroke (its left edge within the stroke's box, give or take)
    assert stroke["x"] - 20 <= note.rect["x"] <= stroke["x"] + stroke["width"] + 20
    assert read_sketches(session.stage) == []
    driver.save_screenshot(str(tmp_path / "note.png"))  # to look at when it fails


@pytest.mark.slow
def test_draw_a_skirt_save_and_process(editor, tmp_path):
    session, driver = editor
    (ref,) = read_sketches(ROOT / "examples" / "skirt_nodarts" / "skirt_nodarts.usda")
    world = {s.prim.rsplit("/", 1)[1]: s.points for s in ref.strokes}
    _zoom_front(driver, session, (-45, 35), (45, 115))
    page = {k: session.sheet.to_page(v, "front").tolist() for k, v in world.items()}
    _kind(driver, "contour")
    _draw(driver, page["waist"])
    _rename(driver, "waist")
    driver.find_element(By.ID, "stroke-pin").click()
    _draw(driver, page["side_left"])
    _rename(driver, "side_left")
    _click(driver, "mirror")  # side_right
    _draw(driver, page["hem"])
    _rename(driver, "hem")
    _kind(driver, "seam")
    _draw(driver, page["side_seam_left"])
    _rename(driver, "side_seam_left")
    _click(driver, "mirror")
    assert [s["name"] for s in _strokes(driver)] == [
        "waist",
        "side_left",
        "side_right",
        "hem",
        "side_seam_left",
        "side_seam_right",
    ]
    _set(driver, "set-edgeLength", 3)
    _set(driver, "set-iterations", 2)
    _click(driver, "process")
    _wait(lambda: session.status().get("state") in ("done", "failed"), 400)
    _wait(
        lambda: (
            not driver.find_element(By.ID, "result").get_attribute("hidden")
            or session.status()["state"] == "failed"
        ),
        30,
    )
    status = session.status()
    assert status["exit"] == 0, status.get("log")
    (sk,) = read_sketches(session.stage)
    assert sk.name == "skirt" and sk.edge_length == 3.0 and sk.iterations == 2
    kinds = {s.prim.rsplit("/", 1)[1]: (s.kind, s.pin) for s in sk.strokes}
    assert kinds["waist"] == ("contour", True) and kinds["side_seam_right"] == ("seam", False)
    assert [p["name"] for p in status["table"]] == ["front", "back"]
    rows = driver.find_elements(By.CSS_SELECTOR, "#table1 tbody tr")
    assert len(rows) == 2 and "exit 0" in driver.find_element(By.ID, "status").text
    imgs = driver.find_elements(By.CSS_SELECTOR, "#previews img, #patterns img")
    assert len(imgs) == 5
    _wait(
        lambda: all(
            driver.execute_script("return arguments[0].naturalWidth", i) > 0 for i in imgs
        ),
        20,
    )
    driver.save_screenshot(str(tmp_path / "skirt.png"))  # to look at when it fails
