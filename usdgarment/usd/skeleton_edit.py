"""Edit the skeleton of a UsdSkel body asset: rename, drop or insert joints.

Characters come with skeletons of every convention (Mixamo's ``mixamorig:LeftArm``, MakeHuman's
``upperarm_l``, 24 to 100+ joints, with or without fingers and toes, with twist or roll
joints). These edits build such skeletons from one skinned asset while keeping what the
mesh does in every pose, so that anything computed from the body can be compared across
conventions:

- :func:`rename_joints`: new joint names; nothing else changes.
- :func:`drop_joints`: removes joints and their descendants; their skin weights go to the
  nearest kept ancestor (the four largest kept, renormalised). The posed mesh changes only
  where the dropped joints moved it (fingers, toes).
- :func:`insert_joints`: a *twist* joint between a joint and one of its children (identity
  local rotation, at a fraction of the bone, taking the skin weights of the part of the
  bone beyond it) or an *end* joint (a leaf without weights). Skinning is unchanged: a
  twist joint moves rigidly with its parent.

Each function reads a stage (or a path) holding one Skeleton with a bound Mesh and a
SkelAnimation, and writes a new flattened ``.usda`` (cm or whatever the input uses).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from pxr import Gf, Usd, UsdSkel, Vt

__all__ = ["SkelData", "drop_joints", "insert_joints", "read_skel", "rename_joints", "write_skel"]


@dataclass
class SkelData:
    """A skeleton, its animation and the skin of one mesh, as arrays (stage units).

    names : (J,) joint names (last path element), parents first.
    parents : (J,) parent index, -1 for a root.
    bind : (J,4,4) world bind transforms (row vectors).
    rest : (J,4,4) local rest transforms.
    times : (T,) animation time codes.
    trans, rots, scales : (T,J,3), (T,J,4) (w, x, y, z), (T,J,3) local animation.
    idx, w : (n,k) joint indices and weights of the bound mesh.

    Example
    -------
    >>> import usdgarment as ug
    >>> data = read_skel(ug.resource_dir("rigs") / "makehuman.usda")
    >>> data.parents[:3].tolist(), data.mesh_path
    ([-1, 0, 1], '/Mannequin/Body')
    """

    stage: Usd.Stage
    skel_path: str
    anim_path: str
    mesh_path: str
    names: list[str]
    parents: NDArray[np.int64]
    bind: NDArray[np.float64]
    rest: NDArray[np.float64]
    times: list[float]
    trans: NDArray[np.float64]
    rots: NDArray[np.float64]
    scales: NDArray[np.float64]
    idx: NDArray[np.int64]
    w: NDArray[np.float64]


def _first(stage: Usd.Stage, kind) -> Usd.Prim:
    for prim in stage.Traverse():
        if prim.IsA(kind):
            return prim
    raise ValueError(f"the stage has no {kind.__name__}")


def read_skel(stage_or_path: str | Path | Usd.Stage) -> SkelData:
    """The skeleton, animation and skin of a body asset, flattened into a new stage.

    Example
    -------
    >>> import usdgarment as ug
    >>> data = read_skel(ug.resource_dir("rigs") / "makehuman.usda")
    >>> data.names[:3], len(data.names), data.bind.shape
    (['Root', 'pelvis', 'spine_01'], 53, (53, 4, 4))
    """
    src = (
        stage_or_path
        if isinstance(stage_or_path, Usd.Stage)
        else Usd.Stage.Open(str(stage_or_path))
    )
    stage = Usd.Stage.Open(src.Flatten())
    skel = UsdSkel.Skeleton(_first(stage, UsdSkel.Skeleton))
    topo = UsdSkel.Topology(skel.GetJointsAttr().Get())
    paths = [str(p) for p in skel.GetJointsAttr().Get()]
    anim_targets = UsdSkel.BindingAPI(skel.GetPrim()).GetAnimationSourceRel().GetTargets()
    anim = UsdSkel.Animation(stage.GetPrimAtPath(anim_targets[0]))
    mesh = None
    for prim in stage.Traverse():
        api = UsdSkel.BindingAPI(prim)
        if api.GetJointIndicesPrimvar() and api.GetJointIndicesPrimvar().HasAuthoredValue():
            mesh = prim
            break
    if mesh is None:
        raise ValueError("no skinned mesh")
    api = UsdSkel.BindingAPI(mesh)
    k = api.GetJointIndicesPrimvar().GetElementSize()
    times = list(anim.GetTranslationsAttr().GetTimeSamples())
    if [str(p) for p in anim.GetJointsAttr().Get()] != paths:
        raise ValueError("the animation's joint order differs from the skeleton's")

    def tv(attr, t):
        return np.asarray(attr.Get(t), np.float64)

    rots = np.stack(
        [
            np.array([[q.GetReal(), *q.GetImaginary()] for q in anim.GetRotationsAttr().Get(t)])
            for t in times
        ]
    )
    return SkelData(
        stage=stage,
        skel_path=str(skel.GetPath()),
        anim_path=str(anim.GetPath()),
        mesh_path=str(mesh.GetPath()),
        names=[p.rsplit("/", 1)[-1] for p in paths],
        parents=np.asarray(topo.GetParentIndices(), np.int64),
        bind=np.array([np.array(m) for m in skel.GetBindTransformsAttr().Get()]),
        rest=np.array([np.array(m) for m in skel.GetRestTransformsAttr().Get()]),
        times=times,
        trans=np.stack([tv(anim.GetTranslationsAttr(), t) for t in times]),
        rots=rots,
        scales=np.stack([tv(anim.GetScalesAttr(), t) for t in times]),
        idx=np.asarray(api.GetJointIndicesPrimvar().Get(), np.int64).reshape(-1, k),
        w=np.asarray(api.GetJointWeightsPrimvar().Get(), np.float64).reshape(-1, k),
    )


def _paths(names: Sequence[str], parents: NDArray[np.int64]) -> list[str]:
    out: list[str] = []
    for j, n in enumerate(names):
        p = int(parents[j])
        out.append(n if p < 0 else f"{out[p]}/{n}")
    return out


def write_skel(data: SkelData, path: str | Path) -> Path:
    """Author ``data`` back onto its stage and export it to ``path`` (a flat ``.usda``).

    Example
    -------
    >>> import os, tempfile
    >>> from usdgarment.usd import read_body
    >>> import usdgarment as ug
    >>> data = read_skel(ug.resource_dir("rigs") / "makehuman.usda")
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     out = write_skel(rename_joints(data, {"Root": "root"}), os.path.join(folder, "a.usda"))
    ...     names = read_body(out).joint_names[:2]
    >>> names
    ('root', 'root/pelvis')
    """
    stage = data.stage
    paths = Vt.TokenArray(_paths(data.names, data.parents))
    skel = UsdSkel.Skeleton(stage.GetPrimAtPath(data.skel_path))
    skel.GetJointsAttr().Set(paths)
    skel.CreateJointNamesAttr().Set(Vt.TokenArray(list(data.names)))
    skel.GetBindTransformsAttr().Set(
        Vt.Matrix4dArray([Gf.Matrix4d(m.tolist()) for m in data.bind])
    )
    skel.GetRestTransformsAttr().Set(
        Vt.Matrix4dArray([Gf.Matrix4d(m.tolist()) for m in data.rest])
    )
    anim = UsdSkel.Animation(stage.GetPrimAtPath(data.anim_path))
    anim.GetJointsAttr().Set(paths)
    for attr in (anim.GetTranslationsAttr(), anim.GetRotationsAttr(), anim.GetScalesAttr()):
        attr.Clear()
    for i, t in enumerate(data.times):
        anim.GetTranslationsAttr().Set(
            Vt.Vec3fArray.FromNumpy(data.trans[i].astype(np.float32)), t
        )
        anim.GetRotationsAttr().Set(
            Vt.QuatfArray(
                [Gf.Quatf(float(q[0]), Gf.Vec3f(*q[1:].tolist())) for q in data.rots[i]]
            ),
            t,
        )
        anim.GetScalesAttr().Set(Vt.Vec3hArray([Gf.Vec3h(*s.tolist()) for s in data.scales[i]]), t)
    api = UsdSkel.BindingAPI(stage.GetPrimAtPath(data.mesh_path))
    k = data.idx.shape[1]
    api.GetJointIndicesPrimvar().Set(Vt.IntArray(data.idx.reshape(-1).astype(int).tolist()))
    api.GetJointWeightsPrimvar().Set(Vt.FloatArray(data.w.reshape(-1).astype(np.float32).tolist()))
    api.GetJointIndicesPrimvar().SetElementSize(k)
    api.GetJointWeightsPrimvar().SetElementSize(k)
    mesh_joints = UsdSkel.BindingAPI(stage.GetPrimAtPath(data.mesh_path)).GetJointsAttr()
    if mesh_joints and mesh_joints.HasAuthoredValue():
        mesh_joints.Clear()
    path = Path(path)
    stage.GetRootLayer().Export(str(path))
    return path


def rename_joints(data: SkelData, rename: Mapping[str, str] | Callable[[str], str]) -> SkelData:
    """New names (a mapping, names not in it kept, or a function of the old name).

    Example
    -------
    >>> import usdgarment as ug
    >>> data = read_skel(ug.resource_dir("rigs") / "makehuman.usda")
    >>> rename_joints(data, {"Root": "root"}).names[:2]
    ['root', 'pelvis']
    """
    fn = rename if callable(rename) else (lambda n: rename.get(n, n))
    data.names = [fn(n) for n in data.names]
    if len(set(data.names)) != len(data.names):
        raise ValueError("renamed joints are not unique")
    return data


def _top_k(dense: NDArray[np.float64], k: int) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    order = np.argsort(-dense, axis=1, kind="stable")[:, :k]
    w = np.take_along_axis(dense, order, axis=1)
    w = w / w.sum(axis=1, keepdims=True)
    return np.where(w > 0, order, 0).astype(np.int64), w


def _dense(data: SkelData, J: int) -> NDArray[np.float64]:
    out = np.zeros((len(data.idx), J))
    rows = np.repeat(np.arange(len(data.idx)), data.idx.shape[1])
    np.add.at(out, (rows, data.idx.ravel()), data.w.ravel())
    return out


def drop_joints(data: SkelData, drop: Callable[[str], bool]) -> SkelData:
    """Remove the joints whose name ``drop`` accepts, with all their descendants (their
    skin weights go to the nearest kept ancestor); ``data`` is edited in place and returned.

    Example
    -------
    >>> import usdgarment as ug
    >>> data = read_skel(ug.resource_dir("rigs") / "makehuman.usda")
    >>> data = drop_joints(data, lambda name: name == "thigh_l")  # edits data, returns it
    >>> len(data.names), [n for n in ("thigh_l", "calf_l", "foot_l", "ball_l") if n in data.names]
    (49, [])
    """
    J = len(data.names)
    gone = np.zeros(J, bool)
    for j in range(J):
        p = int(data.parents[j])
        gone[j] = drop(data.names[j]) or (p >= 0 and gone[p])
    keep = np.flatnonzero(~gone)
    target = np.arange(J)
    for j in range(J):  # parents first: a dropped joint's weights go to its kept ancestor
        if gone[j]:
            target[j] = target[data.parents[j]]
    new_index = np.full(J, -1)
    new_index[keep] = np.arange(len(keep))
    dense = _dense(data, J)
    merged = np.zeros((len(dense), len(keep)))
    np.add.at(merged.T, new_index[target], dense.T)
    data.idx, data.w = _top_k(merged, data.idx.shape[1])
    data.names = [data.names[j] for j in keep]
    data.parents = np.array(
        [new_index[data.parents[j]] if data.parents[j] >= 0 else -1 for j in keep]
    )
    data.bind, data.rest = data.bind[keep], data.rest[keep]
    data.trans, data.rots, data.scales = (
        data.trans[:, keep],
        data.rots[:, keep],
        data.scales[:, keep],
    )
    return data


def _translate(t: NDArray[np.float64]) -> NDArray[np.float64]:
    M = np.eye(4)
    M[3, :3] = t
    return M


def _insert(data: SkelData, at: int, name: str, parent: int, local: NDArray, anim_t: NDArray):
    """Insert joint ``name`` at index ``at`` (after its parent) with local rest ``local``."""
    bind = local @ data.bind[parent]
    old_to_new = np.array([i if i < at else i + 1 for i in range(len(data.names))])
    parents = [int(old_to_new[p]) if p >= 0 else -1 for p in data.parents]
    parents.insert(at, int(old_to_new[parent]))
    data.names.insert(at, name)
    data.parents = np.array(parents, np.int64)
    data.bind = np.insert(data.bind, at, bind, axis=0)
    data.rest = np.insert(data.rest, at, local, axis=0)
    data.trans = np.insert(data.trans, at, anim_t, axis=1)
    data.rots = np.insert(data.rots, at, np.array([1.0, 0, 0, 0]), axis=1)
    data.scales = np.insert(data.scales, at, np.ones(3), axis=1)
    data.idx = old_to_new[data.idx]
    return old_to_new


def insert_joints(
    data: SkelData,
    twists: Sequence[tuple[str, str, int]] = (),
    ends: Sequence[str] = (),
    points: NDArray[np.float64] | None = None,
) -> SkelData:
    """Insert twist joints and end joints.

    twists : (joint, child, count): ``count`` twist joints evenly along the bone from
        ``joint`` to ``child``, named ``<joint>_twist<i>``; vertices dominated by ``joint``
        take their weight to the twist joint of their stretch of the bone (needs
        ``points``, the mesh's rest points in stage units; without it no weight moves).
    ends : joints that get an unweighted leaf ``<joint>_end``, one bone length beyond.

    Example
    -------
    >>> import usdgarment as ug
    >>> data = read_skel(ug.resource_dir("rigs") / "makehuman.usda")  # 53 joints
    >>> data = insert_joints(data, twists=[("upperarm_l", "lowerarm_l", 2)], ends=["head"])
    >>> len(data.names), [n for n in data.names if "twist" in n or n.endswith("_end")]
    (56, ['upperarm_l_twist1', 'upperarm_l_twist2', 'head_end'])
    """
    for joint, child, count in twists:
        j = data.names.index(joint)
        c = data.names.index(child)
        if data.parents[c] != j:
            raise ValueError(f"{child} is not a child of {joint}")
        t_rest = data.rest[c, 3, :3].copy()
        t_anim = data.trans[:, c].copy()
        head = data.bind[j, 3, :3].copy()
        bone = data.bind[c, 3, :3] - head
        step = 1.0 / (count + 1)
        seg = None
        if points is not None:
            dominant = np.argmax(_dense(data, len(data.names)), axis=1)
            s = (np.asarray(points, np.float64) - head) @ bone / float(bone @ bone)
            seg = np.where(dominant == j, np.clip(np.floor(s / step), 0, count), 0).astype(int)
        prev = j
        made = []
        for i in range(count):
            at = prev + 1
            _insert(
                data, at, f"{joint}_twist{i + 1}", prev, _translate(t_rest * step), t_anim * step
            )
            made.append(at)
            prev = at
        j = data.names.index(joint)
        if seg is not None:
            for i, new in enumerate(made):
                rows = seg == i + 1
                data.idx[rows] = np.where(data.idx[rows] == j, new, data.idx[rows])
        c = data.names.index(child)
        data.parents[c] = prev
        data.rest[c, 3, :3] = t_rest * step
        data.trans[:, c] = t_anim * step
    for joint in ends:
        j = data.names.index(joint)
        length = float(np.linalg.norm(data.rest[j, 3, :3])) or 1.0
        local = _translate(np.array([0.0, length, 0.0]))
        _insert(data, j + 1, f"{joint}_end", j, local, np.tile(local[3, :3], (len(data.times), 1)))
    return data
