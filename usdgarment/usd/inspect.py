"""The text of ``usdgarment inspect``: what an input stage holds."""

from collections import Counter
from pathlib import Path

import numpy as np
from pxr import UsdGeom

from usdgarment.body.measurements import measure_body
from usdgarment.usd.read_body import read_body
from usdgarment.usd.read_sketch import read_sketches
from usdgarment.usd.scene import garment_settings_of
from usdgarment.usd.stage import _stage_file, open_stage


def _measurement_line(body) -> str:
    try:
        m = measure_body(body)
    except ValueError as error:
        return f"  measurements: none ({error})"
    return (
        f"  measurements (ISO 8559-1, rest pose): chest {m.chest:.1f} cm at y {m.chest_y:.1f}, "
        f"waist {m.waist:.1f} cm at y {m.waist_y:.1f}, hips {m.hips:.1f} cm at y {m.hips_y:.1f}"
    )


def describe_stage(path: str | Path) -> str:
    """Describe the body and the garment sketches of a stage, as plain text.

    Lists the stage's units and up axis; the body (mesh and skeleton prims, points,
    triangles, joints, height in cm, the chest, waist and hip girths at the ISO 8559-1
    landmarks (``usdgarment.body.measure_body``), each pose by name and time code with its largest
    displacement from rest); for a scene or garment written by ``process``, what made it
    (input, sketch, iterations, fabric, folds options); every sketch with its attributes
    and each stroke's kind, side, pin and point count.

    Raises
    ------
    InputError
        As ``read_body`` and ``read_sketches`` (bad input names the file and prim).

    Example
    -------
    >>> import usdgarment as ug
    >>> print(describe_stage(ug.example("skirt")))  # doctest: +ELLIPSIS
    stage: .../skirt.usda (metersPerUnit 0.01, upAxis Y; shown in cm, Y up)
    body: /Mannequin/Body (skeleton /Mannequin/Skeleton)
      points: 13380
    ...
    """
    stage = open_stage(path)
    sketches = read_sketches(stage)
    targets = [s.body for s in sketches if s.body]
    body = read_body(stage, body_prim=targets[0] if targets else None)
    up = UsdGeom.GetStageUpAxis(stage)
    mpu = UsdGeom.GetStageMetersPerUnit(stage)
    lines = [
        f"stage: {_stage_file(stage)} (metersPerUnit {mpu:g}, upAxis {up}; shown in cm, Y up)",
        f"body: {body.prim} (skeleton {body.skeleton_prim})",
        f"  points: {len(body.points)}",
        f"  faces: {len(body.faces)} triangles",
        f"  joints: {len(body.joint_names)}",
        f"  influences per point: {body.joint_indices.shape[1]}",
        f"  height: {body.height:.1f} cm",
        _measurement_line(body),
        f"  poses: {len(body.times)}",
    ]
    for t, name, posed in zip(body.times, body.pose_names, body.posed_points, strict=True):
        move = float(np.linalg.norm(posed - body.points, axis=1).max())
        lines.append(f"    {name} @ time {t:g} (max displacement {move:.1f} cm)")
    settings = None if sketches else garment_settings_of(stage)
    if settings:
        folds = ", ".join(f"{k} {v}" for k, v in sorted(settings.get("folds", {}).items()))
        made = {k: settings.get(k, "?") for k in ("input", "sketch", "iterations", "fabric")}
        lines.append(
            f"garment: written by usdgarment process from {made['input']} (sketch "
            f"{made['sketch']}, iterations {made['iterations']}, fabric {made['fabric']}; "
            f"folds {folds or '?'})"
        )
    lines.append(f"sketches: {len(sketches)}")
    for s in sketches:
        kinds = Counter(st.kind for st in s.strokes)
        lines.append(
            f"  {s.name} ({s.prim}): fabric {s.fabric}, iterations {s.iterations}, wrap "
            f"{s.wrap}, offset {s.offset:g} cm, edge length {s.edge_length:g} cm, body "
            f"{s.body or '(first SkelRoot)'}; {len(s.strokes)} strokes ("
            + ", ".join(f"{kinds[k]} {k}" for k in sorted(kinds))
            + ")"
        )
        for st in s.strokes:
            pin = ", pinned" if st.pin else ""
            lines.append(f"    {st.prim}: {st.kind}, {st.side}{pin}, {len(st.points)} points")
    return "\n".join(lines)
