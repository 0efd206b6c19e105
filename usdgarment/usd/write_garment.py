"""Writing the garment layers: ``garment.usda``, ``folds.usda`` and ``scene.usda``.

All layers are in cm (metersPerUnit 0.01), Y up, defaultPrim ``/Garment``. Only standard
schemas are needed to read them (UsdGeomMesh, BasisCurves, GeomSubset, UsdShade); the
``GarmentPanelAPI`` on the panel subsets is extra data for pipelines that load our plugin.
"""

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from pxr import Gf, Kind, Sdf, Usd, UsdGeom, UsdSkel, Vt

from usdgarment.usd.convert import _stage_to_cm

FOLDS_PATH = "/Garment/Folds"
SURFACE_PATH = "/Garment/Surface"
# The op scene.usda puts first on the referenced body prim (outermost): input space -> cm, Y up.
PLACEMENT_OP = "xformOp:transform:usdgarmentPlacement"


@dataclass(frozen=True, eq=False)
class BodyPlacement:
    """Where ``scene.usda`` puts the body it references (see :func:`body_placement`).

    Attributes
    ----------
    matrix : (4,4) float64, row vectors (USD's convention): a point p in the referenced
        prim's parent space goes to ``[p, 1] @ matrix`` in the scene (cm, Y up).
    op_order : the referenced prim's own ``xformOpOrder`` (composed in the input stage,
        without ``!resetXformStack!``), kept after the placement op.
    """

    matrix: NDArray[np.float64]
    op_order: tuple[str, ...] = ()

    @property
    def is_identity(self) -> bool:
        """Whether the placement changes nothing (an input in cm, Y up, at the root)."""
        return bool(np.allclose(self.matrix, np.eye(4), rtol=0.0, atol=1e-12))


@dataclass(frozen=True, eq=False)
class PanelOutput:
    """What garment.usda says about one panel."""

    name: str
    faces: NDArray[np.int64]  # garment face indices of the panel
    outline: NDArray[np.float64]  # (k,2) closed pattern outline in cm (last != first)
    grain: tuple[float, float, float] = (0.0, 1.0, 0.0)
    body_part: str = "torso"
    area: float = 0.0


@dataclass(frozen=True, eq=False)
class MeshOutput:
    """A triangle mesh with faceVarying pattern coordinates (cm) and st (packed [0,1])."""

    V: NDArray[np.float64]
    F: NDArray[np.int64]
    st: NDArray[np.float64] | None = None  # (m,3,2) per face corner
    pattern: NDArray[np.float64] | None = None  # (m,3,2) per face corner, cm
    stretch: NDArray[np.float64] | None = None  # (m,) per face L2 stretch
    normals_out: bool = True
    extra_uniform: Mapping[str, NDArray] = field(default_factory=dict)


def _new_layer_stage(path: Path) -> Usd.Stage:
    stage = Usd.Stage.CreateInMemory(str(path.name))
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    return stage


def _new_layer(suffix: str) -> Sdf.Layer:
    """An anonymous layer of format ``suffix`` (``".usda"``, ``".usdc"``) in cm, Y up, for the
    writers that author with the Sdf API."""
    layer = Sdf.Layer.CreateAnonymous(suffix)
    layer.pseudoRoot.SetInfo("metersPerUnit", 0.01)
    layer.pseudoRoot.SetInfo("upAxis", UsdGeom.Tokens.y)
    return layer


def _export(stage: Usd.Stage, path: Path) -> None:
    stage.GetRootLayer().Export(str(path))


def _extent(V: NDArray) -> Vt.Vec3fArray:
    # Along the rows of the transpose: numpy's min over axis 0 of (n,3) is 15 times slower.
    T = np.ascontiguousarray(np.asarray(V, dtype=np.float64).T)
    lo, hi = T.min(axis=1), T.max(axis=1)
    return Vt.Vec3fArray([Gf.Vec3f(*map(float, lo)), Gf.Vec3f(*map(float, hi))])


def _define_mesh(stage: Usd.Stage, path: str, mesh: MeshOutput) -> UsdGeom.Mesh:
    prim = UsdGeom.Mesh.Define(stage, path)
    V = np.ascontiguousarray(mesh.V, dtype=np.float32)
    F = np.ascontiguousarray(mesh.F, dtype=np.int32)
    prim.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(V))
    prim.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(len(F), 3, np.int32)))
    prim.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(F.ravel()))
    prim.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    prim.CreateOrientationAttr(UsdGeom.Tokens.rightHanded)
    prim.CreateDoubleSidedAttr(True)
    prim.CreateExtentAttr(_extent(mesh.V))
    api = UsdGeom.PrimvarsAPI(prim)
    if mesh.st is not None:
        pv = api.CreatePrimvar(
            "st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.faceVarying
        )
        pv.Set(Vt.Vec2fArray.FromNumpy(np.asarray(mesh.st, np.float32).reshape(-1, 2)))
    if mesh.pattern is not None:
        pv = api.CreatePrimvar(
            "pattern", Sdf.ValueTypeNames.Float2Array, UsdGeom.Tokens.faceVarying
        )
        pv.Set(Vt.Vec2fArray.FromNumpy(np.asarray(mesh.pattern, np.float32).reshape(-1, 2)))
    if mesh.stretch is not None:
        pv = api.CreatePrimvar("stretch", Sdf.ValueTypeNames.FloatArray, UsdGeom.Tokens.uniform)
        pv.Set(Vt.FloatArray.FromNumpy(np.asarray(mesh.stretch, np.float32)))
    for name, values in mesh.extra_uniform.items():
        values = np.asarray(values)
        if values.dtype.kind in "iu":
            pv = api.CreatePrimvar(name, Sdf.ValueTypeNames.IntArray, UsdGeom.Tokens.uniform)
            pv.Set(Vt.IntArray.FromNumpy(values.astype(np.int32)))
        else:
            pv = api.CreatePrimvar(name, Sdf.ValueTypeNames.FloatArray, UsdGeom.Tokens.uniform)
            pv.Set(Vt.FloatArray.FromNumpy(values.astype(np.float32)))
    return prim


def write_garment(
    path: Path,
    surface: MeshOutput,
    panels: Sequence[PanelOutput],
    *,
    folds: MeshOutput | None = None,
    material: "callable | None" = None,
    custom: Mapping[str, object] | None = None,
) -> None:
    """Write ``garment.usda``: /Garment/Surface, its panel subsets, /Garment/Patterns/*,
    /Garment/Folds (when given).

    ``material(stage)`` is called last to add and bind a look (see usd/material.py).
    """
    stage = _new_layer_stage(path)
    root = UsdGeom.Xform.Define(stage, "/Garment")
    Usd.ModelAPI(root).SetKind(Kind.Tokens.component)
    stage.SetDefaultPrim(root.GetPrim())
    if custom:
        root.GetPrim().SetCustomDataByKey("usdgarment", dict(custom))

    mesh = _define_mesh(stage, "/Garment/Surface", surface)
    for panel in panels:
        subset = UsdGeom.Subset.CreateGeomSubset(
            mesh,
            panel.name,
            UsdGeom.Tokens.face,
            Vt.IntArray.FromNumpy(np.asarray(panel.faces, np.int32)),
            "garmentPanel",
            UsdGeom.Tokens.partition,
        )
        prim = subset.GetPrim()
        if prim.CanApplyAPI("GarmentPanelAPI"):
            prim.ApplyAPI("GarmentPanelAPI")
        prim.CreateAttribute(
            "garment:panel:grain", Sdf.ValueTypeNames.Float3, False, Sdf.VariabilityUniform
        ).Set(Gf.Vec3f(*map(float, panel.grain)))
        prim.CreateAttribute(
            "garment:panel:bodyPart", Sdf.ValueTypeNames.Token, False, Sdf.VariabilityUniform
        ).Set(panel.body_part)
        prim.CreateAttribute(
            "garment:panel:area", Sdf.ValueTypeNames.Float, False, Sdf.VariabilityUniform
        ).Set(float(panel.area))

    UsdGeom.Scope.Define(stage, "/Garment/Patterns")
    for panel in panels:
        curve = UsdGeom.BasisCurves.Define(stage, f"/Garment/Patterns/{panel.name}")
        outline = np.asarray(panel.outline, np.float64)
        P = np.zeros((len(outline), 3), np.float32)
        P[:, :2] = outline
        curve.CreateTypeAttr(UsdGeom.Tokens.linear)
        curve.CreateWrapAttr(UsdGeom.Tokens.periodic)
        curve.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(P))
        curve.CreateCurveVertexCountsAttr(Vt.IntArray([len(P)]))
        curve.CreateWidthsAttr(Vt.FloatArray([0.2]))
        curve.SetWidthsInterpolation(UsdGeom.Tokens.constant)
        curve.CreateExtentAttr(_extent(P.astype(np.float64)))
        curve.CreatePurposeAttr(UsdGeom.Tokens.guide)

    if folds is not None:
        _define_mesh(stage, FOLDS_PATH, folds)
    if material is not None:
        material(stage)
    _export(stage, path)


def write_folds(
    path: Path,
    times: NDArray[np.float64],
    points: NDArray[np.float64],
    *,
    time_codes_per_second: float = 24.0,
    custom: Mapping[str, object] | None = None,
) -> None:
    """Write ``folds.usda``: time samples of /Garment/Folds.points (and extent), (T,n,3).

    ``custom``: stored as the layer's ``customLayerData["usdgarment"]`` (a baked frame's
    settings). Authored with the Sdf API, nothing composed while writing; the layer is the
    one a stage's ``over`` prims and UsdGeomMesh attributes give.
    """
    layer = _new_layer(path.suffix or ".usda")
    if custom:
        layer.customLayerData = {"usdgarment": dict(custom)}
    Sdf.CreatePrimInLayer(layer, Sdf.Path("/Garment"))
    layer.defaultPrim = "Garment"
    spec = Sdf.CreatePrimInLayer(layer, Sdf.Path(FOLDS_PATH))
    points_path = Sdf.AttributeSpec(
        spec, UsdGeom.Tokens.points, Sdf.ValueTypeNames.Point3fArray
    ).path
    extent_path = Sdf.AttributeSpec(
        spec, UsdGeom.Tokens.extent, Sdf.ValueTypeNames.Float3Array
    ).path
    for t, P in zip(times, points, strict=True):
        frame = np.asarray(P, np.float32)
        layer.SetTimeSample(points_path, float(t), Vt.Vec3fArray.FromNumpy(frame))
        layer.SetTimeSample(extent_path, float(t), _extent(P))
    layer.startTimeCode = float(np.min(times))
    layer.endTimeCode = float(np.max(times))
    layer.timeCodesPerSecond = float(time_codes_per_second)
    layer.Export(str(path))


def write_scene(
    path: Path,
    body_layer: str,
    body_prim: str,
    *,
    start: float,
    end: float,
    time_codes_per_second: float = 24.0,
    placement: BodyPlacement | None = None,
) -> None:
    """Write ``scene.usda``: the input mannequin (referenced), garment.usda and folds.usda
    (sublayers, folds strongest) with the shot's time range.

    One garment renders: ``/Garment/Surface`` (the developable rest shape, no time samples)
    gets ``purpose = "guide"`` in this layer, an ``over``, so only the posed
    ``/Garment/Folds`` shows in a render or a default import; ``garment.usda`` opened alone
    still shows the surface. ``placement`` (see :func:`body_placement`): the transform that
    puts the referenced body where the garment was made, in cm, Y up; None or an identity
    authors nothing on the body prim.

    Authored with the Sdf API, so nothing is composed (or looked up) while writing.
    """
    layer = _new_layer(".usda")
    layer.subLayerPaths.append("./folds.usda")
    layer.subLayerPaths.append("./garment.usda")
    name = Sdf.Path(body_prim).name
    spec = Sdf.CreatePrimInLayer(layer, Sdf.Path(f"/{name}"))
    spec.specifier = Sdf.SpecifierDef
    spec.referenceList.Prepend(Sdf.Reference(body_layer, Sdf.Path(body_prim)))
    if placement is not None and not placement.is_identity:
        op = Sdf.AttributeSpec(
            spec, PLACEMENT_OP, Sdf.ValueTypeNames.Matrix4d, Sdf.VariabilityVarying
        )
        op.default = Gf.Matrix4d(*map(float, np.asarray(placement.matrix).ravel()))
        order = Sdf.AttributeSpec(
            spec,
            UsdGeom.Tokens.xformOpOrder,
            Sdf.ValueTypeNames.TokenArray,
            Sdf.VariabilityUniform,
        )
        order.default = Vt.TokenArray([PLACEMENT_OP, *placement.op_order])
    surface = Sdf.CreatePrimInLayer(layer, Sdf.Path(SURFACE_PATH))
    purpose = Sdf.AttributeSpec(
        surface, UsdGeom.Tokens.purpose, Sdf.ValueTypeNames.Token, Sdf.VariabilityUniform
    )
    purpose.default = UsdGeom.Tokens.guide
    layer.startTimeCode = float(start)
    layer.endTimeCode = float(end)
    layer.timeCodesPerSecond = float(time_codes_per_second)
    layer.framesPerSecond = float(time_codes_per_second)
    layer.defaultPrim = "Garment"
    layer.Export(str(path))


def body_placement(stage: Usd.Stage, prim_path: str) -> BodyPlacement:
    """How ``scene.usda`` must place the input prim ``prim_path`` (the SkelRoot it
    references) so that the body coincides with the garment (cm, Y up).

    A reference brings the prim's own opinions but neither the input layer's
    ``metersPerUnit`` / ``upAxis`` nor the transforms of the prim's ancestors. The placement
    is the prim's parent-to-world transform in the input stage (at its earliest time code;
    identity when the prim resets the transform stack) followed by the conversion of the
    input stage's units and up axis to cm, Y up (``stage_conversion``): what
    ``read_body`` applies to the body's points.
    """
    C, _, _ = _stage_to_cm(stage)
    prim = stage.GetPrimAtPath(prim_path)
    xformable = UsdGeom.Xformable(prim) if prim and prim.IsA(UsdGeom.Xformable) else None
    parent = np.eye(4)
    order: tuple[str, ...] = ()
    if xformable is not None:
        order = tuple(str(t) for t in (xformable.GetXformOpOrderAttr().Get() or ()))
        if not xformable.GetResetXformStack():
            time = Usd.TimeCode.EarliestTime()
            parent = np.array(xformable.ComputeParentToWorldTransform(time), np.float64)
        order = tuple(t for t in order if t != "!resetXformStack!")
    return BodyPlacement(parent @ C, order)


def skel_root_of(stage: Usd.Stage, prim_path: str) -> str:
    """The SkelRoot above (or at) ``prim_path``, the prim scene.usda references."""
    prim = stage.GetPrimAtPath(prim_path)
    while prim and not prim.IsA(UsdSkel.Root):
        prim = prim.GetParent()
    return str(prim.GetPath()) if prim else prim_path
