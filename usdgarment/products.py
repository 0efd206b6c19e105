"""What a computed garment yields besides its meshes, before anything is written: the
sewing patterns and the pieces to cut (Sec. 4.4, Fig. 4), the :class:`usdgarment.dress.Dressing`
that poses its folds (Sec. 6) and every pose with its independent penetration check, the
seam lengths of the report, and the settings recorded with the garment. ``usdgarment.output``
writes them; ``usdgarment.api`` and ``usdgarment.approved`` use them.
"""

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from usdgarment.errors import InputError
from usdgarment.geometry import polyline_length, triangle_areas
from usdgarment.patterns import Packing, Pattern, make_pattern, make_pieces, pack
from usdgarment.result import Result

# Options of the posed folds that the command line sets (``--gravity``, ...).
FOLDS_OPTIONS = ("gravity", "sleeve_push", "bend_spread", "exact_pass")


# Options of the pattern files that the command line sets (``--pieces``, ``--hem``,
# ``--paper``, ``--roll``) and their defaults.
PATTERN_OPTIONS = {"pieces": "pairs", "hem": 3.0, "paper": "a4", "roll": None}


# A fold vertex counts as penetrating when it is more than this inside the posed body.
PENETRATION_TOLERANCE_CM = 0.3


def _segment_length(pattern: Pattern, vertices: np.ndarray) -> float:
    return polyline_length(pattern.UV[vertices])


def panel_area(garment, p: int) -> float:
    """3D area of panel ``p``, cm^2 (the denominator of report.json's ``area_ratio``)."""
    return float(triangle_areas(garment.V, garment.F[garment.panel == p]).sum())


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


def posed_folds(
    result: Result,
    patterns: list[Pattern],
    packing: Packing,
    fabric: str | None,
    options: Mapping[str, object],
    *,
    before_posing=None,
) -> tuple[dict, np.ndarray, list[dict]]:
    """The buckling mesh fitted to the patterns (Sec. 6.1) and posed for every pose of the
    mannequin (Sec. 6.2), with the independent penetration check of each pose.

    Returns ``(mesh, points, rows)``: the folds mesh at rest as arrays (``points`` (k,3)
    cm, ``faces`` (m,3), faceVarying ``st`` and ``pattern`` (3m,2), ``panel`` per face),
    the points of every pose (T,k,3) and one report row per pose. ``before_posing``: called
    with the :class:`usdgarment.dress.Dressing` before its first pose (``process`` records
    it there, so that ``bake`` poses this garment again).
    """
    from usdgarment.dress import penetration

    body = result.body
    dressing = dressing_of(result, patterns, fabric, **options)
    if before_posing is not None:
        before_posing(dressing)
    F = dressing.faces
    st = dressing.st(packing)
    rest = dressing.pose(0)
    mesh = {
        "points": rest,
        "faces": F,
        "st": st[F],
        "pattern": dressing.pattern_uv[F],
        "panel": dressing.panel_of_face,
    }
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
