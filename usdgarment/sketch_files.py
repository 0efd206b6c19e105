"""The drawing commands: ``template``, ``export-svg`` and ``import-svg`` (Sec. 3's sketch).

A thin layer joining the USD reading and writing (``usdgarment.usd``) with the pure SVG
functions (``usdgarment.drawing``): the template sheet of a body, a stage's sketch as an
SVG sheet, and an SVG sheet back to a ``GarmentSketch`` stage.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from usdgarment._files import replacing
from usdgarment.drawing import (
    Drawing,
    Sheet,
    body_pictures,
    drawing_svg,
    read_drawing,
    sheet_for_body,
)
from usdgarment.drawing.png import png_bytes
from usdgarment.drawing.sheet import MM_PER_CM
from usdgarment.errors import InputError

log = logging.getLogger(__name__)

PX_PER_CM = 4.0


def _body(stage: str | Path, body_prim: str | None = None):
    from usdgarment.usd import read_body

    return read_body(stage, body_prim=body_prim)


def _write_text(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with replacing(path, f".{path.stem}.", path.suffix) as tmp:
        tmp.write_text(text, encoding="utf-8")


def _write_bytes(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with replacing(path, f".{path.stem}.", path.suffix) as tmp:
        tmp.write_bytes(data)


def template_png(picture, sheet: Sheet, px_per_cm: float = PX_PER_CM) -> np.ndarray:
    """A view's picture flattened on white with its outline, the axes and 10 cm ticks.

    (h,w,3) uint8; pixel (j, i) of the front view is world X = -x_half + (i + 0.5) /
    px_per_cm, Y = y_hi - (j + 0.5) / px_per_cm (the back view mirrors X).
    """
    rgba = picture.image.astype(np.float64) / 255.0
    a = rgba[..., 3:]
    img = rgba[..., :3] * a + (1.0 - a)
    h, w = img.shape[:2]
    x, y, _, _ = sheet.view_box(picture.side)
    px = px_per_cm / MM_PER_CM
    for loop in picture.outline:
        q = np.rint((loop - (x, y)) * px - 0.5).astype(np.int64)
        ok = (q[:, 0] >= 0) & (q[:, 0] < w) & (q[:, 1] >= 0) & (q[:, 1] < h)
        img[q[ok, 1], q[ok, 0]] = (0.48, 0.42, 0.35)
    x0 = sheet.front_x0 if picture.side == "front" else sheet.back_x0
    i0 = int(np.floor((x0 - x) * px))
    j0 = int(np.floor((sheet.y0 - y) * px))
    grey = (0.55, 0.55, 0.55)
    if 0 <= i0 < w:
        img[::2, i0] = grey  # dotted: X = 0
    if 0 <= j0 < h:
        img[j0, ::2] = grey  # dotted: Y = 0, the floor
        for k in range(-int(w / px_per_cm), int(w / px_per_cm) + 1, 10):
            i = i0 + int(round(k * px_per_cm))
            if 0 <= i < w:
                img[max(j0 - 4, 0) : j0 + 5, i] = grey
    if 0 <= i0 < w:
        for k in range(-int(h / px_per_cm), int(h / px_per_cm) + 1, 10):
            j = j0 - int(round(k * px_per_cm))
            if 0 <= j < h:
                img[j, max(i0 - 4, 0) : i0 + 5] = grey
    return np.round(np.clip(img, 0, 1) * 255).astype(np.uint8)


def sheet_and_pictures(stage: str | Path, body_prim: str | None = None):
    """The sheet and the front and back pictures of the body of a stage."""
    body = _body(stage, body_prim)
    sheet = sheet_for_body(body.points)
    return sheet, body_pictures(body.points, body.faces, sheet, px_per_cm=PX_PER_CM)


def write_template(stage: str | Path, outdir: str | Path) -> list[Path]:
    """``usdgarment template``: OUTDIR/template.svg, front.png and back.png.

    template.svg is the empty drawing sheet (both views, locked template layer, empty
    stroke layers); the PNGs are the views at 4 px per cm (2.5 mm a pixel), each exactly
    one view's rectangle of the sheet.
    """
    outdir = Path(outdir)
    if outdir.exists() and not outdir.is_dir():
        raise InputError(f"output {outdir} exists and is not a folder")
    sheet, pictures = sheet_and_pictures(stage)
    svg = drawing_svg(sheet, None, pictures=pictures, body_file=Path(stage).name)
    paths = [outdir / "template.svg"]
    _write_text(paths[0], svg)
    for pic in pictures:
        p = outdir / f"{pic.side}.png"
        _write_bytes(p, png_bytes(template_png(pic, sheet)))
        paths.append(p)
    return paths


def export_svg(stage: str | Path, out: str | Path, *, sketch: str | None = None) -> Path:
    """``usdgarment export-svg``: a stage's GarmentSketch drawn on its body's sheet."""
    from usdgarment.usd.sketch_io import read_drawing_of_stage

    drawing = read_drawing_of_stage(stage, sketch)
    sheet, pictures = sheet_and_pictures(stage)
    _check_in_view(drawing, sheet, str(stage))
    out = Path(out)
    _write_text(out, drawing_svg(sheet, drawing, pictures=pictures, body_file=Path(stage).name))
    return out


def _check_in_view(drawing: Drawing, sheet: Sheet, file: str) -> None:
    for s in drawing.strokes:
        Q = sheet.to_page(s.points, s.side)
        if not sheet.in_view(Q, s.side).all():
            raise InputError(
                f"the stroke leaves the {s.side} view of the sheet (X within "
                f"+-{sheet.x_half:g} cm, Y {sheet.y_lo:g}..{sheet.y_hi:g} cm)",
                file=file,
                prim=s.source or s.name,
            )


def import_svg(
    svg: str | Path,
    out: str | Path,
    *,
    body: str | Path | None = None,
    name: str | None = None,
    settings: dict | None = None,
    tolerance_cm: float = 0.05,
) -> Path:
    """``usdgarment import-svg``: an SVG sheet to a GarmentSketch stage.

    With ``body`` a new stage ``out`` references that body stage (replacing ``out``);
    without it ``out`` must be an existing stage with a body, and the sketch of that name
    in it is replaced (or added). Nothing is written when the drawing has an error.
    """
    from usdgarment.usd.sketch_io import write_sketch_into, write_sketch_stage

    svg = Path(svg)
    out = Path(out)
    if not svg.is_file():
        raise InputError("no such file", file=str(svg))
    text = svg.read_text(encoding="utf-8", errors="replace")
    body_stage = Path(body) if body is not None else (out if out.is_file() else None)
    if body_stage is None:
        raise InputError(
            f"no body to draw over: pass --body STAGE (the output {out} does not exist yet)",
            file=str(svg),
        )
    if body is not None and out.exists() and out.resolve() == Path(body).resolve():
        raise InputError(
            "the output is the body stage itself: a new sketch stage would replace it; to "
            "add the sketch to that stage, leave out --body",
            file=str(out),
        )
    sheet = sheet_for_body(_body(body_stage).points)
    drawing = read_drawing(
        text, file=str(svg), sheet=sheet, name=name, settings=settings, tolerance_cm=tolerance_cm
    )
    check_fabric(drawing, str(svg))
    if body is not None:
        return write_sketch_stage(out, drawing, body_stage=body_stage)
    return write_sketch_into(out, drawing)


def check_fabric(drawing: Drawing, file: str) -> None:
    """``InputError`` naming ``file`` when the drawing's fabric is not in the library."""
    from usdgarment.folds.fabrics import fabric

    try:
        fabric(str(drawing.resolved_settings()["fabric"]))
    except (InputError, KeyError, ValueError) as error:
        raise InputError(str(getattr(error, "message", error)), file=file) from None
