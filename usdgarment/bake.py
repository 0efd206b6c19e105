"""``usdgarment bake`` and ``usdgarment assemble``: the approved garment's folds baked per
frame, the way farm caches are stored, then joined into value clips (Sec. 6.2 per pose,
USD value clips).

``bake`` of a ``process`` output (its ``scene.usda``, ``garment.usda``, ``dressing.usdc``
or the OUTDIR itself) poses the garment recorded in ``OUTDIR/dressing.usdc``
(:mod:`usdgarment.usd.dressing`): sketch, develop and flatten are never run again, so
every job of a farm, on any machine, bakes the garment that was approved, whatever became
of the input's strokes since. Only the body is read again from the input stage (its rest
mesh must be the one the garment was fitted to; its animation may have changed), and its
distance field comes from the cache or is rebuilt (a pure function of the body). ``bake``
of a raw input stage still works: it says so on stderr and processes it first.

Each pose time code in the frame range becomes one layer (``folds.0003.usdc``:
/Garment/Folds.points and extent at that time code), written atomically so parallel jobs
can share a folder; the frames of one garment are byte-identical however they are spread
over processes and machines (:mod:`usdgarment.farm`: Dask, OpenCue). ``assemble`` writes a
``folds.usda`` that reads them through template clips; composed over ``garment.usda`` it
gives the same points as the single-pass ``folds.usda`` of ``process``.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from usdgarment.approved import (
    ApprovedGarment,
    garment_of_input,
    load_garment,
    recorded_dressing,
)
from usdgarment.errors import InputError
from usdgarment.progress import Progress

__all__ = [
    "ApprovedGarment",
    "assemble",
    "bake",
    "garment_of_input",
    "load_garment",
    "parse_frames",
    "recorded_dressing",
]

log = logging.getLogger(__name__)


def parse_frames(text: str) -> tuple[float, float]:
    """``"1-24"`` -> (1, 24); ``"5"`` -> (5, 5).

    Example
    -------
    >>> parse_frames("1-24"), parse_frames("5")
    ((1.0, 24.0), (5.0, 5.0))
    """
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
    if not (np.isfinite(a) and np.isfinite(b)):
        raise InputError(f"--frames must be finite, got {text!r}")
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
    workers: int | None = None,
    scheduler: str | None = None,
    chunk: int | None = None,
) -> list[Path]:
    """Bake the folds of every pose time code in ``frames`` into ``outdir``; return the files.

    ``input_path``: a ``process`` output (see :func:`recorded_dressing`): its recorded
    garment is posed; or an input stage (default: the bundled skirt), processed first.
    ``iterations``, ``fabric``, ``sketch``, ``folds``: as for ``process`` (for a process
    output they must agree with what it recorded). ``workers`` / ``scheduler``: spread
    chunks of ``chunk`` frames over an embedded Dask cluster of that many processes / the
    Dask scheduler at that address (:func:`usdgarment.farm.bake_on_dask`); neither: bake
    in this process. The frames are the same bytes either way.

    Returns
    -------
    The frame layers (``folds.0003.usdc``...), in frame order.

    Raises
    ------
    InputError for a bad input, frame range or option, or options that differ from
    those a process output recorded.

    Examples
    --------
    Three frames of a raw input stage (processed first, quickly: 2 iterations):

    >>> import tempfile
    >>> import usdgarment as ug
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     files = bake(ug.example("bra"), Path(tmp), (0, 2), iterations=2, quiet=True)
    ...     names = [f.name for f in files]
    >>> names
    ['folds.0000.usdc', 'folds.0001.usdc', 'folds.0002.usdc']
    """
    progress = Progress(quiet=quiet)
    folds = dict(folds or {})
    if scheduler is not None:
        from usdgarment.farm.dask_bake import scheduler_address

        scheduler = scheduler_address(scheduler)
    if workers is not None and workers < 1:
        raise InputError(f"--workers must be at least 1, got {workers}")
    if chunk is not None and chunk < 1:
        raise InputError(f"--chunk must be at least 1, got {chunk}")
    recorded = None
    if input_path is not None:
        recorded = recorded_dressing(Path(input_path))
    if recorded is not None:
        garment = load_garment(recorded, progress=progress)
        _check_agrees(garment, recorded, iterations, sketch, fabric, folds)
    else:
        shown = input_path if input_path is not None else "the bundled skirt"
        log.warning(
            "%s is an input stage, not a process output: processing it first (sketch, "
            "develop, flatten); bake OUTDIR/scene.usda of usdgarment process to bake an "
            "approved garment",
            shown,
        )
        garment = garment_of_input(
            input_path,
            iterations=iterations,
            sketch=sketch,
            fabric=fabric,
            folds=folds,
            progress=progress,
        )
    indices = garment.frame_indices(frames)
    outdir = Path(outdir)
    if outdir.exists() and not outdir.is_dir():
        raise InputError("the output of bake must be a folder of frames", file=str(outdir))
    if workers is not None or scheduler is not None:
        from usdgarment.farm import bake_on_dask

        source = recorded if recorded is not None else garment
        written = bake_on_dask(
            source,
            garment.times[indices],
            outdir,
            workers=workers,
            scheduler=scheduler,
            chunk=chunk,
            progress=progress,
        )
    else:
        with progress.stage("bake", f"{len(indices)} frames"):
            written = garment.bake(indices, outdir)
    progress.say(f"baked {len(written)} frames into {outdir}")
    return written


def _check_agrees(garment, path, iterations, sketch, fabric, folds) -> None:
    """InputError when options given to ``bake`` of a process output differ from what the
    approved garment was made with (a different garment needs ``process`` again)."""
    s = garment.settings
    wrong = []
    if iterations is not None and iterations != s.get("iterations"):
        wrong.append(f"--iterations {iterations} (recorded {s.get('iterations')})")
    prim = str(s.get("sketch", ""))
    if sketch is not None and sketch not in (prim, prim.rsplit("/", 1)[-1]):
        wrong.append(f"--sketch {sketch} (recorded {prim})")
    if fabric is not None and fabric != s.get("fabric"):
        wrong.append(f"--fabric {fabric} (recorded {s.get('fabric')})")
    recorded_folds = s.get("folds", {})
    for name, value in folds.items():
        if recorded_folds.get(name) != value:
            flag = "--" + name.replace("_", "-")
            wrong.append(f"{flag} {value} (recorded {recorded_folds.get(name)})")
    if wrong:
        raise InputError(
            "the approved garment was made otherwise: " + "; ".join(wrong) + ". Leave these "
            "options out to bake it, or run usdgarment process again with them",
            file=str(path),
        )


def assemble(
    folder: Path,
    out_path: Path | None = None,
    *,
    quiet: bool = False,
    frames: tuple[float, float] | None = None,
) -> Path:
    """Join the per-frame layers of ``folder`` into value clips at ``out_path``
    (default ``folder/folds.usda``). ``frames``: the range that must all be there (every
    whole frame in it; default: those found).

    Returns
    -------
    The clips layer written.

    Raises
    ------
    InputError when ``folder`` holds no frame or misses one of ``frames``.

    Examples
    --------
    >>> import tempfile
    >>> import usdgarment as ug
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = bake(ug.example("bra"), Path(tmp), (0, 2), iterations=2, quiet=True)
    ...     name = assemble(Path(tmp), quiet=True, frames=(0, 2)).name
    ...     try:
    ...         assemble(Path(tmp), quiet=True, frames=(0, 3))
    ...     except InputError as error:
    ...         missing = str(error).startswith("frames 3 are missing")
    >>> name, missing
    ('folds.usda', True)
    """
    from usdgarment.usd.clips import assemble_clips

    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"{folder} is not a folder of baked frames")
    wanted = None
    if frames is not None:
        wanted = list(range(int(np.ceil(frames[0])), int(np.floor(frames[1])) + 1))
        if not wanted:
            raise InputError(f"--frames {frames[0]:g}-{frames[1]:g} holds no whole frame")
    out = assemble_clips(
        folder, Path(out_path) if out_path else folder / "folds.usda", frames=wanted
    )
    Progress(quiet=quiet).say(f"wrote {out}")
    return out
