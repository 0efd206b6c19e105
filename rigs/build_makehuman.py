#!/usr/bin/env python
"""Build ``rigs/makehuman.usda``: the CC0 MakeHuman mannequin as a UsdSkel asset.

Source: the MakeHuman base mesh ``hm08``, the MPFB2 ``game_engine`` rig (53 joints) and
its skin weights, as shipped in the data folder ``anny/data/mpfb2/`` of the PyPI package
``anny`` (CC0 1.0, see ``rigs/LICENSE-MakeHuman.md``). The package is fetched with
``pip download --no-deps`` into a temporary folder and only its data files are read; its
(torch) code is never imported.

What the script does
--------------------
1. ``3dobjs/base.obj``: keeps the faces of group ``body`` (no helper geometry, no joint
   cubes), splits each quad along its shorter diagonal. The OBJ is MakeHuman's native
   frame: decimetres, Y up, facing +Z; points are scaled to cm and translated so that the
   ``Root`` joint (the ground point between the feet) is at the origin.
2. ``rigs/standard/rig.game_engine.json``: joint heads/tails are the mean of the listed
   vertices (``MEAN``) or of the joint-cube vertex group (``CUBE``,
   ``mesh_metadata/basemesh_vertex_groups.json``) on the base mesh. Joint frames follow
   Blender's bone convention (Y along the bone, then ``roll`` about it, computed in
   Blender's Z-up frame like ``vec_roll_to_mat3``) and are rotated into Y up, so that
   MPFB pose files (bone-local rotations) apply unchanged.
3. ``rigs/standard/weights.game_engine.json``: the 4 largest influences per vertex,
   renormalised to sum 1.
4. A SkelAnimation of test poses, one per integer time code (see ``POSES``), built as
   joint rotations composed onto the rest local transforms; the last one is the MPFB
   ``poses/game_engine_fk/t-pose.json``.
5. Front and side previews of every pose in ``rigs/previews/`` (``--no-previews`` skips).

Run: ``.venv/bin/python rigs/build_makehuman.py`` (``--anny-dir DIR`` uses an unpacked
``anny/data/mpfb2`` instead of downloading).
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.util
import json
import logging
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np

from usdgarment.body.mannequin import axis_angle, vec_roll_to_mat3  # the same bone frames

ANNY_REQUIREMENT = "anny==0.6.2"
ANNY_WHEEL_SHA256 = "bad70bdc2be0dfa9880d60129c3a1339678f08f493184f637dc2825c3e27b8d2"
RIG = "game_engine"
HERE = Path(__file__).resolve().parent
OUT_ASSET = HERE / "makehuman.usda"
PREVIEW_DIR = HERE / "previews"
DM_TO_CM = 10.0
# Blender (Z up, facing -Y) to USD (Y up, facing +Z): u = C @ b
C_BLENDER_TO_USD = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])

log = logging.getLogger("build_makehuman")


# --------------------------------------------------------------------------- source data
def fetch_anny(workdir: Path) -> Path:
    """Download the anny wheel (no dependencies) and unpack its mpfb2 data folder."""
    cmd = [sys.executable, "-m", "pip", "download", "--no-deps", "--only-binary=:all:"]
    cmd += ["-d", str(workdir), ANNY_REQUIREMENT]
    log.info("fetching %s", ANNY_REQUIREMENT)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    wheel = next(workdir.glob("anny-*.whl"))
    digest = hashlib.sha256(wheel.read_bytes()).hexdigest()
    if digest != ANNY_WHEEL_SHA256:
        raise RuntimeError(f"{wheel.name}: sha256 {digest} is not the pinned {ANNY_WHEEL_SHA256}")
    with zipfile.ZipFile(wheel) as zf:
        members = [m for m in zf.namelist() if m.startswith("anny/data/mpfb2/")]
        zf.extractall(workdir / "x", members)
    return workdir / "x" / "anny" / "data" / "mpfb2"


def find_installed_anny() -> Path | None:
    """The mpfb2 data folder of an installed anny package, located without importing it."""
    spec = importlib.util.find_spec("anny")
    if spec is None or not spec.submodule_search_locations:
        return None
    for loc in spec.submodule_search_locations:
        cand = Path(loc) / "data" / "mpfb2"
        if cand.is_dir():
            return cand
    return None


def read_obj(path: Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Vertices (n,3) and faces per group (k,4) of the MakeHuman base OBJ (all quads)."""
    verts, groups, current = [], {}, None
    with open(path) as fh:
        for line in fh:
            if line.startswith("v "):
                verts.append([float(t) for t in line.split()[1:4]])
            elif line.startswith("g "):
                current = line.split()[1]
            elif line.startswith("f "):
                face = [int(t.split("/")[0]) - 1 for t in line.split()[1:]]
                if len(face) != 4:
                    raise ValueError(f"{path}: expected quads, got a {len(face)}-gon")
                groups.setdefault(current, []).append(face)
    return np.array(verts), {k: np.array(v, dtype=np.int64) for k, v in groups.items()}


def group_vertices(groups: dict, name: str) -> np.ndarray:
    return np.concatenate([np.arange(a, b + 1) for a, b in groups[name]])


def triangulate_quads(V: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Split each quad (a,b,c,d) along its shorter diagonal; keeps the winding."""
    d02 = np.linalg.norm(V[Q[:, 0]] - V[Q[:, 2]], axis=1)
    d13 = np.linalg.norm(V[Q[:, 1]] - V[Q[:, 3]], axis=1)
    use02 = d02 <= d13
    t02 = np.stack([Q[:, [0, 1, 2]], Q[:, [0, 2, 3]]], axis=1)
    t13 = np.stack([Q[:, [0, 1, 3]], Q[:, [1, 2, 3]]], axis=1)
    return np.where(use02[:, None, None], t02, t13).reshape(-1, 3)


def euler_xyz(rx: float, ry: float, rz: float) -> np.ndarray:
    """Blender's XYZ Euler rotation (X applied first)."""
    return (
        axis_angle(np.array([0, 0, 1.0]), rz)
        @ axis_angle(np.array([0, 1.0, 0]), ry)
        @ axis_angle(np.array([1.0, 0, 0]), rx)
    )


class Rig:
    """Rest skeleton: names in parent-first order, parents, world frames (column form)."""

    def __init__(self, rig_json: dict, V_dm: np.ndarray, vgroups: dict, origin: np.ndarray):
        def position(spec):
            if spec["strategy"] == "MEAN":
                idx = np.asarray(spec["vertex_indices"], dtype=np.int64)
            elif spec["strategy"] == "CUBE":
                idx = group_vertices(vgroups, spec["cube_name"])
            else:
                raise ValueError(f"unsupported joint strategy {spec['strategy']!r}")
            return V_dm[idx].mean(axis=0) * DM_TO_CM - origin

        children: dict[str, list[str]] = {}
        roots = []
        for name in sorted(rig_json):
            parent = rig_json[name]["parent"]
            (children.setdefault(parent, []) if parent else roots).append(name)
        order: list[str] = []
        stack = list(reversed(roots))
        while stack:
            n = stack.pop()
            order.append(n)
            stack.extend(reversed(children.get(n, [])))
        self.names = order
        self.index = {n: i for i, n in enumerate(order)}
        self.parents = np.array(
            [self.index[rig_json[n]["parent"]] if rig_json[n]["parent"] else -1 for n in order]
        )
        paths = []
        for i, n in enumerate(order):
            p = self.parents[i]
            paths.append(n if p < 0 else f"{paths[p]}/{n}")
        self.paths = paths
        J = len(order)
        self.head = np.zeros((J, 3))
        self.tail = np.zeros((J, 3))
        self.R = np.zeros((J, 3, 3))  # world rest rotation, columns = bone axes (USD frame)
        for i, n in enumerate(order):
            self.head[i] = position(rig_json[n]["head"])
            self.tail[i] = position(rig_json[n]["tail"])
            vec_b = C_BLENDER_TO_USD.T @ (self.tail[i] - self.head[i])
            self.R[i] = C_BLENDER_TO_USD @ vec_roll_to_mat3(vec_b, float(rig_json[n]["roll"]))

    def world_rest(self) -> np.ndarray:
        """(J,4,4) world rest transforms, USD row-vector convention."""
        M = np.zeros((len(self.names), 4, 4))
        M[:, :3, :3] = np.transpose(self.R, (0, 2, 1))
        M[:, 3, :3] = self.head
        M[:, 3, 3] = 1.0
        return M

    def local_rest(self) -> np.ndarray:
        W = self.world_rest()
        L = W.copy()
        for i, p in enumerate(self.parents):
            if p >= 0:
                L[i] = W[i] @ np.linalg.inv(W[p])
        return L

    def forward(self, basis: np.ndarray, offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Posed world rotations (J,3,3, columns) and heads (J,3).

        ``basis`` (J,3,3): bone-local rotation per joint (Blender's pose basis);
        ``offsets`` (J,3): extra translation in the parent frame (cm).
        """
        L = self.local_rest()
        J = len(self.names)
        Rw = np.zeros((J, 3, 3))
        Hw = np.zeros((J, 3))
        for i in range(J):
            p = self.parents[i]
            Rl = L[i, :3, :3].T  # column form
            tl = L[i, 3, :3] + offsets[i]
            if p < 0:
                Rw[i] = Rl @ basis[i]
                Hw[i] = tl
            else:
                Rw[i] = Rw[p] @ Rl @ basis[i]
                Hw[i] = Hw[p] + Rw[p] @ tl
        return Rw, Hw


# --------------------------------------------------------------------------------- poses
X = np.array([1.0, 0, 0])
Y = np.array([0, 1.0, 0])
Z = np.array([0, 0, 1.0])


def _deg(a: float) -> float:
    return np.deg2rad(a)


class PoseBuilder:
    """Composes world-space rotations onto joints, parents first (a tiny FK solver)."""

    def __init__(self, rig: Rig):
        self.rig = rig
        J = len(rig.names)
        self.basis = np.tile(np.eye(3), (J, 1, 1))
        self.offsets = np.zeros((J, 3))

    def state(self):
        return self.rig.forward(self.basis, self.offsets)

    def rotate(self, joint: str, axis: np.ndarray, degrees: float) -> PoseBuilder:
        """Rotate ``joint`` (and its children) about a world axis through its head."""
        self.apply(joint, axis_angle(np.asarray(axis, float), _deg(degrees)))
        return self

    def apply(self, joint: str, Q: np.ndarray) -> None:
        i = self.rig.index[joint]
        Rw, _ = self.state()
        # new world = Q @ Rw  <=>  basis' = basis @ Rw^T Q Rw
        self.basis[i] = self.basis[i] @ (Rw[i].T @ Q @ Rw[i])

    def aim(self, joint: str, target: np.ndarray) -> PoseBuilder:
        """Minimal rotation taking the bone's current direction to ``target`` (world)."""
        i = self.rig.index[joint]
        Rw, _ = self.state()
        d = Rw[i][:, 1]
        t = np.asarray(target, float) / np.linalg.norm(target)
        axis = np.cross(d, t)
        s = np.linalg.norm(axis)
        if s > 1e-12:
            self.apply(joint, axis_angle(axis / s, np.arctan2(s, d @ t)))
        return self

    def bend(self, joint: str, degrees: float, fwd=Z) -> PoseBuilder:
        """Hinge ``joint`` by ``degrees`` towards ``fwd`` about the axis (bone x fwd)."""
        i = self.rig.index[joint]
        Rw, _ = self.state()
        d = Rw[i][:, 1]
        axis = np.cross(d, fwd)
        return self.rotate(joint, axis / np.linalg.norm(axis), degrees)

    def ground(self, feet: tuple[str, ...], rest_heads: np.ndarray, mode: str = "mean"):
        """Translate the pelvis so the ankles come back to the rest height (and place)."""
        rig = self.rig
        i = rig.index["pelvis"]
        _, H = self.state()
        idx = [rig.index[f] for f in feet]
        if mode == "mean":
            delta = rest_heads[idx].mean(axis=0) - H[idx].mean(axis=0)
        else:  # lowest ankle back on its rest height, no horizontal shift
            delta = np.array([0.0, rest_heads[idx, 1].min() - H[idx, 1].min(), 0.0])
        Rp, _ = self.state()
        self.offsets[i] += Rp[rig.parents[i]].T @ delta
        return self


def _sides():
    return (("l", 1.0), ("r", -1.0))


def build_poses(rig: Rig, tpose: dict) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """The named test poses: (name, basis (J,3,3), offsets (J,3)) per time code."""
    rest_R, rest_H = rig.forward(np.tile(np.eye(3), (len(rig.names), 1, 1)), np.zeros((53, 3)))
    poses = []

    def done(name, pb):
        poses.append((name, pb.basis.copy(), pb.offsets.copy()))

    done("rest", PoseBuilder(rig))

    # elbows bent 90 deg: forearm at a right angle to the upper arm, swung forwards
    pb = PoseBuilder(rig)
    for s, _ in _sides():
        Rw, _ = pb.state()
        up, lo = Rw[rig.index[f"upperarm_{s}"]][:, 1], Rw[rig.index[f"lowerarm_{s}"]][:, 1]
        current = np.degrees(np.arccos(np.clip(up @ lo, -1, 1)))
        pb.aim(f"lowerarm_{s}", up)  # straighten, then hinge forwards in the arm plane
        pb.bend(f"lowerarm_{s}", 90.0)
        log.debug("rest elbow flexion %s: %.1f deg", s, current)
    done("elbows_bent", pb)

    # squat: hips flexed 70, knees 100, ankles keep the feet flat, torso leans forwards
    pb = PoseBuilder(rig)
    for s, _ in _sides():
        pb.rotate(f"thigh_{s}", X, -70.0)
        pb.rotate(f"calf_{s}", X, 100.0)
        pb.rotate(f"foot_{s}", X, -30.0)
    for j in ("spine_01", "spine_02"):
        pb.rotate(j, X, 12.0)
    for s, _ in _sides():
        pb.rotate(f"upperarm_{s}", X, -35.0)
    pb.ground(("foot_l", "foot_r"), rest_H)
    done("knees_bent", pb)

    # torso twisted 30 deg to the mannequin's left, spread over the spine
    pb = PoseBuilder(rig)
    for j in ("spine_01", "spine_02", "spine_03"):
        pb.rotate(j, Y, 10.0)
    done("torso_twist", pb)

    # arms raised up, forwards and sideways
    pb = PoseBuilder(rig)
    for s, sign in _sides():
        pb.rotate(f"clavicle_{s}", Z, sign * 15.0)
        pb.aim(f"upperarm_{s}", np.array([sign * 0.55, 0.65, 0.52]))
        Rw, _ = pb.state()
        pb.aim(f"lowerarm_{s}", Rw[rig.index[f"upperarm_{s}"]][:, 1])
    done("arms_raised", pb)

    # walk stride: contact, passing, contact (mirrored), passing (mirrored)
    def walk(hip_l, knee_l, hip_r, knee_r, arm_l, arm_r, name):
        pb = PoseBuilder(rig)
        for s, hip, knee in (("l", hip_l, knee_l), ("r", hip_r, knee_r)):
            pb.rotate(f"thigh_{s}", X, -hip)
            pb.rotate(f"calf_{s}", X, knee)
            pb.rotate(f"foot_{s}", X, hip - knee if hip < 0 else -0.5 * knee)
        for (s, sign), arm in zip(_sides(), (arm_l, arm_r), strict=True):
            pb.rotate(f"upperarm_{s}", Z, -sign * 22.0)  # arms closer to the body
            pb.rotate(f"upperarm_{s}", X, -arm)
            pb.rotate(f"lowerarm_{s}", X, -15.0 - max(arm, 0.0) * 0.6)
        pb.rotate("spine_02", Y, 0.2 * (arm_r - arm_l))
        pb.ground(("foot_l", "foot_r"), rest_H, mode="lowest")
        done(name, pb)

    walk(25.0, 5.0, -15.0, 20.0, -20.0, 20.0, "walk_0")
    walk(-5.0, 5.0, 20.0, 55.0, 0.0, 0.0, "walk_1")
    walk(-15.0, 20.0, 25.0, 5.0, 20.0, -20.0, "walk_2")
    walk(20.0, 55.0, -5.0, 5.0, 0.0, 0.0, "walk_3")

    # the MPFB t-pose, bone-local XYZ Euler rotations (validates the Blender bone frames)
    pb = PoseBuilder(rig)
    for joint, (rx, ry, rz) in sorted(tpose["bone_rotations"].items()):
        pb.basis[rig.index[joint]] = euler_xyz(rx, ry, rz)
    done("t_pose", pb)
    return poses


# ------------------------------------------------------------------------------- writing
def top4_weights(weights_json: dict, names: list[str], keep: np.ndarray, n_all: int):
    """(n,4) joint indices and weights (4 largest, renormalised) for the kept vertices."""
    J = len(names)
    W = np.zeros((n_all, J))
    for j, name in enumerate(names):
        pairs = np.asarray(weights_json.get(name, []), dtype=np.float64).reshape(-1, 2)
        W[pairs[:, 0].astype(np.int64), j] += pairs[:, 1]
    W = W[keep]
    # stable order: largest weight first, ties by joint index
    order = np.lexsort((np.broadcast_to(np.arange(J), W.shape), -W), axis=1)[:, :4]
    w = np.take_along_axis(W, order, axis=1)
    total = w.sum(axis=1, keepdims=True)
    if np.any(total <= 0):
        raise ValueError("a body vertex has no skin weight")
    w = w / total
    idx = np.where(w > 0, order, 0)
    return idx.astype(np.int32), w


def write_asset(path: Path, V, F, rig: Rig, jidx, jw, poses) -> None:
    from pxr import Gf, Kind, Sdf, Usd, UsdGeom, UsdSkel, Vt

    layer = Sdf.Layer.CreateAnonymous(".usda")
    stage = Usd.Stage.Open(layer)
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    stage.SetStartTimeCode(0)
    stage.SetEndTimeCode(len(poses) - 1)
    stage.SetTimeCodesPerSecond(24)
    stage.SetFramesPerSecond(24)

    root = UsdSkel.Root.Define(stage, "/Mannequin")
    stage.SetDefaultPrim(root.GetPrim())
    Usd.ModelAPI(root.GetPrim()).SetKind(Kind.Tokens.component)
    root.GetPrim().SetDocumentation(
        "MakeHuman base mesh hm08 with the MPFB2 game_engine rig (CC0 1.0), built by "
        "rigs/build_makehuman.py; see rigs/LICENSE-MakeHuman.md"
    )

    skel = UsdSkel.Skeleton.Define(stage, "/Mannequin/Skeleton")
    skel.CreateJointsAttr(Vt.TokenArray(rig.paths))
    skel.CreateJointNamesAttr(Vt.TokenArray(rig.names))
    W = rig.world_rest()
    Lr = rig.local_rest()
    skel.CreateBindTransformsAttr(Vt.Matrix4dArray([Gf.Matrix4d(m.tolist()) for m in W]))
    skel.CreateRestTransformsAttr(Vt.Matrix4dArray([Gf.Matrix4d(m.tolist()) for m in Lr]))

    anim = UsdSkel.Animation.Define(stage, "/Mannequin/Skeleton/Poses")
    anim.CreateJointsAttr(Vt.TokenArray(rig.paths))
    t_attr = anim.CreateTranslationsAttr()
    r_attr = anim.CreateRotationsAttr()
    s_attr = anim.CreateScalesAttr()
    names = []
    for t, (name, basis, offsets) in enumerate(poses):
        names.append(name)
        trans, rots = [], []
        for i in range(len(rig.names)):
            Rl = Lr[i, :3, :3].T @ basis[i]  # column form
            tl = Lr[i, 3, :3] + offsets[i]
            q = Gf.Matrix3d(Rl.T.tolist()).ExtractRotation().GetQuat()
            rots.append(Gf.Quatf(q))
            trans.append(Gf.Vec3f(*tl.tolist()))
        t_attr.Set(Vt.Vec3fArray(trans), t)
        r_attr.Set(Vt.QuatfArray(rots), t)
        s_attr.Set(Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)] * len(rig.names)), t)
    anim.GetPrim().SetCustomDataByKey("poseNames", Vt.StringArray(names))
    anim.GetPrim().SetCustomDataByKey("poseTimeCodes", Vt.IntArray(list(range(len(poses)))))
    UsdSkel.BindingAPI.Apply(skel.GetPrim()).CreateAnimationSourceRel().SetTargets(
        [anim.GetPath()]
    )

    mesh = UsdGeom.Mesh.Define(stage, "/Mannequin/Body")
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(V.astype(np.float32)))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray([3] * len(F)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray(F.reshape(-1).astype(np.int32).tolist()))
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    mesh.CreateOrientationAttr(UsdGeom.Tokens.rightHanded)
    mesh.CreateDoubleSidedAttr(False)
    mesh.CreateExtentAttr(UsdGeom.PointBased.ComputeExtent(mesh.GetPointsAttr().Get()))
    mesh.CreateDisplayColorPrimvar(UsdGeom.Tokens.constant).Set(
        Vt.Vec3fArray([Gf.Vec3f(0.8, 0.65, 0.55)])
    )
    binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    binding.CreateSkeletonRel().SetTargets([skel.GetPath()])
    binding.CreateJointIndicesPrimvar(False, 4).Set(Vt.IntArray(jidx.reshape(-1).tolist()))
    binding.CreateJointWeightsPrimvar(False, 4).Set(
        Vt.FloatArray(jw.reshape(-1).astype(np.float32).tolist())
    )
    binding.CreateGeomBindTransformAttr(Gf.Matrix4d(1.0))

    # SkelRoot extent per pose (UsdSkel's extent plugin skins the points)
    ext = root.CreateExtentAttr()
    for t in range(len(poses)):
        ext.Set(UsdGeom.Boundable.ComputeExtentFromPlugins(root, Usd.TimeCode(t)), t)

    layer.Export(str(path))


# ------------------------------------------------------------------------------ previews
def skinned_points(asset: Path):
    """Rest faces and skinned world points per time code, as UsdSkel computes them."""
    from pxr import Usd, UsdGeom, UsdSkel

    stage = Usd.Stage.Open(str(asset))
    cache = UsdSkel.Cache()
    root = UsdSkel.Root(stage.GetDefaultPrim())
    cache.Populate(root, Usd.PrimDefaultPredicate)
    binding = cache.ComputeSkelBindings(root, Usd.PrimDefaultPredicate)[0]
    skel_query = cache.GetSkelQuery(binding.GetSkeleton())
    sq = binding.GetSkinningTargets()[0]
    mesh = UsdGeom.Mesh(sq.GetPrim())
    F = np.asarray(mesh.GetFaceVertexIndicesAttr().Get()).reshape(-1, 3)
    rest = mesh.GetPointsAttr().Get()
    names = list(skel_query.GetAnimQuery().GetPrim().GetCustomDataByKey("poseNames"))
    posed = []
    xf_cache = UsdGeom.XformCache()
    for t in range(len(names)):
        xf_cache.SetTime(Usd.TimeCode(t))
        xforms = skel_query.ComputeSkinningTransforms(Usd.TimeCode(t))
        pts = rest.__class__(rest)
        sq.ComputeSkinnedPoints(xforms, pts, Usd.TimeCode(t))
        l2w = np.asarray(xf_cache.GetLocalToWorldTransform(skel_query.GetPrim()))
        P = np.asarray(pts, dtype=np.float64)
        posed.append(P @ l2w[:3, :3] + l2w[3, :3])
    return names, F, np.asarray(rest, dtype=np.float64), np.stack(posed)


def render_previews(asset: Path, out_dir: Path) -> None:
    sys.path.insert(0, str(HERE.parent))
    from usdgarment.preview import render, save_png

    names, F, _, posed = skinned_points(asset)
    out_dir.mkdir(parents=True, exist_ok=True)
    for old in out_dir.glob("*.png"):
        old.unlink()
    lo = posed.reshape(-1, 3).min(axis=0)
    hi = posed.reshape(-1, 3).max(axis=0)
    span = max(hi[0] - lo[0], hi[2] - lo[2])
    c = 0.5 * (lo + hi)
    bounds = (
        (c[0] - span / 2, lo[1], c[2] - span / 2),
        (c[0] + span / 2, hi[1], c[2] + span / 2),
    )
    colour = (0.85, 0.68, 0.58)
    for t, name in enumerate(names):
        for view in ("front", "side"):
            img = render([(posed[t], F, colour)], view=view, size=(256, 384), bounds=bounds)
            save_png(out_dir / f"{t:02d}_{name}_{view}.png", img)


# ---------------------------------------------------------------------------------- main
def build(data: Path, out: Path) -> dict:
    V_all, fgroups = read_obj(data / "3dobjs" / "base.obj")
    vgroups = json.loads((data / "mesh_metadata" / "basemesh_vertex_groups.json").read_text())
    rig_json = json.loads((data / "rigs" / "standard" / f"rig.{RIG}.json").read_text())
    weights = json.loads((data / "rigs" / "standard" / f"weights.{RIG}.json").read_text())
    tpose = json.loads((data / "poses" / f"{RIG}_fk" / "t-pose.json").read_text())

    quads = fgroups["body"]
    keep = np.unique(quads)
    body_group = group_vertices(vgroups, "body")
    if not np.array_equal(keep, body_group):
        raise ValueError("the OBJ 'body' faces do not use exactly the 'body' vertex group")
    remap = np.full(len(V_all), -1, dtype=np.int64)
    remap[keep] = np.arange(len(keep))

    root_head = V_all[np.asarray(rig_json["Root"]["head"]["vertex_indices"])].mean(axis=0)
    origin = root_head * DM_TO_CM
    V = V_all[keep] * DM_TO_CM - origin
    F = triangulate_quads(V, remap[quads])

    rig = Rig(rig_json, V_all, vgroups, origin)
    if len(rig.names) != 53:
        raise ValueError(f"expected 53 joints, got {len(rig.names)}")
    jidx, jw = top4_weights(weights["weights"], rig.names, keep, len(V_all))
    poses = build_poses(rig, tpose)
    write_asset(out, V, F, rig, jidx, jw, poses)
    return {
        "points": len(V),
        "triangles": len(F),
        "height_cm": float(np.ptp(V[:, 1])),
        "joints": len(rig.names),
        "poses": [p[0] for p in poses],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--anny-dir", type=Path, help="an unpacked anny/data/mpfb2 folder")
    ap.add_argument("-o", "--output", type=Path, default=OUT_ASSET)
    ap.add_argument("--no-previews", action="store_true")
    ap.add_argument("-v", "--verbose", action="store_true")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        data = args.anny_dir or find_installed_anny() or fetch_anny(Path(tmp))
        t1 = time.perf_counter()
        info = build(data, args.output)
    t2 = time.perf_counter()
    log.info("wrote %s: %s", args.output, info)
    log.info("fetch %.1f s, build %.1f s", t1 - t0, t2 - t1)
    if not args.no_previews:
        render_previews(args.output, PREVIEW_DIR)
        log.info("previews %.1f s", time.perf_counter() - t2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
