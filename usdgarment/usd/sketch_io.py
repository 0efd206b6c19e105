"""A ``GarmentSketch`` to and from a ``usdgarment.drawing.Drawing`` (Sec. 3's strokes).

Reading goes through ``read_sketches`` (world space, cm, Y up); writing through
``write_sketch``. A new sketch stage has the layout of the bundled examples: ``/Mannequin``
references the body stage by a relative path, ``/Sketches/<name>`` is the GarmentSketch
whose ``garment:body`` targets ``/Mannequin``. Stages are written to a temporary file and
renamed into place, so a failure never leaves a partial stage.
"""

import os
from pathlib import Path

import numpy as np
from pxr import Sdf, Usd, UsdGeom, UsdSkel

from usdgarment._files import replacing
from usdgarment.drawing.drawing import Drawing, DrawnStroke
from usdgarment.errors import InputError
from usdgarment.usd.read_sketch import SKETCH_TYPE, read_sketches
from usdgarment.usd.stage import _stage_file, open_stage
from usdgarment.usd.write_sketch import write_sketch

BODY_PRIM = "/Mannequin"
SKETCHES = "/Sketches"


def read_drawing_of_stage(path: str | Path, sketch: str | None = None) -> Drawing:
    """The strokes and settings of one GarmentSketch of a stage as a ``Drawing``.

    ``sketch``: the sketch's name or prim path; default the stage's first. Stroke names
    are the prims' names (a prim with several curves gives ``name``, ``name_2``, ...).

    Raises ``InputError`` (file, prim): no GarmentSketch, or none of that name, and the
    errors of ``read_sketches``.
    """
    stage = open_stage(path)
    file = _stage_file(stage)
    sketches = read_sketches(stage)
    if not sketches:
        raise InputError("the stage has no GarmentSketch to export", file=file, prim="/")
    chosen = sketches[0]
    if sketch is not None:
        match = [s for s in sketches if sketch in (s.name, s.prim)]
        if not match:
            raise InputError(
                f"no GarmentSketch named {sketch!r} (the stage has "
                f"{', '.join(s.prim for s in sketches)})",
                file=file,
            )
        chosen = match[0]
    used: set[str] = set()
    strokes = []
    for s in chosen.strokes:
        base = s.prim.rsplit("/", 1)[-1]
        name, k = base, 2
        while name in used:
            name, k = f"{base}_{k}", k + 1
        used.add(name)
        strokes.append(DrawnStroke(name, s.kind, s.side, np.asarray(s.points), s.pin, s.prim))
    settings = {
        "fabric": chosen.fabric,
        "iterations": int(chosen.iterations),
        "wrap": chosen.wrap,
        "offset": float(chosen.offset),
        "edgeLength": float(chosen.edge_length),
    }
    return Drawing(chosen.name, tuple(strokes), settings)


def body_root_path(path: str | Path) -> str:
    """The prim path of the first SkelRoot of a body stage (``InputError`` if none)."""
    stage = open_stage(path)
    for prim in stage.Traverse(Usd.TraverseInstanceProxies()):
        if prim.IsA(UsdSkel.Root):
            return str(prim.GetPath())
    raise InputError(
        "the body stage has no SkelRoot (no skinned mannequin to draw over)",
        file=_stage_file(stage),
        prim="/",
    )


def _strokes_of(drawing: Drawing) -> list:
    return [(s.name, s.kind, s.side, np.asarray(s.points), s.pin) for s in drawing.strokes]


def _author(stage: Usd.Stage, path: str, drawing: Drawing, body: str) -> None:
    st = drawing.resolved_settings()
    write_sketch(
        stage,
        path,
        _strokes_of(drawing),
        body=body,
        fabric=str(st["fabric"]),
        iterations=int(st["iterations"]),
        wrap=str(st["wrap"]),
        offset_cm=float(st["offset"]),
        edge_length_cm=float(st["edgeLength"]),
    )


def write_sketch_stage(out: str | Path, drawing: Drawing, *, body_stage: str | Path) -> Path:
    """Write a new stage holding the drawing's sketch over the body of ``body_stage``.

    ``/Mannequin`` references the body stage's first SkelRoot (by a path relative to
    ``out``); the sketch is ``/Sketches/<drawing.name>``; cm, Y up, defaultPrim
    Mannequin.
    """
    out = Path(out)
    body_stage = Path(body_stage)
    root = body_root_path(body_stage)
    body_layer = Sdf.Layer.FindOrOpen(str(body_stage))
    default = body_layer.defaultPrim if body_layer else ""
    rel = os.path.relpath(body_stage.resolve(), out.resolve().parent).replace(os.sep, "/")
    layer = Sdf.Layer.CreateAnonymous(".usda")
    stage = Usd.Stage.Open(layer)
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    stage.DefinePrim(BODY_PRIM)  # first, as in the examples
    UsdGeom.Scope.Define(stage, SKETCHES)
    _author(stage, f"{SKETCHES}/{drawing.name}", drawing, BODY_PRIM)
    del stage  # the reference is authored on the bare layer: composing it here would
    # resolve the relative path against the anonymous layer, not against ``out``
    spec = layer.GetPrimAtPath(BODY_PRIM)
    ref = Sdf.Reference(rel) if root == f"/{default}" else Sdf.Reference(rel, Sdf.Path(root))
    spec.referenceList.Prepend(ref)
    layer.defaultPrim = BODY_PRIM.lstrip("/")
    _export(layer, out)
    return out


def write_sketch_into(stage_path: str | Path, drawing: Drawing) -> Path:
    """Replace (or add) the sketch named ``drawing.name`` in an existing stage's root layer.

    An existing GarmentSketch of that name keeps its prim path and its ``garment:body``
    target; its old strokes are removed. A new one goes to ``/Sketches/<name>``, its body
    the stage's first SkelRoot. Other prims and layers are left as they are; a sketch
    authored (also) in another layer is an ``InputError`` (its strokes there would stay).
    """
    stage_path = Path(stage_path)
    stage = open_stage(stage_path)
    file = _stage_file(stage)
    path, body = f"{SKETCHES}/{drawing.name}", ""
    for prim in stage.Traverse():
        if prim.GetTypeName() == SKETCH_TYPE and prim.GetName() == drawing.name:
            path = str(prim.GetPath())
            rel = prim.GetRelationship("garment:body")
            targets = rel.GetTargets() if rel else []
            body = str(targets[0]) if targets else ""
            break
    if not body:
        for prim in stage.Traverse(Usd.TraverseInstanceProxies()):
            if prim.IsA(UsdSkel.Root):
                body = str(prim.GetPath())
                break
    if not body:
        raise InputError("the stage has no SkelRoot to draw over", file=file, prim="/")
    layer = stage.GetRootLayer()
    if stage.GetPrimAtPath(path):
        # strokes authored in a sublayer or a reference would survive the root layer's
        # edit and mix with the new ones: refuse rather than write a muddled sketch
        stack = stage.GetPrimAtPath(path).GetPrimStack()
        others = sorted({s.layer.identifier for s in stack if s.layer != layer})
        if others:
            raise InputError(
                f"the sketch is also authored in {', '.join(others)}: edit the layer that "
                "holds it (or flatten the stage first)",
                file=file,
                prim=path,
            )
    spec = layer.GetPrimAtPath(path)
    if spec:
        parent = spec.nameParent
        if parent:
            del parent.nameChildren[spec.name]
        else:
            del layer.rootPrims[spec.name]
    parent_path = path.rsplit("/", 1)[0]
    if parent_path and not stage.GetPrimAtPath(parent_path):
        UsdGeom.Scope.Define(stage, parent_path)
    _author(stage, path, drawing, body)
    _export(layer, stage_path)
    return stage_path


def _export(layer: Sdf.Layer, out: Path) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    with replacing(out, f".{out.stem}.", out.suffix or ".usda") as tmp:
        text = layer.ExportToString()
        tmp.write_text(text)


def read_garment_surface(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, list]:
    """``/Garment/Surface`` of a garment.usda written by ``process``, for previews.

    Returns V (n,3) cm, F (m,3) triangles (polygons fan-split), the panel index per
    triangle (-1 outside every ``garmentPanel`` subset) and the panel names.
    """
    stage = open_stage(path)
    file = _stage_file(stage)
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/Garment/Surface"))
    if not mesh:
        raise InputError("no /Garment/Surface mesh", file=file, prim="/Garment/Surface")
    V = np.asarray(mesh.GetPointsAttr().Get(), np.float64).reshape(-1, 3)
    counts = np.asarray(mesh.GetFaceVertexCountsAttr().Get(), np.int64)
    idx = np.asarray(mesh.GetFaceVertexIndicesAttr().Get(), np.int64)
    starts = np.r_[0, np.cumsum(counts)[:-1]]
    tris, owner = [], []
    for f, (s, c) in enumerate(zip(starts, counts, strict=True)):
        for k in range(1, c - 1):
            tris.append((idx[s], idx[s + k], idx[s + k + 1]))
            owner.append(f)
    F = np.array(tris, np.int64).reshape(-1, 3)
    face_panel = np.full(len(counts), -1, np.int64)
    names = []
    for p, subset in enumerate(UsdGeom.Subset.GetGeomSubsets(mesh, familyName="garmentPanel")):
        names.append(subset.GetPrim().GetName())
        face_panel[np.asarray(subset.GetIndicesAttr().Get(), np.int64)] = p
    return V, F, face_panel[np.array(owner, np.int64)], names
