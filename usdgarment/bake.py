"""``usdgarment bake`` and ``usdgarment assemble``: folds baked per frame, the way farm
caches are stored, then joined into value clips (Sec. 6.2 per pose, USD value clips).

``bake`` takes an input stage, or the ``scene.usda`` (or ``garment.usda``) of a
``process`` run, whose input and settings it then uses (recorded in the garment's custom
data), so a farm bakes the scene that was approved. It runs the garment stages once, then
writes one layer per pose time code in the frame range (``folds.0003.usdc``:
/Garment/Folds.points and extent at that time code), each written atomically so parallel
jobs can share a folder. ``assemble`` writes a ``folds.usda``
that reads them through template clips; composed over ``garment.usda`` it gives the same
points as the single-pass ``folds.usda`` of ``process``.
"""

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from usdgarment._files import replacing
from usdgarment.errors import InputError
from usdgarment.progress import Progress


def parse_frames(text: str) -> tuple[float, float]:
    """``"1-24"`` -> (1, 24); ``"5"`` -> (5, 5)."""
    parts = text.split("-")
    try:
        if len(parts) == 1:
            a = b = float(parts[0])
        elif len(parts) == 2:
            a, b = float(parts[0]), float(parts[1])
        else:
            raise ValueError(text)
    except ValueError:
        raise InputError(f"--frames must look like 1-24 or 5, got {text!r}") from None
    if b < a:
        raise InputError(f"--frames {text}: the end comes before the start")
    return a, b


def bake(
    input_path: Path | None,
    outdir: Path,
    frames: tuple[float, float],
    *,
    iterations: int | None = None,
    fabric: str | None = None,
    sketch: str | None = None,
    quiet: bool = False,
    folds: Mapping[str, object] | None = None,
) -> list[Path]:
    """Bake the folds of every pose time code in ``frames`` into ``outdir``; return the files.

    ``folds``: the folds options (as for ``process``, whose folds these frames then equal).
    """
    from usdgarment.output import check_folds, dressing_of, patterns_of, settings_of
    from usdgarment.pipeline import run
    from usdgarment.usd.clips import FRAME_FILE
    from usdgarment.usd.write_garment import write_folds

    folds = dict(folds or {})
    body = None
    if input_path is not None:
        body = _graded_body(Path(input_path))
        input_path, iterations, sketch, fabric, folds = _from_scene(
            Path(input_path), iterations, sketch, fabric, folds
        )
    check_folds(folds)
    progress = Progress(quiet=quiet)
    result = run(
        input_path,
        iterations=iterations,
        sketch=sketch,
        fabric=fabric,
        progress=progress,
        body=body,
    )
    times = result.body.times
    chosen = np.flatnonzero((times >= frames[0]) & (times <= frames[1]))
    if len(chosen) == 0:
        raise InputError(
            f"no pose time code of the mannequin lies in {frames[0]:g}-{frames[1]:g} "
            f"(it has {', '.join(f'{t:g}' for t in times)})",
            file=result.body.file,
            prim=result.body.skeleton_prim,
        )
    bad = [float(times[k]) for k in chosen if float(times[k]) != round(float(times[k]))]
    if bad:
        raise InputError(f"time codes {bad} are not whole frames", file=result.body.file)
    with progress.stage("patterns"):
        patterns, _ = patterns_of(result)
    with progress.stage("folds setup"):
        dressing = dressing_of(result, patterns, fabric, **folds)
    settings = settings_of(result, fabric, folds)
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    written = []
    with progress.stage("bake", f"{len(chosen)} frames"):
        for k in chosen:
            t = float(times[k])
            path = outdir / FRAME_FILE.format(int(round(t)))
            with replacing(path, f".{path.stem}.", path.suffix) as tmp:
                write_folds(tmp, np.array([t]), dressing.pose(int(k))[None], custom=settings)
            written.append(path)
    progress.say(f"baked {len(written)} frames into {outdir}")
    return written


def _graded_body(path: Path) -> Path | None:
    """The other body a ``process --body`` scene was graded onto (None for any other)."""
    from usdgarment.usd import read_garment_settings

    settings = read_garment_settings(path) if path.is_file() else None
    body = (settings or {}).get("body")
    if body and not Path(body).is_file():
        raise InputError(f"its body stage {body} is gone", file=str(path))
    return Path(body) if body else None


def _from_scene(path, iterations, sketch, fabric, folds):
    """For a ``scene.usda`` (or ``garment.usda``) written by ``process``: its input stage
    and the settings that made it (what is given on the command line wins), so the baked
    frames are that scene's folds. Any other stage is returned as it is."""
    from usdgarment.usd import read_garment_settings

    settings = read_garment_settings(path) if path.is_file() else None
    if settings is None:
        return path, iterations, sketch, fabric, folds
    source = settings.get("input")
    if not source:
        raise InputError(
            "this garment was written without the path of its input stage; bake the input",
            file=str(path),
        )
    if not Path(source).is_file():
        raise InputError(f"its input stage {source} is gone", file=str(path))
    return (
        Path(source),
        settings["iterations"] if iterations is None else iterations,
        settings["sketch"] if sketch is None else sketch,
        settings["fabric"] if fabric is None else fabric,
        {**settings.get("folds", {}), **folds},
    )


def assemble(folder: Path, out_path: Path | None = None, *, quiet: bool = False) -> Path:
    """Join the per-frame layers of ``folder`` into value clips at ``out_path``
    (default ``folder/folds.usda``)."""
    from usdgarment.usd.clips import assemble_clips

    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"{folder} is not a folder of baked frames")
    out = assemble_clips(folder, Path(out_path) if out_path else folder / "folds.usda")
    Progress(quiet=quiet).say(f"wrote {out}")
    return out
