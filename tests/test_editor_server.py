"""The editor's HTTP server: a fixed asset table, the token and Host checks, the JSON API."""

import http.client
import json
import re
import threading
from pathlib import Path

import pytest

from usdgarment.editor import EditSession, make_server
from usdgarment.editor.server import ASSETS, asset_bytes

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def server(tmp_path_factory, test_body_stage):
    path = tmp_path_factory.mktemp("edit") / "dress.usda"
    path.write_text(
        '#usda 1.0\n(\n    metersPerUnit = 0.01\n    upAxis = "Y"\n)\n\n'
        f'def "Mannequin" (\n    prepend references = @{test_body_stage}@\n)\n{{\n}}\n'
    )
    session = EditSession(path)
    srv = make_server(session, "127.0.0.1", 0)
    thread = threading.Thread(target=srv.serve_forever, daemon=True)
    thread.start()
    yield srv
    srv.shutdown()
    srv.server_close()
    session.close()


def _request(srv, method, path, body=None, headers=None):
    port = srv.server_address[1]
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    h = {"Host": f"127.0.0.1:{port}"}
    h.update(headers or {})
    conn.request(method, path, body=body, headers=h)
    r = conn.getresponse()
    data = r.read()
    conn.close()
    return r.status, r.getheader("Content-Type"), data


def _token(srv):
    _, _, page = _request(srv, "GET", "/")
    return re.search(rb'name="usdgarment-token" content="([0-9a-f]+)"', page).group(1).decode()


def test_every_asset_is_packaged_and_served_with_its_type(server):
    for path, (name, ctype) in ASSETS.items():
        status, got, body = _request(server, "GET", path)
        assert status == 200 and got == ctype
        assert len(body) > 100 and (name == "index.html" or body == asset_bytes(name))
    status, ctype, body = _request(server, "GET", "/template.svg")
    assert status == 200 and ctype == "image/svg+xml" and b"front contour" in body


@pytest.mark.parametrize(
    "path",
    [
        "/../pyproject.toml",
        "/static/editor.js",
        "/etc/passwd",
        "/out/../dress.usda",
        "/%2e%2e/dress.usda",
        "/out/report.json",
    ],
)
def test_no_other_path_reaches_the_filesystem(server, path):
    status, _, _ = _request(server, "GET", path)
    assert status == 404


def test_the_page_has_no_remote_reference():
    for name in ("index.html", "editor.js", "editor.css"):
        text = asset_bytes(name).decode()
        assert not re.search(r"(https?:)?//[a-z]", text.replace("http://www.w3.org", "")), name


def test_posts_need_the_token_and_json(server):
    body = json.dumps({"strokes": []})
    status, _, _ = _request(
        server, "POST", "/api/save", body, {"Content-Type": "application/json"}
    )
    assert status == 403
    token = _token(server)
    status, _, _ = _request(
        server,
        "POST",
        "/api/save",
        body,
        {"Content-Type": "text/plain", "X-Usdgarment-Token": token},
    )
    assert status == 415
    status, _, data = _request(
        server,
        "POST",
        "/api/save",
        body,
        {"Content-Type": "application/json", "X-Usdgarment-Token": token},
    )
    assert status == 422 and "nothing to save" in json.loads(data)["error"]


def test_a_foreign_host_header_is_refused(server):
    status, _, _ = _request(server, "GET", "/api/sketch", headers={"Host": "evil.example:80"})
    assert status == 421


def test_bad_input_names_the_stroke(server):
    token = _token(server)
    _, _, raw = _request(server, "GET", "/api/sketch")
    sheet = json.loads(raw)["sheet"]
    x, y = sheet["front_x0"], sheet["y0"] - 1000
    stroke = {
        "name": "hem",
        "kind": "contour",
        "side": "front",
        "points": [[x, y], [x + 100, y], [x + 100, y + 100]],
    }
    status, _, data = _request(
        server,
        "POST",
        "/api/save",
        json.dumps({"strokes": [stroke]}),
        {"Content-Type": "application/json", "X-Usdgarment-Token": token},
    )
    reply = json.loads(data)
    assert status == 422 and reply["stroke"] == "hem" and "does not close" in reply["error"]


def test_edit_on_a_stage_without_a_body_is_exit_2(tmp_path, capsys):
    from usdgarment.cli import main

    assert main(["edit", str(tmp_path / "nope.usda"), "--port", "0", "-q"]) == 2
    assert "nope.usda" in capsys.readouterr().err
    bare = tmp_path / "bare.usda"
    bare.write_text('#usda 1.0\n\ndef Xform "World"\n{\n}\n')
    assert main(["edit", str(bare), "--port", "0", "-q"]) == 2
    assert "SkelRoot" in capsys.readouterr().err
