"""What the sketch editor does, apart from HTTP: load, validate, save and process a sketch.

One ``EditSession`` per ``usdgarment edit STAGE``. It writes only that stage (the sketch
in its root layer, ``usd.sketch_io.write_sketch_into``) and its own output folder (a
temporary folder, removed on ``close``). Strokes travel to and from the page as JSON in
page millimetres of the drawing sheet (``usdgarment.drawing.Sheet``), so the page needs no
geometry of its own.
"""

from __future__ import annotations

import json
import logging
import re
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

import numpy as np

from usdgarment.drawing import Drawing, DrawnStroke, check_drawing, drawing_svg
from usdgarment.drawing.drawing import KINDS, PANEL_RGB, SIDES, SKETCH_DEFAULTS
from usdgarment.drawing.png import png_bytes
from usdgarment.errors import InputError
from usdgarment.sketch_files import check_fabric, sheet_and_pictures

log = logging.getLogger(__name__)

MAX_STROKES = 500
MAX_POINTS = 20000


class EditSession:
    """The stage being edited, its sheet and the last ``process`` run.

    Parameters
    ----------
    stage : path of an existing stage with a skinned body (``InputError`` otherwise).
    sketch : name of the GarmentSketch to edit; default the stage's first, else a new
        one named after the stage's file.

    Example
    -------
    >>> import os, tempfile
    >>> from usdgarment.body import capsule_body
    >>> from usdgarment.usd import write_body_stage
    >>> folder = tempfile.TemporaryDirectory()
    >>> stage = os.path.join(folder.name, "body.usda")
    >>> _ = write_body_stage(stage, capsule_body())
    >>> session = EditSession(stage)  # no sketch yet: a new one named after the file
    >>> session.drawing.name, len(session.drawing.strokes), session.template_svg[:5]
    ('body', 0, b'<?xml')
    >>> session.close()
    >>> folder.cleanup()
    """

    def __init__(self, stage: str | Path, sketch: str | None = None):
        from usdgarment.usd import read_body, read_sketches
        from usdgarment.usd.sketch_io import read_drawing_of_stage

        self.stage = Path(stage).resolve()
        self.body = read_body(self.stage)
        sketches = read_sketches(self.stage)
        if sketches:
            self.drawing = read_drawing_of_stage(self.stage, sketch)
        else:
            name = re.sub(r"\W", "_", sketch or self.stage.stem) or "garment"
            self.drawing = Drawing(name, (), dict(SKETCH_DEFAULTS))
        self.sheet, self.pictures = sheet_and_pictures(self.stage)
        self.template_svg = drawing_svg(
            self.sheet, None, pictures=self.pictures, body_file=self.stage.name
        ).encode("utf-8")
        self.workdir = Path(tempfile.mkdtemp(prefix="usdgarment-edit-"))
        self.outdir = self.workdir / "out"
        self._lock = threading.Lock()
        self._run: dict = {"state": "idle"}
        self._files: dict[str, Path] = {}
        self._proc: subprocess.Popen | None = None

    # -- the sketch ---------------------------------------------------------------
    def sketch_json(self) -> dict:
        """The sheet's numbers and the sketch's strokes (page mm) and settings."""
        s = self.sheet
        return {
            "stage": str(self.stage),
            "sheet": {
                **s.as_dict(),
                "width": s.width,
                "height": s.height,
                "front_x0": s.front_x0,
                "back_x0": s.back_x0,
                "y0": s.y0,
                "views": {side: list(s.view_box(side)) for side in SIDES},
            },
            "name": self.drawing.name,
            "settings": {
                k: float(f"{v:.7g}") if isinstance(v, float) else v  # float32 noise off
                for k, v in self.drawing.resolved_settings().items()
            },
            "strokes": [
                {
                    "name": st.name,
                    "kind": st.kind,
                    "side": st.side,
                    "pin": bool(st.pin),
                    "points": np.round(s.to_page(st.points, st.side), 6).tolist(),
                }
                for st in self.drawing.strokes
            ],
        }

    def drawing_from_json(self, data: dict) -> Drawing:
        """A page's JSON sketch as a ``Drawing`` (world cm); ``InputError`` naming the
        stroke (``#name``) for anything malformed or outside its view."""
        file = str(self.stage)
        if not isinstance(data, dict) or not isinstance(data.get("strokes"), list):
            raise InputError("the page sent no strokes", file=file)
        strokes = data["strokes"]
        if not strokes:
            raise InputError("nothing to save: draw the garment's contour first", file=file)
        if len(strokes) > MAX_STROKES:
            raise InputError(f"more than {MAX_STROKES} strokes", file=file)
        name = _prim_name(str(data.get("name") or self.drawing.name))
        settings = _settings(data.get("settings") or {}, file)
        out, used = [], set()
        for k, st in enumerate(strokes):
            sname = _prim_name(str(st.get("name") or f"stroke_{k + 1}"))
            base, j = sname, 2
            while sname in used:
                sname, j = f"{base}_{j}", j + 1
            used.add(sname)
            kind, side = st.get("kind"), st.get("side")
            if kind not in KINDS or side not in SIDES:
                raise InputError(
                    f"kind {kind!r} / side {side!r}: use one of {KINDS} and {SIDES}",
                    file=file,
                    prim=f"#{sname}",
                )
            try:
                Q = np.asarray(st.get("points"), dtype=np.float64)
            except (TypeError, ValueError):
                Q = np.zeros((0, 2))
            if Q.ndim != 2 or Q.shape[1] != 2 or len(Q) < 2 or len(Q) > MAX_POINTS:
                raise InputError("a stroke needs at least two points", file=file, prim=f"#{sname}")
            if not np.isfinite(Q).all():
                raise InputError("the stroke has non-finite points", file=file, prim=f"#{sname}")
            bad = ~self.sheet.in_view(Q, side)
            if bad.any():
                raise InputError(
                    f"the stroke leaves the {side} view: keep every point inside the view's frame",
                    file=file,
                    prim=f"#{sname}",
                )
            P = self.sheet.to_world(Q, side)
            out.append(DrawnStroke(sname, kind, side, P, bool(st.get("pin"))))
        drawing = Drawing(name, tuple(out), settings)
        check_fabric(drawing, file)
        check_drawing(drawing, file=file)
        return drawing

    def save(self, data: dict) -> dict:
        """Validate the page's sketch and write it into the stage."""
        from usdgarment.usd.sketch_io import write_sketch_into

        drawing = self.drawing_from_json(data)
        with self._lock:
            if self._run.get("state") == "running":
                raise InputError("process is running: save when it has finished")
            write_sketch_into(self.stage, drawing)
            self.drawing = drawing
        return {"ok": True, "saved": str(self.stage), "strokes": len(drawing.strokes)}

    # -- process ------------------------------------------------------------------
    def start_process(self) -> dict:
        """Run ``usdgarment process STAGE -o <workdir>/out`` in a subprocess (a thread
        waits for it); the stage on disk is what runs, so save first."""
        with self._lock:
            if self._run.get("state") == "running":
                return self.status()
            self._run = {"state": "running", "log": []}
            self._files = {}
        threading.Thread(target=self._process, name="usdgarment-edit-process", daemon=True).start()
        return self.status()

    def _process(self) -> None:
        cmd = [
            sys.executable,
            "-m",
            "usdgarment.cli",
            "process",
            str(self.stage),
            "-o",
            str(self.outdir),
        ]
        proc = subprocess.Popen(
            cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1
        )
        with self._lock:
            self._proc = proc
        lines: list[str] = []
        for line in proc.stdout or ():
            lines.append(line.rstrip("\n"))
            with self._lock:
                self._run["log"] = lines[-200:]
        code = proc.wait()
        result: dict = {"state": "done" if code == 0 else "failed", "exit": code}
        result["log"] = lines[-200:]
        if code == 0:
            try:
                result.update(self._outputs())
            except Exception as error:  # a preview failing must not lose the run
                log.warning("previews failed: %s", error)
                result["previews_error"] = str(error)
        else:
            result["error"] = self._error_of(lines)
        with self._lock:
            self._run = result
            self._proc = None

    def _error_of(self, lines: list[str]) -> dict:
        text = next((x for x in reversed(lines) if x.startswith("usdgarment: ")), "")
        text = text or (lines[-1] if lines else "process failed")
        stroke = None
        m = re.search(r"/Sketches/" + re.escape(self.drawing.name) + r"/(\w+)", text)
        if m:
            stroke = m.group(1)
        return {"message": text, "stroke": stroke}

    def _outputs(self) -> dict:
        from usdgarment.preview import render
        from usdgarment.usd.sketch_io import read_garment_surface

        report = json.loads((self.outdir / "report.json").read_text())
        files = {"report.json": self.outdir / "report.json"}
        V, F, panel, names = read_garment_surface(self.outdir / "garment.usda")
        colour = PANEL_RGB[np.maximum(panel, 0) % len(PANEL_RGB)]
        body = (self.body.points, self.body.faces, (0.8, 0.8, 0.8))
        lo = np.minimum(V.min(axis=0), self.body.points.min(axis=0))
        hi = np.maximum(V.max(axis=0), self.body.points.max(axis=0))
        for view in ("front", "side", "back"):
            img = render([body, (V, F, colour)], view=view, size=(360, 540), bounds=(lo, hi))
            path = self.workdir / f"preview_{view}.png"
            path.write_bytes(png_bytes(img))
            files[path.name] = path
        patterns = []
        for p in report["panels"]:
            svg = self.outdir / "patterns" / f"{p['name']}.svg"
            if svg.is_file():
                files[f"patterns/{svg.name}"] = svg
                patterns.append(f"patterns/{svg.name}")
        with self._lock:
            self._files = files
        return {
            "table": report["panels"],
            "previews": [f"preview_{v}.png" for v in ("front", "side", "back")],
            "patterns": patterns,
            "outdir": str(self.outdir),
        }

    def status(self) -> dict:
        with self._lock:
            return json.loads(json.dumps(self._run))

    def output_file(self, name: str) -> Path | None:
        """The path of an output the last run listed (None for any other name)."""
        with self._lock:
            return self._files.get(name)

    def close(self) -> None:
        """Stop a running ``process`` (the editor's own child) and remove the outputs."""
        with self._lock:
            proc = self._proc
        if proc is not None and proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
        shutil.rmtree(self.workdir, ignore_errors=True)


def _prim_name(name: str) -> str:
    name = re.sub(r"[^A-Za-z0-9_]", "_", name)[:64]
    return name if name and not name[0].isdigit() else f"s_{name}"


def _settings(values: dict, file: str) -> dict:
    out = dict(SKETCH_DEFAULTS)
    kinds = {"fabric": str, "iterations": int, "wrap": str, "offset": float, "edgeLength": float}
    for key, kind in kinds.items():
        if key in values and values[key] not in (None, ""):
            try:
                out[key] = kind(values[key])
            except (TypeError, ValueError):
                raise InputError(
                    f"{key} {values[key]!r} is not a {kind.__name__}", file=file
                ) from None
    if out["wrap"] not in ("both", "front"):
        raise InputError(f"wrap must be both or front, got {out['wrap']!r}", file=file)
    if out["iterations"] < 0 or out["offset"] < 0 or not out["edgeLength"] > 0:
        raise InputError("iterations and offset must be >= 0, edge length > 0", file=file)
    return out
