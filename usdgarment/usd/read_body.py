"""Reading the skinned mannequin from any stage into a ``Body`` (cm, Y up)."""

import logging
from pathlib import Path
from typing import NoReturn

import numpy as np
from numpy.typing import NDArray
from pxr import Sdf, Usd, UsdGeom, UsdSkel, Vt

from usdgarment.body.body import Body
from usdgarment.errors import InputError
from usdgarment.usd.convert import _gf_to_numpy, _stage_to_cm
from usdgarment.usd.stage import _as_stage, _stage_file

log = logging.getLogger(__name__)

# Geometry is read at its default value, or at its first time sample when it has only those
# (what Get(EarliestTime) resolves to).
_FIRST = Usd.TimeCode.EarliestTime()

WEIGHT_TOLERANCE = 1e-3
MIN_HEIGHT_CM = 20.0
MAX_HEIGHT_CM = 1000.0


def _find_skel_root(stage: Usd.Stage, file: str, body_prim) -> tuple[Usd.Prim, Usd.Prim | None]:
    """The SkelRoot to read and, when ``body_prim`` names a Mesh, that mesh."""
    if body_prim is not None:
        prim = (
            body_prim if isinstance(body_prim, Usd.Prim) else stage.GetPrimAtPath(str(body_prim))
        )
        if not prim or not prim.IsValid():
            raise InputError("the body prim does not exist", file=file, prim=str(body_prim))
        if prim.IsA(UsdSkel.Root):
            return prim, None
        root = UsdSkel.Root.Find(prim)
        if not root:
            raise InputError(
                "the body prim is not under a SkelRoot", file=file, prim=str(prim.GetPath())
            )
        if prim.IsA(UsdGeom.Mesh):
            return root.GetPrim(), prim
        return root.GetPrim(), None
    for prim in stage.Traverse(Usd.TraverseInstanceProxies()):
        if prim.IsA(UsdSkel.Root):
            return prim, None
    raise InputError("the stage has no SkelRoot (no skinned body)", file=file, prim="/")


def _triangulate(counts: NDArray[np.int64], indices: NDArray[np.int64]) -> NDArray[np.int64]:
    """Fan-triangulate polygons (vectorised over faces of each valence)."""
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    tris = []
    order = []
    for k in np.unique(counts):
        sel = np.nonzero(counts == k)[0]
        base = starts[sel]
        j = np.arange(1, k - 1)
        t = np.stack(
            [
                np.repeat(indices[base], k - 2),
                indices[(base[:, None] + j[None]).ravel()],
                indices[(base[:, None] + j[None] + 1).ravel()],
            ],
            axis=1,
        )
        tris.append(t)
        order.append(np.repeat(sel, k - 2))
    if not tris:
        return np.zeros((0, 3), np.int64)
    tri = np.concatenate(tris)
    return tri[np.argsort(np.concatenate(order), kind="stable")].astype(np.int64)


def _mesh_faces(mesh: UsdGeom.Mesh, n_points: int, file: str) -> NDArray[np.int64]:
    path = str(mesh.GetPath())
    counts = np.asarray(mesh.GetFaceVertexCountsAttr().Get(_FIRST) or [], np.int64)
    indices = np.asarray(mesh.GetFaceVertexIndicesAttr().Get(_FIRST) or [], np.int64)
    if len(counts) == 0:
        raise InputError("the skinned mesh has no faces", file=file, prim=path)
    if np.any(counts < 3) or counts.sum() != len(indices):
        raise InputError(
            "faceVertexCounts and faceVertexIndices do not describe polygons", file=file, prim=path
        )
    if indices.min() < 0 or indices.max() >= n_points:
        raise InputError("faceVertexIndices point outside the mesh points", file=file, prim=path)
    faces = _triangulate(counts, indices)
    if mesh.GetOrientationAttr().Get() == UsdGeom.Tokens.leftHanded:
        faces = faces[:, ::-1].copy()
    return faces


def _pick_target(bindings, mesh_prim: Usd.Prim | None, file: str, root: Usd.Prim):
    """(skeleton, skinning query) of the body mesh: the one asked for, else the largest."""
    best = None
    for binding in bindings:
        skel = binding.GetSkeleton()
        for query in binding.GetSkinningTargets():
            prim = query.GetPrim()
            if not prim.IsA(UsdGeom.Mesh):
                continue
            if mesh_prim is not None:
                if prim.GetPath() == mesh_prim.GetPath():
                    return skel, query
                continue
            n = len(prim.GetAttribute("points").Get(_FIRST) or [])
            if best is None or n > best[0]:
                best = (n, skel, query)
    if mesh_prim is not None:
        raise InputError(
            "the body mesh is not skinned (no SkelBindingAPI with skel:skeleton, "
            "joint indices and weights)",
            file=file,
            prim=str(mesh_prim.GetPath()),
        )
    if best is None:
        _no_skinned_mesh(root, file)
    if sum(len(b.GetSkinningTargets()) for b in bindings) > 1:
        log.info("several skinned prims under %s; reading the largest mesh", root.GetPath())
    return best[1], best[2]


def _no_skinned_mesh(root: Usd.Prim, file: str) -> NoReturn:
    """Raise the InputError that says why no mesh under ``root`` is skinned."""
    skeletons = [p for p in Usd.PrimRange(root) if p.IsA(UsdSkel.Skeleton)]
    if not skeletons:
        raise InputError("the SkelRoot holds no Skeleton", file=file, prim=str(root.GetPath()))
    _explain_unskinned(root, file)
    raise InputError(
        "the skeleton has no skinned mesh (no Mesh bound to it with joint indices and weights)",
        file=file,
        prim=str(skeletons[0].GetPath()),
    )


def _explain_unskinned(root: Usd.Prim, file: str) -> None:
    """A more precise error for a Mesh that looks meant to be skinned but is not."""
    for prim in Usd.PrimRange(root):
        if not prim.IsA(UsdGeom.Mesh):
            continue
        api = UsdSkel.BindingAPI(prim)
        has_skel = bool(api.GetSkeletonRel() and api.GetSkeletonRel().GetTargets())
        idx = api.GetJointIndicesPrimvar()
        wts = api.GetJointWeightsPrimvar()
        if has_skel or (idx and idx.HasAuthoredValue()) or (wts and wts.HasAuthoredValue()):
            if not (idx and idx.HasAuthoredValue()) or not (wts and wts.HasAuthoredValue()):
                raise InputError(
                    "the skinned mesh has no joint indices or no joint weights "
                    "(primvars:skel:jointIndices / primvars:skel:jointWeights)",
                    file=file,
                    prim=str(prim.GetPath()),
                )
            raise InputError(
                "the mesh's skinning data is invalid (joint indices and weights must hold "
                "elementSize values per point)",
                file=file,
                prim=str(prim.GetPath()),
            )


def _influences(query, n_points: int, n_joints: int, skel_order, file: str, path: str):
    api = UsdSkel.BindingAPI(query.GetPrim())
    idx_pv, w_pv = api.GetJointIndicesPrimvar(), api.GetJointWeightsPrimvar()
    idx_raw = idx_pv.Get(_FIRST) if idx_pv else None
    w_raw = w_pv.Get(_FIRST) if w_pv else None
    if idx_raw is None or w_raw is None or len(idx_raw) == 0 or len(w_raw) == 0:
        raise InputError("the skinned mesh has no joint indices or weights", file=file, prim=path)
    k = query.GetNumInfluencesPerComponent()
    idx = np.asarray(idx_raw, np.int64)
    w = np.asarray(w_raw, np.float64)
    if query.GetInterpolation() == UsdGeom.Tokens.constant:
        idx = np.tile(idx, n_points)
        w = np.tile(w, n_points)
    if len(idx) != n_points * k or len(w) != n_points * k:
        raise InputError(
            f"joint indices/weights hold {len(idx)}/{len(w)} values, expected "
            f"{n_points} points x {k} influences",
            file=file,
            prim=path,
        )
    idx, w = idx.reshape(n_points, k), w.reshape(n_points, k)
    if not np.all(np.isfinite(w)):
        raise InputError("joint weights hold NaN or inf", file=file, prim=path)
    if w.min() < -WEIGHT_TOLERANCE:
        raise InputError(f"negative joint weights (down to {w.min():.6g})", file=file, prim=path)
    order = query.GetJointOrder()
    n_local = len(order) if order else n_joints
    if idx.min() < 0 or idx.max() >= n_local:
        raise InputError(
            f"joint indices out of range (0..{n_local - 1}): {idx.min()}..{idx.max()}",
            file=file,
            prim=path,
        )
    if order:
        lookup = {str(n): i for i, n in enumerate(skel_order)}
        missing = [str(n) for n in order if str(n) not in lookup]
        if missing:
            raise InputError(
                f"skel:joints names unknown joints {missing[:3]}", file=file, prim=path
            )
        idx = np.array([lookup[str(n)] for n in order], np.int64)[idx]
    sums = w.sum(axis=1)
    bad = np.abs(sums - 1.0) > WEIGHT_TOLERANCE
    if np.any(bad):
        first = int(np.argmax(bad))
        raise InputError(
            f"joint weights of {int(bad.sum())} points do not sum to 1 (point {first}: "
            f"{sums[first]:.6g}); normalise the weights",
            file=file,
            prim=path,
        )
    return idx, w / sums[:, None]


def _check_finite(a: NDArray, what: str, file: str, path: str) -> None:
    if not np.all(np.isfinite(a)):
        bad = int(np.count_nonzero(~np.all(np.isfinite(a.reshape(len(a), -1)), axis=1)))
        raise InputError(f"{bad} {what} hold NaN or inf", file=file, prim=path)


def read_body(
    stage_or_path: "str | Path | Usd.Stage",
    *,
    body_prim: "str | Sdf.Path | Usd.Prim | None" = None,
) -> Body:
    """Read the skinned mannequin of a stage as plain arrays in cm, Y up.

    Finds the SkelRoot (``body_prim``: a SkelRoot or a skinned Mesh, e.g. the target of a
    sketch's ``garment:body``; else the stage's first SkelRoot), binds it with
    ``UsdSkel.Cache`` + ``ComputeSkelBindings`` and reads the skinned Mesh (the largest
    one when several are bound). Every pose time code of the Skeleton's animation
    (``UsdSkelAnimQuery.GetJointTransformTimeSamples``) is skinned by UsdSkel itself
    (``ComputeSkinnedPoints`` times the Skeleton's local-to-world, what a renderer
    shows). With no animation, or an animation without time samples, there is one pose
    at time 0 (named ``"rest"``). This is the mannequin of the paper's Sec. 3 (the
    distance field around it) and the skeleton that poses the garment in Sec. 6.

    Parameters
    ----------
    stage_or_path : an open stage or the path of one.
    body_prim : optional prim (or its path) of the SkelRoot or of the body Mesh.

    Returns
    -------
    Body
        Points (n,3) cm, Y up; triangles (m,3) (polygons fan-triangulated); joints;
        4-or-k influence weights; world bind transforms (J,4,4) and per pose the skinning
        transforms (T,J,4,4) and posed points (T,n,3), all converted with
        ``C^-1 M C`` where ``C`` is the stage -> cm, Y-up conversion (``convert.py``).
        Pose names from the SkelAnimation's ``customData["poseNames"]``, else
        ``"t<time>"``.

    Raises
    ------
    InputError
        Naming the file and the prim: no SkelRoot or Skeleton, a skeleton with no skinned
        mesh, NaN/inf points, missing or unnormalised weights (row sums off by more than
        1e-3), joint indices out of range, or an implausible body height (< 20 cm or
        > 1000 cm after conversion: wrong metersPerUnit).

    Example
    -------
    >>> import usdgarment as ug
    >>> body = read_body(ug.example("skirt"))
    >>> body.points.shape, body.prim, len(body.times)
    ((13380, 3), '/Mannequin/Body', 10)
    """
    stage = _as_stage(stage_or_path)
    file = _stage_file(stage)
    root, mesh_prim = _find_skel_root(stage, file, body_prim)
    C, Ci, _ = _stage_to_cm(stage)

    cache = UsdSkel.Cache()
    skel_root = UsdSkel.Root(root)
    predicate = Usd.TraverseInstanceProxies()
    cache.Populate(skel_root, predicate)
    bindings = cache.ComputeSkelBindings(skel_root, predicate)
    if not bindings:
        _no_skinned_mesh(root, file)
    skel, query = _pick_target(bindings, mesh_prim, file, root)
    skel_query = cache.GetSkelQuery(skel)
    if not skel_query:
        raise InputError("the Skeleton is invalid", file=file, prim=str(skel.GetPath()))
    mesh = UsdGeom.Mesh(query.GetPrim())
    path = str(mesh.GetPath())
    skel_path = str(skel.GetPath())

    points_vt = mesh.GetPointsAttr().Get(_FIRST)
    if points_vt is None or len(points_vt) == 0:
        raise InputError("the skinned mesh has no points", file=file, prim=path)
    points_local = np.asarray(points_vt, np.float64)
    _check_finite(points_local, "mesh points", file, path)
    faces = _mesh_faces(mesh, len(points_local), file)

    joint_order = skel_query.GetJointOrder()
    names = tuple(str(n) for n in joint_order)
    if not names:
        raise InputError("the Skeleton has no joints", file=file, prim=skel_path)
    parents = np.asarray(skel_query.GetTopology().GetParentIndices(), np.int64)
    idx, weights = _influences(query, len(points_local), len(names), joint_order, file, path)
    if query.GetSkinningMethod() != UsdSkel.Tokens.classicLinear:
        log.warning("%s: skinning method %s, not linear blend", path, query.GetSkinningMethod())

    xf_cache = UsdGeom.XformCache(_FIRST)
    l2w_rest = np.array(xf_cache.GetLocalToWorldTransform(skel.GetPrim()), np.float64)
    geom_bind = np.array(query.GetGeomBindTransform(), np.float64)
    rest_skel = points_local @ geom_bind[:3, :3] + geom_bind[3, :3]
    rest_world = rest_skel @ l2w_rest[:3, :3] + l2w_rest[3, :3]

    bind_skel = _gf_to_numpy(skel_query.GetJointWorldBindTransforms())
    if len(bind_skel) != len(names):
        raise InputError(
            "the Skeleton has no bindTransforms for every joint", file=file, prim=skel_path
        )
    _check_finite(bind_skel, "bind transforms", file, skel_path)
    bind_world = bind_skel @ l2w_rest

    anim = skel_query.GetAnimQuery()
    sample_times = list(anim.GetJointTransformTimeSamples()) if anim else []
    times = [Usd.TimeCode(t) for t in sample_times] or [Usd.TimeCode.Default()]
    time_values = np.array(sample_times or [0.0], np.float64)
    names_cd = None
    if anim:
        names_cd = anim.GetPrim().GetCustomDataByKey("poseNames")
    if names_cd is not None and len(names_cd) == len(time_values):
        pose_names = tuple(str(n) for n in names_cd)
    elif not sample_times:
        pose_names = ("rest",)
    else:
        if names_cd is not None:
            log.warning(
                "%s: poseNames has %d names for %d poses; ignored",
                skel_path,
                len(names_cd),
                len(time_values),
            )
        pose_names = tuple(f"t{t:g}" for t in time_values)

    inv_l2w_rest = np.linalg.inv(l2w_rest)
    skin_world = np.empty((len(times), len(names), 4, 4))
    posed_world = np.empty((len(times), len(points_local), 3))
    rest_vt = Vt.Vec3fArray.FromNumpy(points_local.astype(np.float32))
    for i, t in enumerate(times):
        xforms = skel_query.ComputeSkinningTransforms(t)
        if xforms is None or len(xforms) != len(names):
            raise InputError(
                f"cannot compute skinning transforms at time {t}", file=file, prim=skel_path
            )
        pts = Vt.Vec3fArray(rest_vt)
        if not query.ComputeSkinnedPoints(xforms, pts, t):
            raise InputError(f"UsdSkel cannot skin the mesh at time {t}", file=file, prim=path)
        xf_cache.SetTime(t)
        l2w = np.array(xf_cache.GetLocalToWorldTransform(skel.GetPrim()), np.float64)
        skinned = np.asarray(pts, np.float64)
        posed_world[i] = skinned @ l2w[:3, :3] + l2w[3, :3]
        skin_world[i] = inv_l2w_rest @ _gf_to_numpy(xforms) @ l2w
    _check_finite(posed_world, "skinned points", file, path)

    points = rest_world @ C[:3, :3] + C[3, :3]
    posed = posed_world @ C[:3, :3] + C[3, :3]
    height = float(np.ptp(points[:, 1]))
    if not (MIN_HEIGHT_CM <= height <= MAX_HEIGHT_CM):
        mpu = UsdGeom.GetStageMetersPerUnit(stage)
        raise InputError(
            f"the body is {height:.4g} cm tall after conversion (metersPerUnit {mpu:g}); "
            f"expected {MIN_HEIGHT_CM:g} to {MAX_HEIGHT_CM:g} cm: is metersPerUnit wrong?",
            file=file,
            prim=path,
        )
    return Body(
        points=points,
        faces=faces,
        joint_names=names,
        joint_parents=parents,
        joint_indices=idx,
        joint_weights=weights,
        bind_transforms=Ci[None] @ bind_world @ C[None],
        times=time_values,
        pose_names=pose_names,
        skinning_transforms=Ci[None, None] @ skin_world @ C[None, None],
        posed_points=posed,
        file=file,
        prim=path,
        skeleton_prim=skel_path,
    )
