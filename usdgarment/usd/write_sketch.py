"""Authoring a ``GarmentSketch`` with its strokes (for examples and tests)."""

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike
from pxr import Gf, Sdf, Usd, UsdGeom, Vt

from usdgarment.sketch.strokes import STROKE_KINDS, STROKE_SIDES
from usdgarment.usd.convert import _stage_to_cm


def write_sketch(
    stage: Usd.Stage,
    path: str,
    strokes: Sequence[tuple[str, str, str, ArrayLike] | tuple[str, str, str, ArrayLike, bool]],
    *,
    body: str | None = None,
    fabric: str = "cotton",
    iterations: int = 3,
    wrap: str = "both",
    offset_cm: float = 0.5,
    edge_length_cm: float = 2.0,
) -> Usd.Prim:
    """Define a ``GarmentSketch`` prim at ``path`` with one BasisCurves per stroke.

    Parameters
    ----------
    stage : the stage to author into (its metersPerUnit and upAxis are honoured).
    path : prim path of the sketch, e.g. ``"/Sketches/skirt"``.
    strokes : ``(name, kind, side, points[, pin])`` per stroke; ``points`` (k,2) cm in
        the view plane (world x, y; z = 0) or (k,3) cm, Y up.
    body : prim path for ``garment:body`` (SkelRoot or body Mesh), or None.
    fabric, iterations, wrap : the sketch's attributes (schema ``GarmentSketch``).
    offset_cm, edge_length_cm : minimum offset and target edge length in cm (written in
        stage units).

    Returns
    -------
    Usd.Prim
        The sketch prim.

    Example
    -------
    >>> import numpy as np
    >>> from pxr import Usd, UsdGeom
    >>> from usdgarment.usd import read_sketches
    >>> stage = Usd.Stage.CreateInMemory()
    >>> UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    True
    >>> corners = np.array([[-20.0, 90], [20, 90], [15, 110], [-15, 110]])  # cm
    >>> names = ["hem", "side_r", "waist", "side_l"]
    >>> strokes = [(n, "contour", "front", corners[[i, (i + 1) % 4]]) for i, n in enumerate(names)]
    >>> _ = write_sketch(stage, "/Sketches/skirt", strokes)
    >>> [(s.prim, len(s.strokes)) for s in read_sketches(stage)]
    [('/Sketches/skirt', 4)]
    """
    C, Ci, scale = _stage_to_cm(stage)
    sketch = stage.DefinePrim(path, "GarmentSketch")
    sketch.CreateAttribute(
        "garment:fabric", Sdf.ValueTypeNames.String, False, Sdf.VariabilityUniform
    ).Set(fabric)
    sketch.CreateAttribute(
        "garment:iterations", Sdf.ValueTypeNames.Int, False, Sdf.VariabilityUniform
    ).Set(int(iterations))
    sketch.CreateAttribute(
        "garment:wrap", Sdf.ValueTypeNames.Token, False, Sdf.VariabilityUniform
    ).Set(wrap)
    sketch.CreateAttribute(
        "garment:offset", Sdf.ValueTypeNames.Float, False, Sdf.VariabilityUniform
    ).Set(float(offset_cm) / scale)
    sketch.CreateAttribute(
        "garment:edgeLength", Sdf.ValueTypeNames.Float, False, Sdf.VariabilityUniform
    ).Set(float(edge_length_cm) / scale)
    if body:
        sketch.CreateRelationship("garment:body", False).SetTargets([Sdf.Path(body)])
    for stroke in strokes:
        name, kind, side, points = stroke[:4]
        pin = bool(stroke[4]) if len(stroke) > 4 else False
        if kind not in STROKE_KINDS or side not in STROKE_SIDES:
            raise ValueError(f"stroke {name!r}: kind {kind!r} / side {side!r} not allowed")
        p = np.asarray(points, np.float64)
        if p.ndim != 2 or p.shape[1] not in (2, 3):
            raise ValueError(f"stroke {name!r}: points must be (k,2) or (k,3), got {p.shape}")
        if p.shape[1] == 2:
            p = np.c_[p, np.zeros(len(p))]
        p = p @ Ci[:3, :3] + Ci[3, :3]
        curves = UsdGeom.BasisCurves.Define(stage, f"{path}/{name}")
        curves.CreateTypeAttr(UsdGeom.Tokens.linear)
        curves.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(p.astype(np.float32)))
        curves.CreateCurveVertexCountsAttr(Vt.IntArray([len(p)]))
        curves.CreateWidthsAttr(Vt.FloatArray([0.3 / scale]))
        curves.SetWidthsInterpolation(UsdGeom.Tokens.constant)
        lo, hi = p.min(axis=0), p.max(axis=0)
        curves.CreateExtentAttr(
            Vt.Vec3fArray([Gf.Vec3f(*map(float, lo)), Gf.Vec3f(*map(float, hi))])
        )
        prim = curves.GetPrim()
        prim.ApplyAPI("GarmentStrokeAPI")
        prim.CreateAttribute(
            "garment:stroke:kind", Sdf.ValueTypeNames.Token, False, Sdf.VariabilityUniform
        ).Set(kind)
        prim.CreateAttribute(
            "garment:stroke:side", Sdf.ValueTypeNames.Token, False, Sdf.VariabilityUniform
        ).Set(side)
        if pin:
            prim.CreateAttribute(
                "garment:stroke:pin", Sdf.ValueTypeNames.Bool, False, Sdf.VariabilityUniform
            ).Set(True)
    return sketch
