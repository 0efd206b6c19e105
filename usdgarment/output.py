"""Everything ``usdgarment process`` writes into OUTDIR (the contract in DESIGN.md).

``garment.usda`` (surface with pattern UVs and panel subsets, pattern outlines, folds
mesh, checker material), ``folds.usda`` (folds points per pose), ``scene.usda``
(mannequin + garment + folds), ``patterns/<panel>.svg`` and ``patterns/all.pdf``,
``textures/checker.png`` and ``report.json``.
"""

import os
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from usdgarment.errors import InputError
from usdgarment.patterns import (
    Packing,
    Pattern,
    make_pattern,
    pack,
    pattern_per_corner,
    st_per_corner,
    stretch_per_face,
    write_checker,
    write_pdf,
    write_svg,
)
from usdgarment.pipeline import Result, write_report
from usdgarment.progress import Progress

# Options of the posed folds that the command line sets (``--gravity``, ...).
FOLDS_OPTIONS = ("gravity", "sleeve_push", "bend_spread", "exact_pass")

# A fold vertex counts as penetrating when it is more than this inside the posed body.
PENETRATION_TOLERANCE_CM = 0.3


def _segment_length(pattern: Pattern, vertices: np.ndarray) -> float:
    P = pattern.UV[vertices]
    return float(np.linalg.norm(np.diff(P, axis=0), axis=1).sum())


def seam_rows(result: Result, patterns: list[Pattern]) -> list[dict]:
    """One row per seam and dart: its length on each side's pattern, cm.

    A seam sewn between panels a and b (or a tube panel onto itself) lists the lengths of
    its two pattern edges; a dart lists its two legs. Sewing needs them equal.
    """
    rows = []
    for seam in result.garment.seams:
        a, b = seam.panels
        names = result.garment.panel_names
        if seam.kind == "dart":
            legs = {1: 0.0, 2: 0.0}
            for s in patterns[a].segments:
                if s.kind == "dart" and s.name == seam.name:
                    legs[s.leg] += _segment_length(patterns[a], s.vertices)
            lengths = [legs[1], legs[2]]
        else:
            sides = []
            for p, other in ((a, b), (b, a)) if a != b else ((a, a),):
                for s in patterns[p].segments:
                    if s.kind == "seam" and s.name == seam.name and s.other == names[other]:
                        sides.append(_segment_length(patterns[p], s.vertices))
            lengths = sides[:2] if len(sides) >= 2 else sides + [float("nan")] * (2 - len(sides))
        rows.append(
            {
                "name": seam.name,
                "kind": seam.kind,
                "panels": [names[a], names[b]],
                "length_cm": [round(x, 4) for x in lengths],
            }
        )
    return rows


def write_outputs(
    result: Result,
    outdir: Path,
    *,
    fabric: str | None = None,
    progress: Progress,
    folds: Mapping[str, object] | None = None,
) -> dict:
    """Write every output file of ``result`` into ``outdir``; return the report dict.

    ``folds``: options of the posed folds (``FOLDS_OPTIONS``, see
    :class:`usdgarment.dress.Dressing`); the defaults where absent.
    """
    from usdgarment.usd.material import bind_checker_material
    from usdgarment.usd.write_garment import (
        MeshOutput,
        PanelOutput,
        skel_root_of,
        write_folds,
        write_garment,
        write_scene,
    )

    folds = dict(folds or {})
    g = result.garment
    with progress.stage("patterns"):
        patterns, packing = patterns_of(result)
    # The printable files (mostly Python: the PDF's 50-odd tiles) are written on their own
    # thread while the folds are computed (mostly numpy, which lets go of the GIL).
    with ThreadPoolExecutor(1, thread_name_prefix="usdgarment-files") as files:
        written = files.submit(_pattern_files, patterns, outdir)
        with progress.stage("folds", f"{len(result.body.times)} poses"):
            folds_mesh, folds_points, pose_rows = _folds(result, patterns, packing, fabric, folds)
        with progress.stage("patterns", "files"):
            written.result()
    folds_times = result.body.times

    with progress.stage("write usd"):
        panels = []
        for p, pt in enumerate(patterns):
            panels.append(
                PanelOutput(
                    name=pt.name,
                    faces=np.flatnonzero(g.panel == p),
                    outline=pt.outline(0),
                    grain=tuple(float(x) for x in result.grains[p]),
                    body_part=result.body_parts[p],
                    area=pt.area,
                )
            )
        surface = MeshOutput(
            g.V,
            g.F,
            st=st_per_corner(patterns, packing, g),
            pattern=pattern_per_corner(patterns, g),
            stretch=stretch_per_face(patterns, g),
        )
        write_garment(
            outdir / "garment.usda",
            surface,
            panels,
            folds=folds_mesh,
            material=lambda stage: bind_checker_material(stage),
            custom=settings_of(result, fabric, folds),
        )
        write_folds(outdir / "folds.usda", folds_times, folds_points)
        body_layer = os.path.relpath(result.body.file, outdir.parent / _final_name(outdir))
        from usdgarment.usd import open_stage

        skel_root = skel_root_of(open_stage(result.body.file), result.body.prim)
        write_scene(
            outdir / "scene.usda",
            body_layer,
            skel_root,
            start=float(np.min(folds_times)),
            end=float(np.max(folds_times)),
        )

    report = {
        "input": str(result.input),
        "sketch": result.sketch.prim,
        "iterations": len(result.history) - 1,
        "panels": [
            {
                "name": name,
                "faces": int(np.count_nonzero(g.panel == p)),
                "stretch_before": round(result.before[p].stretch, 7),
                "shear_before": float(f"{result.before[p].shear:.4e}"),
                "stretch_after": round(result.after[p].stretch, 7),
                "shear_after": float(f"{result.after[p].shear:.4e}"),
            }
            for p, name in enumerate(g.panel_names)
        ],
        "seams": seam_rows(result, patterns),
        "develop": [
            {
                k: (round(v, 6) if isinstance(v, float) else v)
                for k, v in h.items()
                if k in ("iteration", "angle_defect_rms", "deviation_max", "deviation_rms")
            }
            for h in result.history
        ],
        "folds": folds_settings(folds),
        "poses": pose_rows,
        "timings_s": {k: round(v, 3) for k, v in progress.timings.items()},
    }
    write_report(outdir / "report.json", report)
    return report


def check_folds(options: Mapping[str, object]) -> None:
    """InputError for an unknown folds option or a value ``Dressing`` refuses."""
    from usdgarment.dress import Dressing

    unknown = sorted(set(options) - set(FOLDS_OPTIONS))
    if unknown:
        raise InputError(f"unknown folds option(s) {unknown}; known: {list(FOLDS_OPTIONS)}")
    try:
        Dressing.check_options(**options)
    except ValueError as error:
        raise InputError(f"folds option {error}") from None


def folds_settings(options: Mapping[str, object]) -> dict:
    """Every ``FOLDS_OPTIONS`` value in effect (the given ones, else the defaults), for
    the report and the garment layer's custom data."""
    import inspect

    from usdgarment.dress import Dressing

    params = inspect.signature(Dressing).parameters
    return {name: options.get(name, params[name].default) for name in FOLDS_OPTIONS}


def settings_of(result: Result, fabric: str | None, folds: Mapping[str, object]) -> dict:
    """What made the folds (input stage, sketch prim, developability iterations, fabric,
    the folds options in effect, the other body of ``process --body``): garment.usda's
    custom data (from which ``bake`` of a written scene takes them), and each baked
    frame's, where ``assemble`` checks that all frames agree."""
    settings = {
        "input": str(Path(result.input).resolve()),
        "sketch": result.sketch.prim,
        "iterations": len(result.history) - 1,
        "fabric": fabric or result.sketch.fabric,
        "folds": folds_settings(folds),
    }
    if result.graded_onto:  # process --body: the body the sketch was graded onto
        settings["body"] = str(Path(result.graded_onto).resolve())
    return settings


def _pattern_files(patterns: list[Pattern], outdir: Path) -> None:
    """patterns/*.svg, patterns/all.pdf and textures/checker.png."""
    (outdir / "patterns").mkdir()
    for pt in patterns:
        write_svg(pt, outdir / "patterns" / f"{pt.name}.svg")
    write_pdf(patterns, outdir / "patterns" / "all.pdf")
    (outdir / "textures").mkdir()
    write_checker(outdir / "textures" / "checker.png")


def patterns_of(result: Result) -> tuple[list[Pattern], Packing]:
    """The sewing pattern of every panel (grain vertical, Sec. 6.1) and their packing."""
    g = result.garment
    patterns = [
        make_pattern(g, p, result.after[p].UV, grain=result.grains[p])
        for p in range(len(g.panel_names))
    ]
    return patterns, pack(patterns)


def dressing_of(result: Result, patterns: list[Pattern], fabric: str | None, **options):
    """The buckling meshes fitted to the patterns and bound to the skeleton (Sec. 6);
    ``options``: further ``Dressing`` keywords (``process`` uses the defaults)."""
    from usdgarment.dress import Dressing

    return Dressing(
        result.garment,
        patterns,
        result.body,
        result.field,
        fabric or result.sketch.fabric,
        parts=result.parts or None,
        **options,
    )


def _folds(
    result: Result,
    patterns: list[Pattern],
    packing: Packing,
    fabric: str | None,
    options: Mapping[str, object],
):
    """The buckling mesh fitted to the patterns (Sec. 6.1) and posed for every pose of the
    mannequin (Sec. 6.2), with the independent penetration check of each pose."""
    from usdgarment.dress import penetration
    from usdgarment.usd.write_garment import MeshOutput

    body = result.body
    dressing = dressing_of(result, patterns, fabric, **options)
    F = dressing.faces
    st = dressing.st(packing)
    rest = dressing.pose(0)
    mesh = MeshOutput(
        rest,
        F,
        st=st[F],
        pattern=dressing.pattern_uv[F],
        extra_uniform={"garmentPanel": dressing.panel_of_face},
    )
    points, rows = [], []
    for k, t in enumerate(body.times):
        P = rest if k == 0 else dressing.pose(k)
        points.append(P)
        count, dmin = penetration(
            P, body.posed_points[k], body.faces, eps=PENETRATION_TOLERANCE_CM
        )
        rows.append(
            {
                "time": float(t),
                "name": body.pose_names[k],
                "penetrating_vertices": int(count),
                "min_distance_cm": round(float(dmin), 4),
                "penetration_tolerance_cm": PENETRATION_TOLERANCE_CM,
            }
        )
    return mesh, np.asarray(points), rows


def _final_name(tmp: Path) -> str:
    """OUTDIR's name from the temporary folder's (``.NAME.tmp.XXXX``)."""
    name = tmp.name
    if name.startswith(".") and ".tmp." in name:
        return name[1 : name.index(".tmp.")]
    return name
