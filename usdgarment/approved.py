"""The approved garment: the Dressing that ``process`` recorded, read back ready to pose
(Sec. 6.2 per pose), or made from a raw input stage as ``process`` makes it.

What every bake job needs and nothing of the sketch: :func:`load_garment` reads the
garment recorded in ``OUTDIR/dressing.usdc`` (:mod:`usdgarment.usd.dressing`) and the body
again from its input stage (checked against the recorded fingerprint);
:class:`ApprovedGarment` poses frames and writes one layer each. ``usdgarment bake``
(:mod:`usdgarment.bake`) and the farm engines (:mod:`usdgarment.farm`) both use it, so the
arrows run from the data to its users: this module imports neither.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from usdgarment._files import replacing
from usdgarment.errors import InputError
from usdgarment.progress import Progress

__all__ = ["ApprovedGarment", "garment_of_input", "load_garment", "recorded_dressing"]

log = logging.getLogger(__name__)


@dataclass(eq=False)
class ApprovedGarment:
    """A garment ready to pose: what every bake job needs, and nothing of the sketch.

    Attributes
    ----------
    dressing : the :class:`usdgarment.dress.Dressing` (its body and distance field set).
    settings : what made it (input, sketch, iterations, fabric, folds options): each
        baked frame's ``customLayerData["usdgarment"]``.
    source : the file it was read from (a dressing layer, or the input it was made from).
    changed_code : the usdgarment modules whose source changed since the dressing layer
        was written (:func:`usdgarment.usd.dressing.changed_code`); empty when none did.

    Examples
    --------
    The frames of a range are the indices of the mannequin's pose time codes in it
    (here a stand-in dressing whose body has time codes 0 to 9):

    >>> from types import SimpleNamespace as NS
    >>> body = NS(times=np.arange(10.0), file="body.usda", skeleton_prim="/Body/Skel")
    >>> garment = ApprovedGarment(NS(body=body), {}, "dressing.usdc")
    >>> garment.frame_indices((2, 4)).tolist(), len(garment.times)
    ([2, 3, 4], 10)
    >>> garment.frame_indices((20, 24))
    Traceback (most recent call last):
    ...
    usdgarment.errors.InputError: ...no pose time code of the mannequin lies in 20-24...
    """

    dressing: object
    settings: dict
    source: str
    changed_code: tuple[str, ...] = ()

    @property
    def times(self) -> np.ndarray:
        """(T,) the mannequin's pose time codes."""
        return self.dressing.body.times

    def frame_indices(self, frames: tuple[float, float]) -> np.ndarray:
        """Indices of the pose time codes in ``frames`` (inclusive); InputError when there
        is none or one is not a whole frame."""
        body = self.dressing.body
        times = body.times
        chosen = np.flatnonzero((times >= frames[0]) & (times <= frames[1]))
        if len(chosen) == 0:
            raise InputError(
                f"no pose time code of the mannequin lies in {frames[0]:g}-{frames[1]:g} "
                f"(it has {_ranges(times)})",
                file=body.file,
                prim=body.skeleton_prim,
            )
        bad = [float(times[k]) for k in chosen if float(times[k]) != round(float(times[k]))]
        if bad:
            raise InputError(f"time codes {bad} are not whole frames", file=body.file)
        return chosen

    def bake(self, indices, outdir: Path) -> list[Path]:
        """Pose ``indices`` and write one frame layer each into ``outdir`` (atomically:
        a reader never sees a partial frame); return the files in order."""
        from usdgarment.usd.clips import FRAME_FILE
        from usdgarment.usd.write_garment import write_folds

        outdir = Path(outdir)
        outdir.mkdir(parents=True, exist_ok=True)
        written = []
        for k in indices:
            t = float(self.times[k])
            path = outdir / FRAME_FILE.format(int(round(t)))
            try:
                points = self.dressing.pose(int(k))
            except (AttributeError, TypeError, KeyError) as error:
                if not self.changed_code:
                    raise
                raise InputError(
                    f"the recorded garment cannot be posed by this usdgarment "
                    f"({type(error).__name__}: {error}); it was written by other code of "
                    f"{', '.join(self.changed_code)}: run usdgarment process again",
                    file=self.source,
                ) from error
            with replacing(path, f".{path.stem}.", path.suffix) as tmp:
                write_folds(tmp, np.array([t]), points[None], custom=self.settings)
            written.append(path)
        return written


def recorded_dressing(path: Path) -> Path | None:
    """The ``dressing.usdc`` of a ``process`` output named by ``path`` (its OUTDIR,
    ``scene.usda``, ``garment.usda`` or the dressing layer itself); None for any other
    stage (an input). InputError for a process output whose dressing layer is missing.

    Example
    -------
    >>> import usdgarment as ug
    >>> recorded_dressing(ug.example("skirt")) is None  # an input stage: nothing recorded
    True
    """
    from usdgarment.usd import read_garment_settings
    from usdgarment.usd.dressing import DRESSING_FILE

    path = Path(path)
    if path.is_dir():
        if (path / DRESSING_FILE).is_file():
            return path / DRESSING_FILE
        raise InputError(f"no {DRESSING_FILE} in this folder (not a process OUTDIR)", file=path)
    if path.name == DRESSING_FILE:
        return path
    if not path.is_file():
        raise InputError("no such file", file=str(path))
    if read_garment_settings(path) is None:
        return None
    dressing = path.parent / DRESSING_FILE
    if not dressing.is_file():
        raise InputError(
            f"this garment has no {DRESSING_FILE} beside it (written before garments were "
            "recorded, or moved without it); run usdgarment process again",
            file=str(path),
        )
    return dressing


def load_garment(path: Path, *, progress: Progress | None = None) -> ApprovedGarment:
    """The approved garment recorded by ``process`` (see :func:`recorded_dressing`):
    the Dressing read from its layer, the body read again from the input stage (checked
    against the recorded fingerprint), the distance field from the cache or rebuilt.

    Raises
    ------
    InputError
        No recorded garment, its input stage gone, or a mannequin whose rest mesh is no
        longer the one the garment was fitted to.

    Examples
    --------
    The garment ``process`` approved, read back and posed for two frames (one layer
    each), without running sketch, develop or flatten again:

    >>> import tempfile
    >>> import usdgarment as ug
    >>> with tempfile.TemporaryDirectory() as out:
    ...     _ = ug.process(ug.example("bra"), out, iterations=2, quiet=True)
    ...     garment = load_garment(Path(out) / "scene.usda")
    ...     names = [f.name for f in garment.bake([0, 1], Path(out) / "frames")]
    >>> Path(garment.source).name, garment.settings["iterations"], garment.changed_code
    ('dressing.usdc', 2, ())
    >>> names
    ['folds.0000.usdc', 'folds.0001.usdc']
    """
    from usdgarment.body import cached_distance_field
    from usdgarment.pipeline import cache_dir
    from usdgarment.products import body_fingerprint
    from usdgarment.usd import open_stage, read_body
    from usdgarment.usd.dressing import changed_code, read_dressing, read_dressing_info

    progress = progress or Progress(quiet=True)
    dressing_path = recorded_dressing(Path(path))
    if dressing_path is None:
        raise InputError(
            "no approved garment recorded here (an input stage); run usdgarment process "
            "INPUT -o OUTDIR and bake OUTDIR/scene.usda",
            file=str(path),
        )
    info = read_dressing_info(dressing_path)
    settings, recorded = info.get("settings", {}), info.get("body", {})
    # the body the garment was fitted to: the input's, or the one process --body graded
    # the sketch onto
    source = recorded.get("file") or settings.get("input", "")
    if not source or not Path(source).is_file():
        raise InputError(
            f"the stage of the body the garment was fitted to ({source or 'not recorded'}) "
            "is gone; its mannequin is needed to pose the garment",
            file=str(dressing_path),
        )
    with progress.stage("read", f"mannequin of {source}"):
        body = read_body(open_stage(source), body_prim=recorded.get("prim") or None)
    if body_fingerprint(body) != recorded.get("fingerprint"):
        raise InputError(
            f"the mannequin {body.prim} is no longer the one the garment was fitted to (its "
            "rest points, triangles or skin weights changed); run usdgarment process again",
            file=source,
            prim=body.prim,
        )
    voxel = float(info.get("voxel", 1.0))
    with progress.stage("distance field", f"{voxel:g} cm voxels"):
        field = cached_distance_field(body.points, body.faces, voxel, cache_dir=cache_dir())
    changed = tuple(changed_code(info))
    if changed:
        log.warning(
            "%s was written by other code of %s than this usdgarment's; posing it as "
            "recorded (process again if posing fails or the folds look wrong)",
            dressing_path,
            ", ".join(changed),
        )
    with progress.stage("garment", str(dressing_path)):
        dressing = read_dressing(dressing_path, body=body, field=field)
    return ApprovedGarment(dressing, settings, str(dressing_path), changed)


def garment_of_input(
    input_path: Path | None,
    *,
    iterations: int | None = None,
    sketch: str | None = None,
    fabric: str | None = None,
    folds: Mapping[str, object] | None = None,
    progress: Progress | None = None,
) -> ApprovedGarment:
    """Run sketch, develop and flatten on a raw input stage and set up its Dressing, as
    ``process`` does (what ``bake INPUT`` poses).

    Parameters
    ----------
    input_path : the input stage (None: the bundled skirt).
    iterations, sketch, fabric, folds : as for ``process``.
    progress : where the stages are reported (default: quiet).

    Returns
    -------
    :class:`ApprovedGarment` whose ``source`` is the input stage.

    Raises
    ------
    InputError for a bad input stage or option.

    Examples
    --------
    >>> import usdgarment as ug
    >>> garment = garment_of_input(ug.example("bra"), iterations=2)
    >>> Path(garment.source).name, len(garment.times), garment.dressing.pose(0).shape[1]
    ('bra.usda', 10, 3)
    """
    from usdgarment.pipeline import run
    from usdgarment.products import check_folds, dressing_of, patterns_of, settings_of

    progress = progress or Progress(quiet=True)
    folds = dict(folds or {})
    check_folds(folds)
    result = run(
        input_path, iterations=iterations, sketch=sketch, fabric=fabric, progress=progress
    )
    with progress.stage("patterns"):
        patterns, _ = patterns_of(result)
    with progress.stage("folds setup"):
        dressing = dressing_of(result, patterns, fabric, **folds)
    return ApprovedGarment(
        dressing, settings_of(result, fabric, folds), str(Path(result.input).resolve())
    )


def _ranges(times) -> str:
    """Time codes as short ranges: ``0-9`` or ``0, 2, 5``."""
    t = [float(x) for x in times]
    if len(t) > 2 and all(b - a == 1.0 for a, b in zip(t, t[1:], strict=False)):
        return f"{t[0]:g}-{t[-1]:g}"
    return ", ".join(f"{x:g}" for x in t)
