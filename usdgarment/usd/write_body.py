"""Write a skinned body (arrays) as a UsdSkel stage: SkelRoot, Skeleton, skinned Mesh and a
SkelAnimation of named poses, one per time code (used for the procedural test body)."""

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt

from usdgarment.usd.convert import stage_conversion

PoseSpec = Sequence[tuple[str, Mapping[str, tuple[Sequence[float], float]]]]


def _rotation_rows(axis: Sequence[float], degrees: float) -> NDArray[np.float64]:
    """4x4 row-vector matrix (p' = p @ M) turning right-handedly about ``axis``."""
    a = np.asarray(axis, np.float64)
    n = np.linalg.norm(a)
    if not np.isfinite(n) or n == 0:
        raise ValueError(f"pose rotation axis must be a non-zero finite vector, got {axis!r}")
    x, y, z = a / n
    t = np.radians(degrees)
    c, s = np.cos(t), np.sin(t)
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    r = np.eye(3) * c + s * k + (1 - c) * np.outer([x, y, z], [x, y, z])
    m = np.eye(4)
    m[:3, :3] = r.T
    return m


def _matrices(m: NDArray[np.float64]) -> Vt.Matrix4dArray:
    return Vt.Matrix4dArray([Gf.Matrix4d(*map(float, x.ravel())) for x in m])


def write_body_stage(
    path_or_stage: str | Path | Usd.Stage,
    body: Any,
    *,
    poses: PoseSpec | None = None,
    root: str = "/Body",
    meters_per_unit: float = 0.01,
    up_axis: str = "Y",
) -> Usd.Stage:
    """Write a skinned body as a UsdSkel asset.

    Parameters
    ----------
    path_or_stage : a ``.usda``/``.usdc`` path (created or overwritten, then saved) or an
        open stage to author into (not saved).
    body : an object with the fields of ``usdgarment.body.capsule.CapsuleBody`` (or a
        ``Body``): ``points`` (n,3) cm Y up, ``faces`` (m,3), ``joint_names`` (J,) paths,
        ``joint_parents`` (J,), ``joint_indices`` and ``joint_weights`` (n,k),
        ``bind_transforms`` (J,4,4) world, row vectors, cm.
    poses : ``[(name, {joint short name: (axis, degrees)})]``, one pose per time code
        0, 1, 2...; each rotation turns the joint about an axis of its rest frame (cm, Y
        up). The pose names go into the SkelAnimation's ``customData["poseNames"]``.
        Default: ``usdgarment.body.capsule.CAPSULE_POSES`` (rest, elbows bent, knees
        bent, torso twist). An empty sequence writes no SkelAnimation.
    root : path of the SkelRoot (the stage's default prim).
    meters_per_unit, up_axis : the stage's units and up axis ("Y" or "Z"); the arrays
        (cm, Y up) are converted on write, so reading the stage back gives them again.

    Returns
    -------
    Usd.Stage
        The stage written (SkelRoot ``root`` with ``Skeleton``, ``Mesh`` and ``Anim``).
    """
    from usdgarment.body.capsule import CAPSULE_POSES

    if poses is None:
        poses = CAPSULE_POSES
    points = np.asarray(body.points, np.float64)
    faces = np.asarray(body.faces, np.int64)
    jidx = np.asarray(body.joint_indices, np.int64)
    jw = np.asarray(body.joint_weights, np.float64)
    bind = np.asarray(body.bind_transforms, np.float64)
    parents = np.asarray(body.joint_parents, np.int64)
    names = [str(n) for n in body.joint_names]
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"body.points must be (n,3), got {points.shape}")
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise ValueError(f"body.faces must be (m,3), got {faces.shape}")
    if jidx.shape != jw.shape or jidx.shape[0] != len(points):
        raise ValueError("body.joint_indices and joint_weights must both be (n,k)")
    if bind.shape != (len(names), 4, 4) or parents.shape != (len(names),):
        raise ValueError("body.bind_transforms must be (J,4,4) and joint_parents (J,)")

    C, Ci = stage_conversion(meters_per_unit, up_axis)
    if isinstance(path_or_stage, Usd.Stage):
        stage = path_or_stage
    else:
        path = str(path_or_stage)
        layer = Sdf.Layer.FindOrOpen(path) if Path(path).exists() else None
        if layer is None:
            layer = Sdf.Layer.CreateNew(path)
        else:
            layer.Clear()
        stage = Usd.Stage.Open(layer)
    UsdGeom.SetStageMetersPerUnit(stage, meters_per_unit)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z if up_axis.upper() == "Z" else UsdGeom.Tokens.y)

    skel_root = UsdSkel.Root.Define(stage, root)
    Usd.ModelAPI(skel_root).SetKind("component")
    if Sdf.Path(root).GetParentPath() == Sdf.Path.absoluteRootPath:
        stage.SetDefaultPrim(skel_root.GetPrim())

    # Stage space: p_stage = p_cm_yup @ Ci; matrices are conjugated, M_stage = C M Ci.
    to_stage_pts = points @ Ci[:3, :3] + Ci[3, :3]
    bind_s = C[None] @ bind @ Ci[None]
    local = bind.copy()
    has_parent = parents >= 0
    local[has_parent] = bind[has_parent] @ np.linalg.inv(bind[parents[has_parent]])
    local_s = C[None] @ local @ Ci[None]

    skel = UsdSkel.Skeleton.Define(stage, f"{root}/Skeleton")
    skel.CreateJointsAttr(Vt.TokenArray(names))
    skel.CreateJointNamesAttr(Vt.TokenArray([n.rsplit("/", 1)[-1] for n in names]))
    skel.CreateBindTransformsAttr(_matrices(bind_s))
    skel.CreateRestTransformsAttr(_matrices(local_s))

    mesh = UsdGeom.Mesh.Define(stage, f"{root}/Mesh")
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(to_stage_pts.astype(np.float32)))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(len(faces), 3, np.int32)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(faces.ravel().astype(np.int32)))
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    lo, hi = to_stage_pts.min(axis=0), to_stage_pts.max(axis=0)
    mesh.CreateExtentAttr(Vt.Vec3fArray([Gf.Vec3f(*map(float, lo)), Gf.Vec3f(*map(float, hi))]))
    binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    binding.CreateSkeletonRel().SetTargets([skel.GetPath()])
    k = jidx.shape[1]
    binding.CreateJointIndicesPrimvar(False, k).Set(
        Vt.IntArray.FromNumpy(jidx.ravel().astype(np.int32))
    )
    binding.CreateJointWeightsPrimvar(False, k).Set(
        Vt.FloatArray.FromNumpy(jw.ravel().astype(np.float32))
    )
    binding.CreateGeomBindTransformAttr(Gf.Matrix4d(1.0))

    if len(poses):
        short = {n.rsplit("/", 1)[-1]: i for i, n in enumerate(names)}
        anim = UsdSkel.Animation.Define(stage, f"{root}/Skeleton/Anim")
        anim.CreateJointsAttr(Vt.TokenArray(names))
        for t, (name, rotations) in enumerate(poses):
            posed = local.copy()
            for joint, (axis, degrees) in rotations.items():
                if joint not in short:
                    raise ValueError(f"pose {name!r} names unknown joint {joint!r}")
                j = short[joint]
                posed[j] = _rotation_rows(axis, degrees) @ local[j]
            anim.SetTransforms(_matrices(C[None] @ posed @ Ci[None]), Usd.TimeCode(float(t)))
        anim.GetPrim().SetCustomDataByKey("poseNames", Vt.StringArray([p[0] for p in poses]))
        skel_binding = UsdSkel.BindingAPI.Apply(skel.GetPrim())
        skel_binding.CreateAnimationSourceRel().SetTargets([anim.GetPath()])
        stage.SetStartTimeCode(0.0)
        stage.SetEndTimeCode(float(len(poses) - 1))
        stage.SetTimeCodesPerSecond(24.0)
    if not isinstance(path_or_stage, Usd.Stage):
        stage.GetRootLayer().Save()
    return stage


def write_posed_body(path: str | Path, body: Any, *, prim: str = "/Body") -> None:
    """Write a body's posed points (``body.posed_points`` (T,n,3) at ``body.times``) as a
    plain Mesh with time-sampled points, cm, Y up: the body of a scene made of arrays,
    which has no stage of its own to reference."""
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    root = UsdGeom.Xform.Define(stage, prim)
    stage.SetDefaultPrim(root.GetPrim())
    mesh = UsdGeom.Mesh.Define(stage, f"{prim}/Mesh")
    F = np.asarray(body.faces, dtype=np.int64)
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray([3] * len(F)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray(F.ravel().tolist()))
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    points = mesh.CreatePointsAttr()
    P = np.asarray(body.posed_points, dtype=np.float64)
    for t, Pt in zip(np.asarray(body.times, dtype=np.float64), P, strict=True):
        points.Set(Vt.Vec3fArray.FromNumpy(Pt.astype(np.float32)), Usd.TimeCode(float(t)))
    lo, hi = P.reshape(-1, 3).min(axis=0), P.reshape(-1, 3).max(axis=0)
    mesh.CreateExtentAttr(Vt.Vec3fArray([Gf.Vec3f(*map(float, lo)), Gf.Vec3f(*map(float, hi))]))
    stage.GetRootLayer().Export(str(path))
