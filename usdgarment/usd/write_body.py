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

    Example
    -------
    >>> import os, tempfile
    >>> from usdgarment.body import capsule_body
    >>> from usdgarment.usd import read_body
    >>> folder = tempfile.TemporaryDirectory()
    >>> path = os.path.join(folder.name, "body.usda")
    >>> _ = write_body_stage(path, capsule_body())
    >>> body = read_body(path)  # read back: points in cm, a rest pose and three poses
    >>> body.points.shape, body.prim, len(body.times)
    ((868, 3), '/Body/Mesh', 4)
    >>> folder.cleanup()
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


def _quat_rows(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """3x3 row-vector rotation of a (w, x, y, z) quaternion, as USD composes it."""
    m = Gf.Matrix3d(Gf.Rotation(Gf.Quatd(float(q[0]), Gf.Vec3d(*map(float, q[1:])))))
    return np.array(m)


def _rows_quat(m: NDArray[np.float64]) -> NDArray[np.float64]:
    q = Gf.Matrix3d(*map(float, m.ravel())).ExtractRotation().GetQuat()
    return np.array([q.GetReal(), *q.GetImaginary()])


def write_mannequin(
    path: str | Path,
    points: NDArray[np.float64],
    bind: NDArray[np.float64],
    *,
    template: str | Path | None = None,
    info: Mapping[str, Any] | None = None,
) -> Path:
    """Write a reshaped copy of the bundled mannequin as a standalone UsdSkel asset.

    The template (default ``rigs/makehuman.usda``) gives the topology, the skin weights,
    the joints and the poses; ``points`` (n,3) cm and ``bind`` (J,4,4) world rest
    transforms (row vectors, cm, the template's joint order) give the new shape. The
    poses keep their joint rotations relative to each bone's rest frame (what MPFB pose
    files store), so the same pose reads the same on every shape; the pelvis' pose
    offsets (which keep the feet on the ground) keep their direction in world space and
    scale with the height. ``info`` goes to
    the SkelRoot's ``customData["usdgarment"]`` (e.g. the requested measurements).
    """
    from usdgarment._resources import resource_dir
    from usdgarment.usd.skeleton_edit import read_skel, write_skel

    data = read_skel(template or resource_dir("rigs") / "makehuman.usda")
    stage = data.stage
    if UsdGeom.GetStageMetersPerUnit(stage) != 0.01 or UsdGeom.GetStageUpAxis(stage) != "Y":
        raise ValueError("the template must be in cm, Y up")
    P = np.asarray(points, np.float64)
    W = np.asarray(bind, np.float64)
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath(data.mesh_path))
    old_points = np.asarray(mesh.GetPointsAttr().Get(), np.float64)
    if P.shape != old_points.shape or W.shape != data.bind.shape:
        raise ValueError(
            f"points {P.shape} / bind {W.shape} do not match the template's "
            f"{old_points.shape} / {data.bind.shape}"
        )
    grow = float(np.ptp(P[:, 1]) / np.ptp(old_points[:, 1]))
    rest = W.copy()
    for j, p in enumerate(data.parents):
        if p >= 0:
            rest[j] = W[j] @ np.linalg.inv(W[p])
    for t in range(len(data.times)):
        for j in range(len(data.names)):
            A = _quat_rows(data.rots[t, j])
            basis = A @ np.linalg.inv(data.rest[j, :3, :3])
            data.rots[t, j] = _rows_quat(basis @ rest[j, :3, :3])
            # the pose's offset in the parent's frame, carried through world space (a short
            # bone's frame, e.g. the Root's, may turn a lot with the shape)
            offset = data.trans[t, j] - data.rest[j, 3, :3]
            par = data.parents[j]
            if par >= 0:
                offset = offset @ data.bind[par, :3, :3] @ np.linalg.inv(W[par, :3, :3])
            data.trans[t, j] = rest[j, 3, :3] + grow * offset
    data.bind, data.rest = W, rest
    mesh.GetPointsAttr().Set(Vt.Vec3fArray.FromNumpy(P.astype(np.float32)))
    mesh.GetExtentAttr().Set(UsdGeom.PointBased.ComputeExtent(mesh.GetPointsAttr().Get()))
    root = stage.GetDefaultPrim()
    if info:
        root.SetCustomDataByKey("usdgarment", dict(info))
    root.SetDocumentation(
        "A MakeHuman mannequin made to measure by usdgarment mannequin (CC0 1.0 shape "
        "targets and rig; see rigs/LICENSE-MakeHuman.md)"
    )
    out = write_skel(data, path)
    # SkelRoot extent per pose, from the skinned points (UsdSkel's extent plugin)
    stage = Usd.Stage.Open(str(out))
    skel_root = UsdSkel.Root(stage.GetDefaultPrim())
    ext = skel_root.GetExtentAttr()
    if ext and ext.GetTimeSamples():
        for t in ext.GetTimeSamples():
            ext.Set(UsdGeom.Boundable.ComputeExtentFromPlugins(skel_root, Usd.TimeCode(t)), t)
        stage.GetRootLayer().Save()
    return out


# the attributes a made-to-measure mannequin changes (prim path relative to the SkelRoot)
_SHAPE_ATTRS = (
    ("", "extent"),
    ("Body", "points"),
    ("Body", "extent"),
    ("Skeleton", "bindTransforms"),
    ("Skeleton", "restTransforms"),
    ("Skeleton/Poses", "translations"),
    ("Skeleton/Poses", "rotations"),
)


def _reference_layer(full: Path, out: Path, template: Path) -> None:
    """``out``: a layer referencing ``template`` that overrides only what ``full`` (the
    standalone mannequin written from it) changes."""
    import os

    src = Usd.Stage.Open(str(full))
    tmpl = Usd.Stage.Open(str(template))
    stage = Usd.Stage.CreateNew(str(out))
    for key in ("metersPerUnit", "upAxis", "startTimeCode", "endTimeCode"):
        stage.SetMetadata(key, tmpl.GetMetadata(key))
    stage.SetTimeCodesPerSecond(tmpl.GetTimeCodesPerSecond())
    stage.SetFramesPerSecond(tmpl.GetFramesPerSecond())
    root_path = tmpl.GetDefaultPrim().GetPath()
    prim = stage.DefinePrim(root_path)
    rel = os.path.relpath(template.resolve(), out.resolve().parent).replace(os.sep, "/")
    prim.GetReferences().AddReference(rel)
    stage.SetDefaultPrim(prim)
    src_root = src.GetDefaultPrim()
    prim.SetDocumentation(src_root.GetDocumentation())
    data = src_root.GetCustomDataByKey("usdgarment")
    if data:
        prim.SetCustomDataByKey("usdgarment", data)
    for rel_prim, name in _SHAPE_ATTRS:
        path = root_path.AppendPath(rel_prim) if rel_prim else root_path
        a = src.GetPrimAtPath(path).GetAttribute(name)
        b = stage.GetPrimAtPath(path).GetAttribute(name)
        samples = a.GetTimeSamples()
        if samples:
            for t in samples:
                b.Set(a.Get(t), t)
        else:
            b.Set(a.Get())
    stage.GetRootLayer().Save()


def make_mannequin_stage(
    path: str | Path,
    *,
    height: float,
    chest: float,
    waist: float,
    hips: float,
    sex: str = "female",
    reference: bool = False,
    progress: Any = None,
):
    """Fit a mannequin to the measurements (``usdgarment.body.fit_mannequin``) and write
    it to ``path`` as a UsdSkel asset with the bundled poses (``write_mannequin``).

    ``reference``: write a small layer that references ``rigs/makehuman.usda`` and
    overrides only the points, joints and poses (for assets kept beside the bundled rig);
    else a standalone asset. Nothing is left at ``path`` on failure.

    Returns the ``MadeMannequin``.

    Raises
    ------
    InputError
        An unknown sex, a measurement out of range or one the shape targets cannot reach
        (naming the option at fault).
    """
    import os
    import tempfile

    from usdgarment._resources import resource_dir
    from usdgarment.body.mannequin import fit_mannequin
    from usdgarment.body.measurements import arm_vertices
    from usdgarment.errors import InputError
    from usdgarment.usd.read_body import read_body

    path = Path(path)
    template = resource_dir("rigs") / "makehuman.usda"
    base = read_body(template)
    try:
        made = fit_mannequin(
            height=height,
            chest=chest,
            waist=waist,
            hips=hips,
            sex=sex,
            faces=base.faces,
            arms=arm_vertices(base),
        )
    except ValueError as error:
        raise InputError(f"mannequin: {error}") from None
    if progress is not None:
        m = made.measurements
        progress.say(
            f"mannequin: height {m.height:.1f} cm, chest {m.chest:.1f}, waist {m.waist:.1f}, "
            f"hips {m.hips:.1f} cm (scale {made.scale:.3f})"
        )
    info = {
        "request": {k: (float(v) if k != "sex" else str(v)) for k, v in made.request.items()},
        "measured": made.measurements.as_dict(),
        "targets": {k: round(float(v), 6) for k, v in made.weights.items()},
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    full = tmp.with_name(tmp.stem + ".full" + path.suffix)
    try:
        write_mannequin(full if reference else tmp, made.points, made.bind, info=info)
        if reference:
            tmp.unlink()
            _reference_layer(full, tmp, template)
        os.replace(tmp, path)
    finally:
        for leftover in (tmp, full):
            if leftover.exists():
                leftover.unlink()
    return made
