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
    Packing,
    Pattern,
    make_pattern,
    make_pieces,
    pack,
    pattern_per_corner,
    st_per_corner,
    stretch_per_face,
    write_checker,
    write_dxf,
    write_pdf,
    write_svg,
)
from usdgarment.pipeline import Result, write_report
from usdgarment.progress import Progress

# Options of the posed folds that the command line sets (``--gravity``, ...).
FOLDS_OPTIONS = ("gravity", "sleeve_push", "bend_spread", "exact_pass")

# Options of the pattern files that the command line sets (``--pieces``, ``--hem``,
# ``--paper``, ``--roll``) and their defaults.
PATTERN_OPTIONS = {"pieces": "pairs", "hem": 3.0, "paper": "a4", "roll": None}

# A fold vertex counts as penetrating when it is more than this inside the posed body.
PENETRATION_TOLERANCE_CM = 0.3


def _segment_length(pattern: Pattern, vertices: np.ndarray) -> float:
    P = pattern.UV[vertices]
    return float(np.linalg.norm(np.diff(P, axis=0), axis=1).sum())


def _area_3d(garment, p: int) -> float:
    """3D area of panel ``p``, cm^2 (the denominator of report.json's ``area_ratio``)."""
    T = garment.V[garment.F[garment.panel == p]]
    return 0.5 * float(
        np.linalg.norm(np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]), axis=1).sum()
    )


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
    patterns: Mapping[str, object] | None = None,
) -> dict:
    """Write every output file of ``result`` into ``outdir``; return the report dict.

    ``folds``: options of the posed folds (``FOLDS_OPTIONS``, see
    :class:`usdgarment.dress.Dressing`); the defaults where absent. ``patterns``: options
    of the pattern files (``PATTERN_OPTIONS``).
    """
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
            folds_mesh, folds_points, pose_rows = _folds(
                result, patterns, packing, fabric, folds, record=outdir
            )
        with progress.stage("patterns", "files"):
            pattern_report = written.result()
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
                "area_ratio": round(patterns[p].area / _area_3d(g, p), 6),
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


def recording_of(result: Result, fabric: str | None, folds: Mapping[str, object]) -> dict:
    """What ``dressing.usdc`` records beside the Dressing (its customLayerData): the
    settings (:func:`settings_of`, each baked frame's custom data), the body's file,
    prim and :func:`body_fingerprint`, and the distance field's voxel (cm)."""
    body = result.body
    return {
        "settings": settings_of(result, fabric, folds),
        "body": {
            "file": str(Path(body.file).resolve()) if body.file else "",
            "prim": body.prim,
            "fingerprint": body_fingerprint(body),
        },
        "voxel": float(result.field.voxel),
    }


def body_fingerprint(body) -> str:
    """SHA-256 (hex) of what a recorded garment was fitted to: the body's rest points,
    triangles, joints, skin weights and bind transforms (not its animation, which a bake
    may change)."""
    import hashlib

    key = hashlib.sha256()
    for name in ("points", "faces", "joint_indices", "joint_weights", "bind_transforms"):
        a = np.ascontiguousarray(getattr(body, name))
        key.update(f"{name}{a.dtype.str}{a.shape}".encode())
        key.update(a.tobytes())
    key.update("\n".join(body.joint_names).encode())
    return key.hexdigest()


def check_patterns(options: Mapping[str, object]) -> dict:
    """The pattern options in effect (``PATTERN_OPTIONS``); InputError for an unknown
    option or a value the pattern writers refuse."""
    from usdgarment.patterns import PAPERS

    unknown = sorted(set(options) - set(PATTERN_OPTIONS))
    if unknown:
        raise InputError(f"unknown pattern option(s) {unknown}; known: {list(PATTERN_OPTIONS)}")
    out = {k: v if options.get(k) is None else options[k] for k, v in PATTERN_OPTIONS.items()}
    if out["pieces"] not in ("pairs", "fold", "all"):
        raise InputError(f"--pieces must be pairs, fold or all, got {out['pieces']!r}")
    hem = float(out["hem"])
    if not (np.isfinite(hem) and 0.0 <= hem <= 20.0):
        raise InputError(f"--hem must be in [0, 20] cm, got {out['hem']}")
    out["hem"] = hem
    if out["paper"] not in PAPERS:
        raise InputError(f"--paper must be one of {sorted(PAPERS)}, got {out['paper']!r}")
    if out["roll"] is not None:
        roll = float(out["roll"])
        if not (np.isfinite(roll) and 30.0 <= roll <= 500.0):
            raise InputError(f"--roll must be a roll width in [30, 500] cm, got {out['roll']}")
        out["roll"] = roll
    return out


def size_of(body) -> str:
    """The body a garment was made for, as a size label: the top prim of the skinned mesh
    and its rest height, e.g. "Mannequin 172 cm"."""
    root = body.prim.strip("/").split("/")[0] or Path(body.file).stem or "body"
    return f"{root} {float(np.ptp(body.points[:, 1])):.0f} cm"


def pieces_of(result: Result, patterns: list[Pattern], fabric: str | None, options: Mapping):
    """The pieces to cut (``usdgarment.patterns.make_pieces``) labelled with the garment's
    name, the body it was made for and the fabric."""
    return make_pieces(
        patterns,
        pieces=str(options["pieces"]),
        allowances={"hem": float(options["hem"])},
        garment=result.sketch.name,
        size=size_of(result.body),
        fabric=fabric or result.sketch.fabric,
    )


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
    *,
    record: Path | None = None,
):
    """The buckling mesh fitted to the patterns (Sec. 6.1) and posed for every pose of the
    mannequin (Sec. 6.2), with the independent penetration check of each pose.

    ``record``: a folder where the Dressing is written (``dressing.usdc``) before its
    first pose, so that ``bake`` poses this garment again."""
    from usdgarment.dress import penetration
    from usdgarment.usd.dressing import DRESSING_FILE, write_dressing
    from usdgarment.usd.write_garment import MeshOutput

    body = result.body
    dressing = dressing_of(result, patterns, fabric, **options)
    if record is not None:
        write_dressing(
            Path(record) / DRESSING_FILE,
            dressing,
            custom=recording_of(result, fabric, options),
        )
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
