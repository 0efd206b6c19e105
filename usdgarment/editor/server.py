"""``usdgarment edit STAGE``: the sketch editor's local web server (standard library only).

A ``ThreadingHTTPServer`` bound to 127.0.0.1 unless told otherwise. It serves a fixed
table of packaged assets (no request path reaches the filesystem: ``/``, ``/editor.js``,
``/editor.css``, the template sheet made from the stage's body) and a small JSON API:

- ``GET /api/sketch``: the sheet and the sketch (strokes in page mm);
- ``POST /api/save``: validate the page's sketch and write it into the stage;
- ``POST /api/process``: run ``usdgarment process`` on the saved stage;
- ``GET /api/process``: its state, log, Table 1, previews and patterns;
- ``GET /out/<name>``: an output of the last run, by a name that run listed.

POSTs must carry the session's token (``X-Usdgarment-Token``, written into the page) and
a JSON body, so that another web page cannot drive the editor; the Host header must name
the server (no DNS rebinding).
"""

from __future__ import annotations

import json
import logging
import secrets
import sys
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from pathlib import Path

from usdgarment.editor.session import EditSession
from usdgarment.errors import InputError

log = logging.getLogger(__name__)

# request path -> (packaged file under static/, content type)
ASSETS = {
    "/": ("index.html", "text/html; charset=utf-8"),
    "/index.html": ("index.html", "text/html; charset=utf-8"),
    "/editor.js": ("editor.js", "text/javascript; charset=utf-8"),
    "/editor.css": ("editor.css", "text/css; charset=utf-8"),
}
OUTPUT_TYPES = {
    ".png": "image/png",
    ".svg": "image/svg+xml",
    ".json": "application/json",
}
MAX_BODY = 8 * 1024 * 1024


def asset_bytes(name: str) -> bytes:
    """A packaged asset of the editor (``usdgarment/editor/static/<name>``)."""
    return resources.files("usdgarment.editor").joinpath("static", name).read_bytes()


def make_server(
    session: EditSession, host: str = "127.0.0.1", port: int = 8765
) -> ThreadingHTTPServer:
    """The HTTP server of ``session`` (not yet serving); port 0 picks a free one.

    Example
    -------
    >>> import os, tempfile
    >>> from usdgarment.body import capsule_body
    >>> from usdgarment.usd import write_body_stage
    >>> folder = tempfile.TemporaryDirectory()
    >>> stage = os.path.join(folder.name, "body.usda")
    >>> _ = write_body_stage(stage, capsule_body())
    >>> from usdgarment.editor.session import EditSession
    >>> session = EditSession(stage)
    >>> server = make_server(session, port=0)  # port 0: any free one; not serving yet
    >>> server.server_address[0]
    '127.0.0.1'
    >>> server.server_close()
    >>> session.close()
    >>> folder.cleanup()
    """
    token = secrets.token_hex(16)

    class Handler(EditorHandler):
        pass

    Handler.session = session
    Handler.token = token
    server = ThreadingHTTPServer((host, port), Handler)
    server.daemon_threads = True
    Handler.hosts = _allowed_hosts(host, server.server_address[1])
    return server


def _allowed_hosts(host: str, port: int) -> set[str] | None:
    """Host headers to accept: the loopback names on a loopback address; any (None) on
    another address (the user chose to serve the network and its names are not known)."""
    if host in ("127.0.0.1", "localhost", "::1"):
        return {f"{h}:{port}" for h in ("127.0.0.1", "localhost", "[::1]")}
    return None


class EditorHandler(BaseHTTPRequestHandler):
    """Requests of one editor session (the class attributes are set per server)."""

    session: EditSession
    token: str
    hosts: set[str] | None
    server_version = "usdgarment-edit"

    def log_message(self, format, *args):  # noqa: A002  (the base class's name)
        log.debug("%s - %s", self.address_string(), format % args)

    # -- helpers ------------------------------------------------------------------
    def _send(self, status: int, body: bytes, ctype: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        if ctype.startswith("text/html"):
            self.send_header(
                "Content-Security-Policy",
                "default-src 'self'; img-src 'self' data:; style-src 'self' 'unsafe-inline'; "
                "script-src 'self'; connect-src 'self'",
            )
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def _json(self, status: int, data: dict) -> None:
        self._send(status, json.dumps(data).encode("utf-8"), "application/json")

    def _host_ok(self) -> bool:
        if self.hosts is None or self.headers.get("Host", "") in self.hosts:
            return True
        self._json(HTTPStatus.MISDIRECTED_REQUEST, {"error": "unknown Host"})
        return False

    # -- GET ----------------------------------------------------------------------
    def do_GET(self) -> None:  # noqa: N802  (http.server's name)
        if not self._host_ok():
            return
        path = self.path.split("?", 1)[0]
        if path in ASSETS:
            name, ctype = ASSETS[path]
            body = asset_bytes(name)
            if name == "index.html":
                body = body.replace(b"@TOKEN@", self.token.encode("ascii"))
            self._send(HTTPStatus.OK, body, ctype)
        elif path == "/favicon.ico":
            self._send(HTTPStatus.NO_CONTENT, b"", "image/x-icon")
        elif path == "/template.svg":
            self._send(HTTPStatus.OK, self.session.template_svg, "image/svg+xml")
        elif path == "/api/sketch":
            self._json(HTTPStatus.OK, self.session.sketch_json())
        elif path == "/api/process":
            self._json(HTTPStatus.OK, self.session.status())
        elif path.startswith("/out/"):
            file = self.session.output_file(path[len("/out/") :])
            if file is None or not file.is_file():
                self._json(HTTPStatus.NOT_FOUND, {"error": "no such output"})
                return
            self._send(
                HTTPStatus.OK, file.read_bytes(), OUTPUT_TYPES.get(file.suffix, "text/plain")
            )
        else:
            self._json(HTTPStatus.NOT_FOUND, {"error": "not found"})

    do_HEAD = do_GET

    # -- POST ---------------------------------------------------------------------
    def do_POST(self) -> None:  # noqa: N802
        if not self._host_ok():
            return
        if not secrets.compare_digest(self.headers.get("X-Usdgarment-Token", ""), self.token):
            self._json(HTTPStatus.FORBIDDEN, {"error": "missing or wrong session token"})
            return
        if not self.headers.get("Content-Type", "").startswith("application/json"):
            self._json(HTTPStatus.UNSUPPORTED_MEDIA_TYPE, {"error": "send application/json"})
            return
        try:
            size = int(self.headers.get("Content-Length", "0"))
        except ValueError:
            size = -1
        if not 0 <= size <= MAX_BODY:
            self._json(HTTPStatus.REQUEST_ENTITY_TOO_LARGE, {"error": "body too large"})
            return
        try:
            data = json.loads(self.rfile.read(size) or b"{}")
        except (ValueError, UnicodeDecodeError):
            self._json(HTTPStatus.BAD_REQUEST, {"error": "the body is not JSON"})
            return
        path = self.path.split("?", 1)[0]
        try:
            if path == "/api/save":
                self._json(HTTPStatus.OK, self.session.save(data))
            elif path == "/api/process":
                self._json(HTTPStatus.OK, self.session.start_process())
            else:
                self._json(HTTPStatus.NOT_FOUND, {"error": "not found"})
        except InputError as error:
            stroke = error.prim[1:] if error.prim and error.prim.startswith("#") else None
            self._json(
                HTTPStatus.UNPROCESSABLE_ENTITY,
                {"error": error.message, "stroke": stroke, "message": str(error)},
            )


def serve(
    stage: str | Path,
    *,
    host: str = "127.0.0.1",
    port: int = 8765,
    sketch: str | None = None,
    quiet: bool = False,
) -> None:
    """Open ``stage`` in the editor and serve it until interrupted (Ctrl+C).

    Prints the editor's URL on stdout once listening (and, unless ``quiet``, a line on
    stderr); on return the server and the session are closed.

    Parameters
    ----------
    stage : the stage to edit (its body, and its sketch if it has one).
    host, port : the address to listen on (port 0: a free one).
    sketch : the sketch prim to edit when the stage has several.
    quiet : no line on stderr.

    Raises
    ------
    InputError when the stage cannot be opened or the address cannot be listened on.

    Examples
    --------
    ``serve`` blocks until interrupted, so this only shows the refusal of a port another
    socket already listens on (the session it opened is closed again):

    >>> import os, socket, tempfile
    >>> from usdgarment.body import capsule_body
    >>> from usdgarment.usd import write_body_stage
    >>> folder = tempfile.TemporaryDirectory()
    >>> stage = os.path.join(folder.name, "body.usda")
    >>> _ = write_body_stage(stage, capsule_body())
    >>> busy = socket.socket()
    >>> busy.bind(("127.0.0.1", 0))
    >>> busy.listen()
    >>> try:
    ...     serve(stage, port=busy.getsockname()[1], quiet=True)
    ... except InputError as error:
    ...     print(str(error).startswith("cannot listen on 127.0.0.1:"))
    True
    >>> busy.close()
    >>> folder.cleanup()
    """
    session = EditSession(stage, sketch)
    try:
        server = make_server(session, host, port)
    except OSError as error:
        session.close()
        raise InputError(f"cannot listen on {host}:{port}: {error.strerror or error}") from None
    h, p = server.server_address[:2]
    url = f"http://{'[' + h + ']' if ':' in h else h}:{p}/"
    print(url, flush=True)
    if not quiet:
        print(f"usdgarment edit: {stage} at {url} (Ctrl+C to stop)", file=sys.stderr, flush=True)
    try:
        server.serve_forever()
    finally:
        server.server_close()
        session.close()
