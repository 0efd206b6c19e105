"""``usdgarment process``: the whole data flow, from an input stage to OUTDIR.

read -> distance field (Sec. 3) -> sketch (Sec. 3) -> flatten the rough panels (the
"before" columns of Table 1) -> developable approximation (Sec. 4.1-4.3) -> flatten
(ABF++, Sec. 4.4) -> patterns, metrics (Sec. 4.5) -> folds on every pose (Sec. 5, 6) ->
write. Everything is written into a temporary folder beside OUTDIR and moved into place at
the end, so bad input (exit 2) or an internal error never leaves a partial OUTDIR.
"""

import dataclasses
import logging
import os
import shutil
import tempfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from usdgarment._files import make_shareable
from usdgarment._resources import resource_dir
from usdgarment._threads import THREADS, submit
from usdgarment.body import Body, body_frame, cached_distance_field, grade_points
from usdgarment.develop import approximate_with_history
from usdgarment.dress import body_parts
from usdgarment.errors import InputError
from usdgarment.flatten import abf, one_blas_thread
from usdgarment.flatten import true_size as make_true_size
from usdgarment.folds import fabric as fabric_of
from usdgarment.metrics import l2_shear, l2_stretch
from usdgarment.progress import Progress
from usdgarment.result import PanelResult, Result, format_table
from usdgarment.scene import Scene
from usdgarment.sketch import GarmentMesh, Sketch, sketch_garment

log = logging.getLogger(__name__)

DEFAULT_EXAMPLE = "skirt"


def default_input() -> Path:
    """The bundled skirt example (``examples/skirt/skirt.usda``)."""
    return resource_dir("examples") / DEFAULT_EXAMPLE / f"{DEFAULT_EXAMPLE}.usda"


def _sewn(garment: GarmentMesh, panel) -> NDArray[np.int64]:
    """(k,2) local vertex pairs of ``panel``'s edges on a seam or a dart leg."""
    if not garment.seams:
        return np.zeros((0, 2), np.int64)
    n = len(garment.V)
    E = np.sort(np.concatenate([s.edges for s in garment.seams]).astype(np.int64), axis=1)
    F = panel.F
    local = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    g = np.sort(panel.vertices[local], axis=1)
    return local[np.isin(g[:, 0] * n + g[:, 1], E[:, 0] * n + E[:, 1])]


def _flatten_panel(garment: GarmentMesh, grains: list[NDArray], p: int, true_size: bool):
    name = garment.panel_names[p]
    panel = garment.split_panel(p)
    try:
        UV = abf(panel.V, panel.F, direction=grains[p], border_lengths=True, true_area=False)
        stretch = float(l2_stretch(panel.V, panel.F, UV))
        shear = float(l2_shear(panel.V, panel.F, UV))
        if true_size:
            UV = make_true_size(
                panel.V, panel.F, UV, sewn=_sewn(garment, panel), direction=grains[p]
            )
    except ValueError as error:
        failed = InputError(f"panel {name!r} cannot be unfolded: {error}")
        failed.__cause__ = error
        return failed  # raised by the caller, in panel order
    return PanelResult(name, UV, stretch, shear)


def _balanced_groups(sizes: list[int], parts: int) -> list[list[int]]:
    """Indices of ``sizes`` in ``parts`` groups of about equal sums (largest first, each
    to the lightest group; ties to the lower index), each group in increasing order."""
    groups: list[list[int]] = [[] for _ in range(max(1, parts))]
    load = [0] * len(groups)
    for i in sorted(range(len(sizes)), key=lambda i: (-sizes[i], i)):
        g = min(range(len(groups)), key=lambda g: (load[g], g))
        groups[g].append(i)
        load[g] += sizes[i]
    return [sorted(g) for g in groups if g]


def flatten_panels(
    garment: GarmentMesh, grains: list[NDArray], *, true_size: bool
) -> list[PanelResult]:
    """Each panel's seam-true ABF++ unfolding (every border edge at its 3D length), whose
    L2 stretch and shear are Table 1's figures; with ``true_size`` the pattern kept is then
    made true size (``usdgarment.flatten.true_size``: seams and darts at their 3D lengths,
    the area at the 3D area).

    The panels are independent: they are unfolded on up to ``usdgarment._threads.THREADS``
    threads (groups of about equal face counts), each the same bit for bit as alone; the
    first panel that cannot be unfolded, in panel order, raises ``InputError``."""
    sizes = np.bincount(garment.panel, minlength=len(garment.panel_names)).tolist()
    groups = _balanced_groups(sizes, THREADS)

    def run(group):
        return [(p, _flatten_panel(garment, grains, p, true_size)) for p in group]

    # One BLAS thread for the whole stage: the per-call limits inside ``abf`` then
    # nest inside this one, whichever thread leaves its own first.
    with one_blas_thread():
        jobs = [submit(run, g) for g in groups[1:]]
        done = dict(run(groups[0]) if groups else [])
        for job in jobs:
            done.update(job.result())
    out = [done[p] for p in range(len(garment.panel_names))]
    for r in out:
        if isinstance(r, InputError):
            raise r
    return out


def _choose_sketch(sketches, wanted: str | None, file: str) -> Sketch:
    if not sketches:
        raise InputError("the stage holds no GarmentSketch prim", file=file)
    if wanted is None:
        if len(sketches) > 1:
            log.info("%d sketches; processing the first, %s", len(sketches), sketches[0].prim)
        return sketches[0]
    for sk in sketches:
        if wanted in (sk.name, sk.prim):
            return sk
    raise InputError(
        f"no GarmentSketch named {wanted!r} (the stage has {', '.join(s.prim for s in sketches)})",
        file=file,
    )


def grade_sketch(sketch: Sketch, drawn_on: Body, other: Body) -> Sketch:
    """The sketch with every stroke carried from the body it was drawn on to ``other``
    (``usdgarment.body.grade_points``: heights through the landmark heights, across
    relative to the silhouette's edges), each resampled every 2 cm first so that a
    straight stroke between far points follows the body in between.

    Raises
    ------
    InputError
        Either body cannot be measured (naming its file and skeleton).
    """
    frames = []
    for b in (drawn_on, other):
        try:
            frames.append(body_frame(b))
        except ValueError as error:
            raise InputError(
                f"cannot grade onto or from this body: {error}", file=b.file, prim=b.skeleton_prim
            ) from None
    strokes = tuple(
        dataclasses.replace(
            st, points=grade_points(densify(st.points, GRADE_SPACING_CM), frames[0], frames[1])
        )
        for st in sketch.strokes
    )
    return dataclasses.replace(sketch, strokes=strokes)


GRADE_SPACING_CM = 2.0  # strokes are resampled this finely before grading


def densify(P: NDArray[np.float64], spacing: float) -> NDArray[np.float64]:
    """The polyline P (k,2) with points inserted so that no segment is longer than
    ``spacing`` (the original points kept), so that a graded stroke follows the body
    between its drawn points."""
    out = [P[:1]]
    for a, b in zip(P[:-1], P[1:], strict=True):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / spacing)))
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + t * (b - a))
    return np.concatenate(out)


def cache_dir() -> Path | None:
    """Folder of the distance-field cache: ``$USDGARMENT_CACHE`` (``off`` for none), else
    ``$XDG_CACHE_HOME/usdgarment`` or ``~/.cache/usdgarment``."""
    value = os.environ.get("USDGARMENT_CACHE")
    if value is not None:
        return None if value.strip().lower() in ("", "0", "off", "no", "none") else Path(value)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "usdgarment"


def run(
    input_path: Path | None = None,
    *,
    iterations: int | None = None,
    sketch: str | None = None,
    fabric: str | None = None,
    progress: Progress | None = None,
    voxel: float = 1.0,
    joint_map: Mapping[str, str] | None = None,
    body: Path | None = None,
) -> Result:
    """Read ``input_path`` (default: the bundled skirt) and :func:`compute` its garment."""
    from usdgarment.usd import read_scene

    progress = progress or Progress(quiet=True)
    input_path = Path(input_path) if input_path is not None else default_input()
    with progress.stage("read", str(input_path)):
        scene = read_scene(input_path)
    return compute(
        scene,
        iterations=iterations,
        sketch=sketch,
        fabric=fabric,
        progress=progress,
        voxel=voxel,
        input_path=input_path,
        joint_map=joint_map,
        body=body,
    )


def compute(
    scene: Scene,
    *,
    iterations: int | None = None,
    sketch: str | None = None,
    fabric: str | None = None,
    progress: Progress | None = None,
    voxel: float = 1.0,
    input_path: Path | None = None,
    joint_map: Mapping[str, str] | None = None,
    body: Path | Body | None = None,
) -> Result:
    """The developable garment and its patterns for one sketch of ``scene`` (nothing
    written): distance field (Sec. 3), sketch (Sec. 3), the rough panels flattened (Table
    1's "before"), developable approximation (Sec. 4.1-4.3), flattening (Sec. 4.4).

    ``scene`` may come from a stage (:func:`usdgarment.usd.read_scene`) or be made of
    arrays (:class:`usdgarment.scene.Scene`); ``sketch`` names the GarmentSketch (its name
    or prim path; default the first); ``iterations`` and ``fabric`` override the sketch's.
    ``joint_map``: the limbs' joints (``usdgarment.body.JOINT_MAP_KEYS``), overriding the
    sketch's ``garment:jointMap`` and the structure found from the skeleton. ``body``:
    another body (a stage path or a :class:`Body`) to dress instead of the scene's: the
    strokes are graded from the body they were drawn on to it (``grade_sketch``).
    """
    progress = progress or Progress(quiet=True)
    sk = _choose_sketch(scene.sketches, sketch, scene.file)
    graded_onto = ""
    if body is None:
        body = scene.body
    else:
        if not isinstance(body, Body):
            from usdgarment.usd.read_body import read_body

            with progress.stage("read", f"body {body}"):
                body = read_body(body)
        with progress.stage("grade", body.file or "body"):
            sk = grade_sketch(sk, scene.body, body)
        graded_onto = body.file
    n_iter = sk.iterations if iterations is None else iterations
    if n_iter < 0:
        raise InputError(f"--iterations must be >= 0, got {n_iter}", file=scene.file, prim=sk.prim)
    try:
        fabric_of(fabric or sk.fabric)
    except InputError as error:
        raise error.located(file=scene.file, prim=sk.prim) from error
    with progress.stage("distance field", f"{voxel:g} cm voxels"):
        df = cached_distance_field(body.points, body.faces, voxel, cache_dir=cache_dir())
    with progress.stage("sketch", sk.prim):
        try:
            rough = sketch_garment(sk, df, body_points=body.points)
        except InputError as error:
            raise error.located(file=scene.file) from error
    progress.say(
        f"sketch: {len(rough.F)} faces, {len(rough.panel_names)} panels "
        f"({', '.join(rough.panel_names)})"
    )
    parts = body_parts(rough, body, joint_map=joint_map or sk.extra.get("joint_map"))
    part_of = {p: part for part in parts for p in part.panels}
    grains = [part_of[p].axis for p in range(len(rough.panel_names))]
    part_names = [part_of[p].name for p in range(len(rough.panel_names))]
    with progress.stage("flatten rough"):
        before = flatten_panels(rough, grains, true_size=False)
    with progress.stage("develop", f"{n_iter} iterations"):
        V2, history = approximate_with_history(
            rough.V,
            rough.F,
            rough.panel,
            iterations=n_iter,
            pinned=rough.pinned,
            cut_edges=rough.cut_edges(),
            body=df,
            clearance=sk.offset,
        )
    garment = rough.with_points(V2)
    with progress.stage("flatten"):
        after = flatten_panels(garment, grains, true_size=True)
    return Result(
        Path(input_path) if input_path is not None else Path(scene.file or "<memory>"),
        body,
        sk,
        df,
        rough,
        garment,
        history,
        before,
        after,
        grains,
        part_names,
        parts,
        dict(progress.timings),
        graded_onto,
    )


def _atomic_replace(tmp: Path, outdir: Path) -> None:
    old = None
    if outdir.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{outdir.name}.old.", dir=outdir.parent))
        os.replace(outdir, old / outdir.name)
    os.replace(tmp, outdir)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def process(
    input_path: Path | None,
    outdir: Path,
    *,
    iterations: int | None = None,
    fabric: str | None = None,
    sketch: str | None = None,
    quiet: bool = False,
    folds: Mapping[str, object] | None = None,
    patterns: Mapping[str, object] | None = None,
    joint_map: Mapping[str, str] | None = None,
    body: Path | None = None,
) -> dict:
    """Run the whole job and write OUTDIR (see README); return the report.

    ``folds``: options of the posed folds (``usdgarment.products.FOLDS_OPTIONS``);
    ``patterns``: options of the pattern files (``usdgarment.products.PATTERN_OPTIONS``);
    both checked before any work. ``joint_map``, ``body``: as for :func:`compute`.
    """
    from usdgarment.products import check_folds, check_patterns

    folds = dict(folds or {})
    check_folds(folds)
    patterns = dict(patterns or {})
    check_patterns(patterns)
    progress = Progress(quiet=quiet)
    _check_outdir(Path(outdir))
    result = run(
        input_path,
        iterations=iterations,
        sketch=sketch,
        fabric=fabric,
        progress=progress,
        joint_map=joint_map,
        body=body,
    )
    return write_result(
        result, outdir, fabric=fabric, folds=folds, patterns=patterns, progress=progress
    )


def _check_outdir(outdir: Path) -> None:
    if outdir.exists() and not outdir.is_dir():
        raise InputError(f"output {outdir} exists and is not a folder")


def write_result(
    result: Result,
    outdir: Path,
    *,
    fabric: str | None = None,
    folds: Mapping[str, object] | None = None,
    patterns: Mapping[str, object] | None = None,
    progress: Progress | None = None,
) -> dict:
    """Write every output of ``result`` into ``outdir`` through a temporary folder beside
    it, moved into place at the end (never a partial OUTDIR); return the report.

    ``folds`` and ``patterns``: the options of ``process`` (``FOLDS_OPTIONS``,
    ``PATTERN_OPTIONS`` of ``usdgarment.products``)."""
    from usdgarment.output import write_outputs
    from usdgarment.products import check_folds, check_patterns

    folds = dict(folds or {})
    check_folds(folds)
    patterns = dict(patterns or {})
    check_patterns(patterns)
    progress = progress or Progress(quiet=True)
    outdir = Path(outdir)
    _check_outdir(outdir)
    outdir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{outdir.name}.tmp.", dir=outdir.parent))
    make_shareable(tmp)
    try:
        report = write_outputs(
            result, tmp, fabric=fabric, progress=progress, folds=folds, patterns=patterns
        )
        _atomic_replace(tmp, outdir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if not progress.quiet:
        progress.say("Table 1 (L2 stretch / L2 shear of the unfolding of each panel):")
        for line in format_table(report).splitlines():
            progress.say(line)
        progress.say(f"wrote {outdir}")
    return report
