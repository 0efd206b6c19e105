"""A procedural capsule mannequin for fast tests (numpy only, no asset on disk).

About 170 cm tall, in the A pose, cm, Y up, facing +Z (its left is +X), with a skeleton
named like the MakeHuman ``game_engine`` rig (``root``, ``pelvis``, ``spine_01`` ...,
``upperarm_l``, ``lowerarm_l``, ``thigh_l``, ``calf_l`` ...) and smooth skin weights with
4 influences per point. It stands in for the MakeHuman mannequin of ``rigs/`` wherever a
test needs a skinned body quickly (the sketch stage's distance field, Sec. 3; the posing
of the folds, Sec. 6).

The surface is a union of closed, overlapping capsules (each one watertight, the union is
not welded): a point is inside the body when it is inside any capsule. Sign tests that use
a winding number (inside when >= 0.5) work on it; ray-parity tests do not, in the overlaps.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

# (name, parent, world position in cm) of every joint; all joint frames are axis-aligned.
_JOINTS = (
    ("root", None, (0.0, 0.0, 0.0)),
    ("pelvis", "root", (0.0, 95.0, 0.0)),
    ("spine_01", "pelvis", (0.0, 105.0, 0.0)),
    ("spine_02", "spine_01", (0.0, 118.0, 0.0)),
    ("spine_03", "spine_02", (0.0, 131.0, 0.0)),
    ("neck_01", "spine_03", (0.0, 145.0, 0.0)),
    ("head", "neck_01", (0.0, 152.0, 0.0)),
    ("clavicle_l", "spine_03", (3.0, 140.0, 0.0)),
    ("upperarm_l", "clavicle_l", (17.0, 140.0, 0.0)),
    ("lowerarm_l", "upperarm_l", (36.8, 120.2, 0.0)),
    ("hand_l", "lowerarm_l", (54.5, 102.5, 0.0)),
    ("clavicle_r", "spine_03", (-3.0, 140.0, 0.0)),
    ("upperarm_r", "clavicle_r", (-17.0, 140.0, 0.0)),
    ("lowerarm_r", "upperarm_r", (-36.8, 120.2, 0.0)),
    ("hand_r", "lowerarm_r", (-54.5, 102.5, 0.0)),
    ("thigh_l", "pelvis", (9.0, 92.0, 0.0)),
    ("calf_l", "thigh_l", (9.0, 50.0, 0.0)),
    ("foot_l", "calf_l", (9.0, 8.0, 0.0)),
    ("thigh_r", "pelvis", (-9.0, 92.0, 0.0)),
    ("calf_r", "thigh_r", (-9.0, 50.0, 0.0)),
    ("foot_r", "calf_r", (-9.0, 8.0, 0.0)),
)

# Capsules: (segment start, segment end, cross-section radii (r1, r2), cap radius,
# skinning nodes as (joint, fraction along the segment)). Between two consecutive nodes
# the weights blend smoothly (smoothstep) from one joint to the next.
_CAPSULES = (
    ((-6.0, 93.0, 0.0), (6.0, 93.0, 0.0), (11.0, 10.5), 11.0, (("pelvis", 0.5),)),
    (
        (0.0, 101.0, 0.0),
        (0.0, 134.0, 0.0),
        (15.0, 10.0),
        10.0,
        (("pelvis", -0.18), ("spine_01", 0.32), ("spine_02", 0.71), ("spine_03", 1.12)),
    ),
    (
        (0.0, 142.0, 0.0),
        (0.0, 152.0, 0.0),
        (5.5, 5.5),
        5.5,
        (("spine_03", -0.3), ("neck_01", 0.6), ("head", 1.3)),
    ),
    ((0.0, 158.0, 0.0), (0.0, 161.0, 0.0), (9.0, 10.0), 9.0, (("neck_01", -0.9), ("head", 0.3))),
)


def _limb_capsules(side: str, sx: float) -> tuple:
    s = "_" + side
    shoulder, elbow = (sx * 17.0, 140.0, 0.0), (sx * 36.8, 120.2, 0.0)
    hand_end = (sx * 62.3, 94.7, 0.0)
    return (
        (
            shoulder,
            elbow,
            (5.2, 5.2),
            5.2,
            (("clavicle" + s, -0.3), ("upperarm" + s, 0.5), ("lowerarm" + s, 1.45)),
        ),
        (
            elbow,
            hand_end,
            (4.2, 4.2),
            4.2,
            (("upperarm" + s, -0.5), ("lowerarm" + s, 0.35), ("hand" + s, 0.85)),
        ),
        (
            (sx * 9.0, 92.0, 0.0),
            (sx * 9.0, 50.0, 0.0),
            (7.5, 7.5),
            7.5,
            (("pelvis", -0.2), ("thigh" + s, 0.5), ("calf" + s, 1.5)),
        ),
        (
            (sx * 9.0, 50.0, 0.0),
            (sx * 9.0, 8.0, 0.0),
            (5.5, 5.5),
            5.5,
            (("thigh" + s, -0.5), ("calf" + s, 0.5), ("foot" + s, 1.15)),
        ),
        (
            (sx * 9.0, 4.5, -3.0),
            (sx * 9.0, 4.5, 13.0),
            (4.0, 4.5),
            4.0,
            (("calf" + s, -0.6), ("foot" + s, 0.3)),
        ),
    )


@dataclass(frozen=True, eq=False)
class CapsuleBody:
    """The arrays of the procedural test body (the fields ``write_body_stage`` needs).

    Attributes
    ----------
    points : (n,3) float64, rest (A pose) points in cm, Y up, facing +Z.
    faces : (m,3) int64, triangles, outward (counter-clockwise seen from outside).
    joint_names : (J,) joint paths (``"root/pelvis/spine_01"``...), parents before children.
    joint_parents : (J,) int64, parent index per joint, -1 for the root.
    joint_indices : (n,4) int64, influencing joints per point.
    joint_weights : (n,4) float64, weights per point, rows sum to 1.
    bind_transforms : (J,4,4) float64, world bind transform per joint (row vectors, cm).
    capsule : (n,) int64, which capsule each point belongs to (for tests).

    Example
    -------
    >>> body = capsule_body()
    >>> body.joint_indices.shape, bool(np.allclose(body.joint_weights.sum(axis=1), 1.0))
    ((868, 4), True)
    >>> body.bind_transforms.shape  # (J,4,4) row-vector transforms, cm
    (21, 4, 4)
    """

    points: NDArray[np.float64]
    faces: NDArray[np.int64]
    joint_names: tuple[str, ...]
    joint_parents: NDArray[np.int64]
    joint_indices: NDArray[np.int64]
    joint_weights: NDArray[np.float64]
    bind_transforms: NDArray[np.float64]
    capsule: NDArray[np.int64]


def _capsule_mesh(
    p0: NDArray,
    p1: NDArray,
    radii: tuple[float, float],
    cap: float,
    n_around: int,
    n_body: int,
    n_cap: int,
) -> tuple[NDArray, NDArray, NDArray]:
    """Closed capsule around segment p0-p1: points, triangles, axial fraction per point."""
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    d = axis / length if length > 0 else np.array([0.0, 1.0, 0.0])
    # Cross-section frame: u along world X unless the axis is (nearly) X, then world Y.
    ref = np.array([1.0, 0.0, 0.0]) if abs(d[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = ref - d * (ref @ d)
    u /= np.linalg.norm(u)
    w = np.cross(d, u)
    # Rings from bottom to top: bottom cap (poles excluded), the straight part at latitude
    # 0 (n_body + 1 rings along the segment), the top cap.
    cap_lat = np.arange(1, n_cap) * (np.pi / 2) / n_cap
    rings_lat = np.concatenate([-cap_lat[::-1], np.zeros(n_body + 1), cap_lat])
    rings_t = np.concatenate(
        [np.zeros(n_cap - 1), np.linspace(0.0, 1.0, n_body + 1), np.ones(n_cap - 1)]
    )
    phi = np.linspace(0.0, 2 * np.pi, n_around, endpoint=False)
    cos_lat, sin_lat = np.cos(rings_lat), np.sin(rings_lat)
    centre = p0 + np.outer(rings_t, axis) + np.outer(sin_lat * cap, d)
    ring = (
        centre[:, None, :]
        + (cos_lat[:, None, None] * radii[0] * np.cos(phi)[None, :, None]) * u
        + (cos_lat[:, None, None] * radii[1] * np.sin(phi)[None, :, None]) * w
    )
    n_rings = len(rings_t)
    pts = np.concatenate([(p0 - cap * d)[None], ring.reshape(-1, 3), (p1 + cap * d)[None]])
    frac_axis = ((pts - p0) @ d) / max(length, 1e-9)
    idx = 1 + np.arange(n_rings * n_around).reshape(n_rings, n_around)
    nxt = np.roll(idx, -1, axis=1)
    # (u, w, d) is right-handed, so increasing phi turns counter-clockwise about +d.
    a, b, c, e = idx[:-1], nxt[:-1], nxt[1:], idx[1:]
    quads = np.concatenate(
        [np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, e], -1).reshape(-1, 3)]
    )
    bottom = np.stack([np.zeros(n_around, np.int64), nxt[0], idx[0]], -1)
    top_pole = len(pts) - 1
    top = np.stack([np.full(n_around, top_pole), idx[-1], nxt[-1]], -1)
    faces = np.concatenate([bottom, quads, top]).astype(np.int64)
    return pts, faces, frac_axis


def _smoothstep(x: NDArray) -> NDArray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def capsule_body(*, n_around: int = 10, n_body: int = 3, n_cap: int = 2) -> CapsuleBody:
    """Build the procedural capsule mannequin (a test body, not an asset).

    Parameters
    ----------
    n_around : points around each capsule's cross-section (>= 3).
    n_body : segments along each capsule's straight part (>= 1).
    n_cap : latitude segments of each hemispherical cap (>= 1).

    Returns
    -------
    CapsuleBody
        Rest points (n,3) cm (Y up, facing +Z, about 170 cm tall, A pose), triangles
        (m,3) (m < 2,000 at the defaults), the 21-joint skeleton (game_engine names),
        4-influence smooth skin weights and world bind transforms (translations only).

    Example
    -------
    >>> body = capsule_body()
    >>> body.points.shape, body.faces.shape, len(body.joint_names)
    ((868, 3), (1680, 3), 21)
    >>> float(body.points[:, 1].max())  # 170 cm tall, Y up
    170.0
    """
    for name, value, low in (
        ("n_around", n_around, 3),
        ("n_body", n_body, 1),
        ("n_cap", n_cap, 1),
    ):
        if int(value) != value or value < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    names = [j[0] for j in _JOINTS]
    index = {n: i for i, n in enumerate(names)}
    parents = np.array([-1 if p is None else index[p] for _, p, _ in _JOINTS], np.int64)
    paths: list[str] = []
    for n, p, _ in _JOINTS:
        paths.append(n if p is None else paths[index[p]] + "/" + n)
    positions = np.array([j[2] for j in _JOINTS], np.float64)
    bind = np.tile(np.eye(4), (len(names), 1, 1))
    bind[:, 3, :3] = positions

    capsules = _CAPSULES + _limb_capsules("l", 1.0) + _limb_capsules("r", -1.0)
    all_pts, all_faces, all_idx, all_w, all_cap = [], [], [], [], []
    offset = 0
    for c, (p0, p1, radii, cap, nodes) in enumerate(capsules):
        pts, faces, t = _capsule_mesh(
            np.asarray(p0, float), np.asarray(p1, float), radii, cap, n_around, n_body, n_cap
        )
        k = np.zeros((len(pts), 4), np.int64)
        wt = np.zeros((len(pts), 4))
        fr = np.array([f for _, f in nodes])
        jn = np.array([index[j] for j, _ in nodes])
        if len(nodes) == 1:
            k[:, 0] = jn[0]
            wt[:, 0] = 1.0
        else:
            seg = np.clip(np.searchsorted(fr, t) - 1, 0, len(fr) - 2)
            s = _smoothstep((t - fr[seg]) / (fr[seg + 1] - fr[seg]))
            k[:, 0], k[:, 1] = jn[seg], jn[seg + 1]
            wt[:, 0], wt[:, 1] = 1.0 - s, s
            # pad the unused influences with the point's own first joint at weight 0
            k[:, 2] = k[:, 3] = k[:, 0]
        all_pts.append(pts)
        all_faces.append(faces + offset)
        all_idx.append(k)
        all_w.append(wt)
        all_cap.append(np.full(len(pts), c, np.int64))
        offset += len(pts)
    weights = np.concatenate(all_w)
    weights /= weights.sum(axis=1, keepdims=True)
    return CapsuleBody(
        points=np.concatenate(all_pts),
        faces=np.concatenate(all_faces),
        joint_names=tuple(paths),
        joint_parents=parents,
        joint_indices=np.concatenate(all_idx),
        joint_weights=weights,
        bind_transforms=bind,
        capsule=np.concatenate(all_cap),
    )


# Test poses of the capsule body: (name, {joint: (axis in the joint's rest frame, degrees)}).
# The arms hang along d = (+-0.707, -0.707, 0); flexing an elbow turns the forearm about
# d x +Z by +90 degrees so that it points forward (+Z). Hips flex the thighs forward
# (about -X by +50 degrees) and the knees bend the calves back (-100 degrees).
_ARM_L = np.array([np.sqrt(0.5), -np.sqrt(0.5), 0.0])
_ARM_R = np.array([-np.sqrt(0.5), -np.sqrt(0.5), 0.0])
_Z = np.array([0.0, 0.0, 1.0])
CAPSULE_POSES: tuple[tuple[str, dict[str, tuple[tuple[float, float, float], float]]], ...] = (
    ("rest", {}),
    (
        "elbows_bent",
        {
            "lowerarm_l": (tuple(np.cross(_ARM_L, _Z)), 90.0),
            "lowerarm_r": (tuple(np.cross(_ARM_R, _Z)), 90.0),
        },
    ),
    (
        "knees_bent",
        {
            "thigh_l": ((-1.0, 0.0, 0.0), 50.0),
            "thigh_r": ((-1.0, 0.0, 0.0), 50.0),
            "calf_l": ((-1.0, 0.0, 0.0), -100.0),
            "calf_r": ((-1.0, 0.0, 0.0), -100.0),
        },
    ),
    ("torso_twist", {"spine_02": ((0.0, 1.0, 0.0), 15.0), "spine_03": ((0.0, 1.0, 0.0), 15.0)}),
)
