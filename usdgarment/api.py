"""The Python API: load a scene, make its garment, pose it, write it.

``usdgarment`` re-exports these names::

    import usdgarment as ug
    scene = ug.load("examples/skirt/skirt.usda")        # body + sketches, cm, Y up
    garment = ug.make_garment(scene, sketch="skirt")   # sketch, develop, flatten; no files
    garment.panels, garment.table1, garment.pattern("front")
    folds = garment.pose(time=3)                       # (k, 3) fold points at a time code
    garment.write("out")                               # the same OUTDIR as `process`

A scene can also be made of arrays: ``ug.Scene(ug.Body.from_arrays(V, F),
(ug.Sketch.from_arrays("skirt", strokes),))``. The stages are those of the paper: the
sketch's rough surface (Sec. 3), the developable approximation (Sec. 4.1-4.3), ABF++
flattening and the distortion figures of Table 1 (Sec. 4.4-4.5), the buckling-mesh folds
posed by the skeleton (Sec. 5, 6).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from usdgarment.errors import InputError
from usdgarment.pipeline import Result, compute, write_result
from usdgarment.progress import Progress
from usdgarment.scene import Scene

__all__ = ["Garment", "Scene", "load", "make_garment", "process"]

# Keywords of make_garment / process that configure the posed folds (Sec. 6.2) and the
# pattern files.
_FOLDS_KEYS = ("gravity", "sleeve_push", "bend_spread", "exact_pass")
_PATTERN_KEYS = ("pieces", "hem", "paper", "roll")


def load(path: str | Path) -> Scene:
    """Read a stage's skinned body and garment sketches (converted to cm, Y up).

    Raises :class:`usdgarment.InputError` (naming the file and prim) for bad input.

    Example
    -------
    >>> import usdgarment as ug
    >>> scene = ug.load(ug.example("skirt"))
    >>> [s.name for s in scene.sketches], scene.body.points.shape
    (['skirt'], (13380, 3))
    """
    from usdgarment.usd import read_scene

    return read_scene(path)


def example(name: str = "skirt") -> Path:
    """Path of a bundled example stage, ``examples/<name>/<name>.usda``.

    Example
    -------
    >>> import usdgarment as ug
    >>> path = ug.example("bra")
    >>> path.name, path.is_file()
    ('bra.usda', True)
    """
    from usdgarment._resources import resource_dir

    path = resource_dir("examples") / name / f"{name}.usda"
    if not path.is_file():
        raise InputError(f"no bundled example {name!r}", file=str(path))
    return path


class Garment:
    """A garment made from one sketch: developable panels, patterns, posable folds.

    Made by :func:`make_garment`; nothing is written until :meth:`write`.

    Attributes
    ----------
    panels : list of the panel names, in the order of the report.
    table1 : one dict per panel: ``name``, ``faces``, ``stretch_before``,
        ``shear_before``, ``stretch_after``, ``shear_after`` (Sec. 4.5, Table 1).
    result : the pipeline's :class:`usdgarment.pipeline.Result` (meshes, metrics, body).

    Example
    -------
    >>> import usdgarment as ug
    >>> g = ug.make_garment(ug.example("bra"), iterations=2)
    >>> [(row["name"], row["faces"]) for row in g.table1]
    [('left_front', 659), ('right_front', 659)]
    >>> UV = g.pattern("left_front")  # (n, 2) cm, true size
    >>> UV.shape[1], bool(g.pattern_faces("left_front").max() < len(UV))
    (2, True)
    >>> g.pose(time=g.times[1]).shape  # the folds' points at that time code, cm
    (1430, 3)
    """

    def __init__(self, result: Result, *, fabric: str | None = None, folds=None, patterns=None):
        self.result = result
        self.fabric = fabric
        self.folds = dict(folds or {})
        self.patterns = dict(patterns or {})
        self._patterns = None
        self._dressing = None

    @property
    def panels(self) -> list[str]:
        return list(self.result.garment.panel_names)

    @property
    def table1(self) -> list[dict]:
        g = self.result.garment
        return [
            {
                "name": name,
                "faces": int(np.count_nonzero(g.panel == p)),
                "stretch_before": self.result.before[p].stretch,
                "shear_before": self.result.before[p].shear,
                "stretch_after": self.result.after[p].stretch,
                "shear_after": self.result.after[p].shear,
            }
            for p, name in enumerate(g.panel_names)
        ]

    @property
    def mesh(self) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
        """The developable garment: ``(V (n,3) cm, F (m,3), panel id per face (m,))``."""
        g = self.result.garment
        return g.V, g.F, g.panel

    def _patterns_and_packing(self):
        if self._patterns is None:
            from usdgarment.products import patterns_of

            self._patterns = patterns_of(self.result)
        return self._patterns

    def pattern(self, name: str) -> NDArray[np.float64]:
        """The sewing pattern of panel ``name``: (n,2) cm, one row per vertex of the panel
        (its faces: :meth:`pattern_faces`), grain along +y, true size (Sec. 4.4)."""
        return self._pattern(name).UV

    def pattern_faces(self, name: str) -> NDArray[np.int64]:
        """The triangles (m,3) of the pattern of panel ``name`` (rows of :meth:`pattern`)."""
        return self._pattern(name).F

    def _pattern(self, name: str):
        patterns, _ = self._patterns_and_packing()
        for pt in patterns:
            if pt.name == name:
                return pt
        raise KeyError(f"no panel {name!r}; panels: {self.panels}")

    @property
    def dressing(self):
        """The :class:`usdgarment.dress.Dressing` that poses the folds (made on first use)."""
        if self._dressing is None:
            from usdgarment.products import dressing_of

            patterns, _ = self._patterns_and_packing()
            self._dressing = dressing_of(self.result, patterns, self.fabric, **self.folds)
        return self._dressing

    @property
    def times(self) -> NDArray[np.float64]:
        """The pose time codes of the body's animation (T,)."""
        return np.asarray(self.result.body.times, dtype=np.float64)

    @property
    def fold_faces(self) -> NDArray[np.int64]:
        """Triangles (m,3) of the folds mesh whose points :meth:`pose` gives."""
        return self.dressing.faces

    def pose(self, time: float) -> NDArray[np.float64]:
        """The garment with folds at the pose of time code ``time``: (k,3) cm (Sec. 6.2).

        ``time`` must be one of :attr:`times`; a frame depends on its own pose only.
        """
        k = np.flatnonzero(np.isclose(self.times, float(time), rtol=0.0, atol=1e-6))
        if len(k) == 0:
            raise KeyError(f"no pose at time {time!r}; time codes: {self.times.tolist()}")
        return self.dressing.pose(int(k[0]))

    def write(self, outdir: str | Path, *, quiet: bool = True) -> dict:
        """Write OUTDIR as ``usdgarment process`` does (garment.usda, folds.usda,
        scene.usda, patterns/, report.json...); return the report dict."""
        return write_result(
            self.result,
            Path(outdir),
            fabric=self.fabric,
            folds=self.folds,
            patterns=self.patterns,
            progress=Progress(quiet=quiet),
        )


def _split_options(options: Mapping[str, object]) -> tuple[dict, dict, dict]:
    """(folds options, pattern options, the rest) of make_garment's / process's keywords."""
    folds = {k: v for k, v in options.items() if k in _FOLDS_KEYS and v is not None}
    patterns = {k: v for k, v in options.items() if k in _PATTERN_KEYS and v is not None}
    rest = {k: v for k, v in options.items() if k not in _FOLDS_KEYS + _PATTERN_KEYS}
    known = {"iterations", "fabric", "voxel", "quiet", "folds", "patterns", "joint_map", "body"}
    unknown = sorted(set(rest) - known)
    if unknown:
        raise TypeError(f"unknown option(s) {unknown}")
    folds.update(rest.pop("folds", None) or {})
    patterns.update(rest.pop("patterns", None) or {})
    return folds, patterns, rest


def make_garment(scene: Scene | str | Path, sketch: str | None = None, **options) -> Garment:
    """Sketch, develop and flatten one garment of ``scene`` (nothing written).

    Parameters
    ----------
    scene : a :class:`Scene` (from :func:`load` or made of arrays) or a stage path.
    sketch : the GarmentSketch's name or prim path (default: the first).
    options : ``iterations`` and ``fabric`` (override the sketch's), ``voxel`` (distance
        field, cm), ``quiet`` (default True: no progress on stderr), and the folds options
        ``gravity``, ``sleeve_push``, ``bend_spread``, ``exact_pass`` (see
        :class:`usdgarment.dress.Dressing`), the pattern files' ``pieces``, ``hem``,
        ``paper``, ``roll`` (as the command line's ``--pieces`` ...), ``joint_map`` (the
        limbs' joints, as ``--joint-map``) and ``body`` (another body, a stage path or a
        :class:`usdgarment.Body`, onto which the sketch is graded, as ``--body``).

    Example
    -------
    >>> import usdgarment as ug
    >>> g = ug.make_garment(ug.load(ug.example("bra")), iterations=2)  # 2: quick, rough
    >>> g.panels
    ['left_front', 'right_front']
    """
    from usdgarment.products import check_folds, check_patterns

    folds, patterns, rest = _split_options(options)
    check_folds(folds)
    check_patterns(patterns)
    path = None
    if not isinstance(scene, Scene):
        path = Path(scene)
        scene = load(path)
    result = compute(
        scene,
        iterations=rest.get("iterations"),
        sketch=sketch,
        fabric=rest.get("fabric"),
        voxel=float(rest.get("voxel", 1.0)),
        progress=Progress(quiet=bool(rest.get("quiet", True))),
        input_path=path,
        joint_map=rest.get("joint_map"),
        body=rest.get("body"),
    )
    return Garment(result, fabric=rest.get("fabric"), folds=folds, patterns=patterns)


def process(input: str | Path | None, outdir: str | Path, **options) -> dict:
    """The whole job in one call, as ``usdgarment process INPUT -o OUTDIR``; the report.

    ``options``: ``iterations``, ``fabric``, ``sketch``, ``quiet`` (default False) and the
    folds options (``gravity``, ``sleeve_push``, ``bend_spread``, ``exact_pass``, or a
    ``folds`` dict of them) and the pattern options (``pieces``, ``hem``, ``paper``,
    ``roll``, or a ``patterns`` dict), ``joint_map`` and ``body`` (as ``--joint-map``,
    ``--body``).

    Example
    -------
    >>> import os, tempfile
    >>> import usdgarment as ug
    >>> with tempfile.TemporaryDirectory() as out:
    ...     report = ug.process(ug.example("bra"), out, iterations=2, quiet=True)
    ...     files = sorted(os.listdir(out))
    >>> print(" ".join(files))
    dressing.usdc folds.usda garment.usda patterns report.json scene.usda textures
    >>> [p["name"] for p in report["panels"]]
    ['left_front', 'right_front']
    """
    from usdgarment.pipeline import process as run_process

    sketch = options.pop("sketch", None)
    folds, patterns, rest = _split_options(options)
    return run_process(
        Path(input) if input is not None else None,
        Path(outdir),
        iterations=rest.get("iterations"),
        fabric=rest.get("fabric"),
        sketch=sketch,
        quiet=bool(rest.get("quiet", False)),
        folds=folds,
        patterns=patterns,
        joint_map=rest.get("joint_map"),
        body=Path(rest["body"]) if rest.get("body") is not None else None,
    )
