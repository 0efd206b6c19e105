"""Reading ``GarmentSketch`` prims and their strokes into ``Sketch`` objects (Sec. 3)."""

import logging
from pathlib import Path

import numpy as np
from pxr import Usd, UsdGeom

from usdgarment.body.skeleton import parse_joint_map
from usdgarment.errors import InputError
from usdgarment.sketch.strokes import STROKE_KINDS, STROKE_SIDES, Sketch, Stroke
from usdgarment.usd.convert import _stage_to_cm
from usdgarment.usd.stage import _as_stage, _stage_file

log = logging.getLogger(__name__)

# Geometry is read at its default value, or at its first time sample when it has only those
# (what Get(EarliestTime) resolves to).
_FIRST = Usd.TimeCode.EarliestTime()

SKETCH_TYPE = "GarmentSketch"
STROKE_API = "GarmentStrokeAPI"
WRAPS = ("both", "front")

# Fallbacks of schemas/schema.usda, used when an attribute is neither authored nor known
# to the schema registry (a stage read before the schema was registered).
_SKETCH_DEFAULTS = {
    "garment:fabric": "cotton",
    "garment:iterations": 3,
    "garment:wrap": "both",
    "garment:offset": 0.5,
    "garment:edgeLength": 2.0,
}
_STROKE_DEFAULTS = {
    "garment:stroke:kind": "contour",
    "garment:stroke:side": "front",
    "garment:stroke:pin": False,
}


def _get(prim: Usd.Prim, name: str, defaults: dict):
    attr = prim.GetAttribute(name)
    value = attr.Get() if attr else None
    return defaults[name] if value is None else value


def _read_strokes(
    sketch: Usd.Prim, xf_cache: UsdGeom.XformCache, C: np.ndarray, file: str
) -> list[Stroke]:
    strokes: list[Stroke] = []
    it = iter(Usd.PrimRange(sketch))
    next(it)  # the sketch itself
    for prim in it:
        if prim.GetTypeName() == SKETCH_TYPE:
            it.PruneChildren()  # a nested sketch owns its own strokes
            continue
        if not prim.IsA(UsdGeom.BasisCurves):
            continue
        path = str(prim.GetPath())
        # the type info keeps API names even when the schema registry does not know them
        if STROKE_API not in prim.GetPrimTypeInfo().GetAppliedAPISchemas():
            raise InputError(
                f"a BasisCurves under a {SKETCH_TYPE} must have {STROKE_API} applied "
                '(apiSchemas = ["GarmentStrokeAPI"])',
                file=file,
                prim=path,
            )
        kind = str(_get(prim, "garment:stroke:kind", _STROKE_DEFAULTS))
        side = str(_get(prim, "garment:stroke:side", _STROKE_DEFAULTS))
        pin = bool(_get(prim, "garment:stroke:pin", _STROKE_DEFAULTS))
        if kind not in STROKE_KINDS:
            raise InputError(
                f"unknown garment:stroke:kind {kind!r} (allowed: {', '.join(STROKE_KINDS)})",
                file=file,
                prim=path,
            )
        if side not in STROKE_SIDES:
            raise InputError(
                f"unknown garment:stroke:side {side!r} (allowed: {', '.join(STROKE_SIDES)})",
                file=file,
                prim=path,
            )
        curves = UsdGeom.BasisCurves(prim)
        if curves.GetTypeAttr().Get() != UsdGeom.Tokens.linear:
            log.warning("%s: stroke is not a linear curve; its control points are used", path)
        pts_vt = curves.GetPointsAttr().Get(_FIRST)
        pts = np.asarray(pts_vt if pts_vt is not None else [], np.float64).reshape(-1, 3)
        counts_vt = curves.GetCurveVertexCountsAttr().Get(_FIRST)
        counts = np.asarray(counts_vt if counts_vt is not None else [len(pts)], np.int64)
        if len(pts) < 2:
            raise InputError(
                f"a stroke needs at least 2 points, it has {len(pts)}", file=file, prim=path
            )
        if counts.sum() != len(pts) or np.any(counts < 0):
            raise InputError(
                f"curveVertexCounts sum to {counts.sum()} but the curve has {len(pts)} points",
                file=file,
                prim=path,
            )
        if not np.all(np.isfinite(pts)):
            raise InputError("stroke points hold NaN or inf", file=file, prim=path)
        l2w = np.array(xf_cache.GetLocalToWorldTransform(prim), np.float64)
        M = l2w @ C
        world = pts @ M[:3, :3] + M[3, :3]
        for piece in np.split(world, np.cumsum(counts)[:-1]):
            if len(piece) < 2:
                raise InputError(
                    f"a stroke needs at least 2 points, one curve has {len(piece)}",
                    file=file,
                    prim=path,
                )
            strokes.append(
                Stroke(prim=path, kind=kind, side=side, points=piece[:, :2].copy(), pin=pin)
            )
    return strokes


def read_sketches(stage_or_path: "str | Path | Usd.Stage") -> list[Sketch]:
    """Read every ``GarmentSketch`` prim of a stage, in namespace order.

    A sketch's strokes are the BasisCurves prims below it (children, or deeper under
    Xform groups), in namespace order; each must have ``GarmentStrokeAPI`` applied. Each
    curve of a BasisCurves prim (one entry of ``curveVertexCounts``) is one stroke; all of
    them share the prim's kind, side and pin, and its path in messages. Stroke points are
    taken to world space (the prims' local-to-world), converted to cm, Y up, and their
    (x, y) is the 2D polyline in the view plane (Sec. 3: the front view looks along -Z).

    Parameters
    ----------
    stage_or_path : an open stage or the path of one.

    Returns
    -------
    list[Sketch]
        ``offset`` and ``edge_length`` converted from stage units to cm; ``body`` is the
        first target of ``garment:body`` ("" when not authored); ``extra["joint_map"]``
        the optional ``garment:jointMap`` (a string: JSON naming the limbs' joints, see
        ``usdgarment.body.skeleton``).

    Raises
    ------
    InputError
        Naming the file and prim: a sketch with no strokes, a stroke without
        GarmentStrokeAPI, an unknown kind, side or wrap, a stroke with fewer than 2
        points or NaN points, a non-positive edge length, a negative offset or iteration
        count.

    Example
    -------
    >>> import usdgarment as ug
    >>> [(s.prim, len(s.strokes)) for s in read_sketches(ug.example("skirt"))]
    [('/Sketches/skirt', 10)]
    """
    stage = _as_stage(stage_or_path)
    file = _stage_file(stage)
    C, _, scale = _stage_to_cm(stage)
    xf_cache = UsdGeom.XformCache(_FIRST)
    sketches: list[Sketch] = []
    for prim in stage.Traverse():
        if prim.GetTypeName() != SKETCH_TYPE:
            continue
        path = str(prim.GetPath())
        strokes = _read_strokes(prim, xf_cache, C, file)
        if not strokes:
            raise InputError(
                "the GarmentSketch has no strokes (BasisCurves with GarmentStrokeAPI below it)",
                file=file,
                prim=path,
            )
        wrap = str(_get(prim, "garment:wrap", _SKETCH_DEFAULTS))
        if wrap not in WRAPS:
            raise InputError(
                f"unknown garment:wrap {wrap!r} (allowed: {', '.join(WRAPS)})",
                file=file,
                prim=path,
            )
        iterations = int(_get(prim, "garment:iterations", _SKETCH_DEFAULTS))
        offset = float(_get(prim, "garment:offset", _SKETCH_DEFAULTS)) * scale
        edge = float(_get(prim, "garment:edgeLength", _SKETCH_DEFAULTS)) * scale
        if iterations < 0:
            raise InputError(
                f"garment:iterations must be >= 0, got {iterations}", file=file, prim=path
            )
        if not np.isfinite(offset) or offset < 0:
            raise InputError(
                f"garment:offset must be >= 0, got {offset:g} cm", file=file, prim=path
            )
        if not np.isfinite(edge) or edge <= 0:
            raise InputError(
                f"garment:edgeLength must be > 0, got {edge:g} cm", file=file, prim=path
            )
        rel = prim.GetRelationship("garment:body")
        targets = rel.GetTargets() if rel else []
        extra = {}
        attr = prim.GetAttribute("garment:jointMap")
        if attr and attr.HasAuthoredValue():
            try:
                extra["joint_map"] = parse_joint_map(str(attr.Get()))
            except ValueError as error:
                raise InputError(f"garment:jointMap: {error}", file=file, prim=path) from None
        sketches.append(
            Sketch(
                prim=path,
                file=file,
                name=prim.GetName(),
                strokes=tuple(strokes),
                fabric=str(_get(prim, "garment:fabric", _SKETCH_DEFAULTS)),
                iterations=iterations,
                wrap=wrap,
                offset=offset,
                edge_length=edge,
                body=str(targets[0]) if targets else "",
                extra=extra,
            )
        )
    return sketches
