"""Everything ``usdgarment process`` writes into OUTDIR (listed in README).

``garment.usda`` (surface with pattern UVs and panel subsets, pattern outlines, folds
mesh, checker material), ``folds.usda`` (folds points per pose), ``scene.usda``
(mannequin + garment + folds), ``patterns/<panel>.svg``, ``patterns/all.pdf`` (the pieces
nested on sheets or a roll) and ``patterns/garment.dxf`` (ASTM D6673 / AAMA),
``textures/checker.png``, ``report.json`` and ``dressing.usdc`` (the posing state of the
garment, referenced by nothing, from which ``bake`` poses it again:
:mod:`usdgarment.usd.dressing`).
"""

import os
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from usdgarment.errors import InputError
from usdgarment.patterns import (
    Pattern,
    pattern_per_corner,
    st_per_corner,
    stretch_per_face,
    write_checker,
    write_dxf,
    write_pdf,
    write_svg,
)
from usdgarment.products import (
    check_patterns,
    folds_settings,
    panel_area,
    patterns_of,
    pieces_of,
    posed_folds,
    recording_of,
    seam_rows,
    settings_of,
)
from usdgarment.progress import Progress
from usdgarment.result import Result, write_report


def write_outputs(
    result: Result,
    outdir: Path,
    *,
    fabric: str | None = None,
    progress: Progress,
    folds: Mapping[str, object] | None = None,
    patterns: Mapping[str, object] | None = None,
) -> dict:
    """Write every output file of ``result`` into ``outdir``; return the report dict.

    ``folds``: options of the posed folds (``FOLDS_OPTIONS``, see
    :class:`usdgarment.dress.Dressing`); the defaults where absent. ``patterns``: options
    of the pattern files (``PATTERN_OPTIONS``).
    """
    from usdgarment.usd.dressing import DRESSING_FILE, write_dressing
    from usdgarment.usd.material import bind_checker_material
    from usdgarment.usd.write_garment import (
        MeshOutput,
        PanelOutput,
        body_placement,
        skel_root_of,
        write_folds,
        write_garment,
        write_scene,
    )

    folds = dict(folds or {})
    pattern_options = check_patterns(patterns or {})
    g = result.garment
    with progress.stage("patterns"):
        patterns, packing = patterns_of(result)
    # The printable files (mostly Python: the nesting, the PDF's sheets) are written on their own
    # thread while the folds are computed (mostly numpy, which lets go of the GIL).
    with ThreadPoolExecutor(1, thread_name_prefix="usdgarment-files") as files:
        written = files.submit(_pattern_files, patterns, outdir, result, fabric, pattern_options)
        with progress.stage("folds", f"{len(result.body.times)} poses"):
            folds_arrays, folds_points, pose_rows = posed_folds(
                result,
                patterns,
                packing,
                fabric,
                folds,
                before_posing=lambda dressing: write_dressing(
                    outdir / DRESSING_FILE, dressing, custom=recording_of(result, fabric, folds)
                ),
            )
        with progress.stage("patterns", "files"):
            pattern_report = written.result()
    folds_times = result.body.times

    with progress.stage("write usd"):
        folds_mesh = MeshOutput(
            folds_arrays["points"],
            folds_arrays["faces"],
            st=folds_arrays["st"],
            pattern=folds_arrays["pattern"],
            extra_uniform={"garmentPanel": folds_arrays["panel"]},
        )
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
        if result.body.file:
            from usdgarment.usd import open_stage

            body_layer = os.path.relpath(result.body.file, outdir.parent / _final_name(outdir))
            body_stage = open_stage(result.body.file)
            skel_root = skel_root_of(body_stage, result.body.prim)
            placement = body_placement(body_stage, skel_root)
        else:  # a body made of arrays: its posed points as a mesh layer of its own (cm, Y up)
            from usdgarment.usd.write_body import write_posed_body

            body_layer, skel_root, placement = "./body.usda", "/Body", None
            write_posed_body(outdir / "body.usda", result.body, prim=skel_root)
        write_scene(
            outdir / "scene.usda",
            body_layer,
            skel_root,
            start=float(np.min(folds_times)),
            end=float(np.max(folds_times)),
            placement=placement,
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
                "area_ratio": round(patterns[p].area / panel_area(g, p), 6),
            }
            for p, name in enumerate(g.panel_names)
        ],
        "seams": seam_rows(result, patterns),
        "patterns": pattern_report,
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


def _pattern_files(
    patterns: list[Pattern], outdir: Path, result: Result, fabric: str | None, options: Mapping
) -> dict:
    """patterns/*.svg, patterns/all.pdf, patterns/garment.dxf and textures/checker.png;
    returns the report's "patterns" entry."""
    import dataclasses

    from usdgarment.patterns import edge_kinds

    (outdir / "patterns").mkdir()
    pieces = pieces_of(result, patterns, fabric, options)
    by_name = {pt.name: pt for pt in patterns}
    for piece in pieces:
        if piece.on_fold:  # the panel's file shows the whole pattern (and the fold line)
            whole = by_name[piece.name]
            pair = len(piece.panels) > 1  # folded along the seam joining its mirror partner
            piece = dataclasses.replace(
                piece,
                pattern=whole,
                kinds=edge_kinds(whole),
                on_fold=False,
                fold=None if pair else piece.fold,
                quantity=2 if pair else piece.quantity,
                mirror=pair,
            )
        write_svg(piece, outdir / "patterns" / f"{piece.name}.svg")
        for other in piece.panels[1:]:  # the mirror partner's file: the same piece
            pt = by_name[other]
            twin = dataclasses.replace(
                piece, pattern=pt, kinds=edge_kinds(pt), panels=(other, piece.name)
            )
            write_svg(twin, outdir / "patterns" / f"{other}.svg")
    try:
        sheets = write_pdf(
            pieces,
            outdir / "patterns" / "all.pdf",
            paper=options["paper"],
            roll_cm=options["roll"],
        )
    except ValueError as error:
        if options["roll"] is None:
            raise
        raise InputError(f"--roll {options['roll']:g}: {error}") from None
    write_dxf(pieces, outdir / "patterns" / "garment.dxf", style=result.sketch.name)
    (outdir / "textures").mkdir()
    write_checker(outdir / "textures" / "checker.png")
    return {
        "pieces": [
            {
                "name": pc.name,
                "panels": list(pc.panels),
                "quantity": pc.quantity,
                "mirror": pc.mirror,
                "on_fold": pc.on_fold,
                "borders": sorted(set(pc.kinds)),
            }
            for pc in pieces
        ],
        "paper": "roll" if options["roll"] is not None else options["paper"],
        "roll_cm": options["roll"],
        "sheets": sheets,
        "hem_cm": options["hem"],
    }


def _final_name(tmp: Path) -> str:
    """OUTDIR's name from the temporary folder's (``.NAME.tmp.XXXX``)."""
    name = tmp.name
    if name.startswith(".") and ".tmp." in name:
        return name[1 : name.index(".tmp.")]
    return name
