"""Mannequins made to measure: MakeHuman shape targets blended to a height and three girths.

The bundled mannequin (``rigs/makehuman.usda``) is MakeHuman's base mesh; MakeHuman makes
every other human by adding *targets* (per-vertex displacements) with weights. The targets
needed here ship in ``rigs/makehuman_shapes.npz`` (CC0, built by ``rigs/build_shapes.py``):
per sex the sex itself, body weight and height, and the bust, underbust, waist and hips
circumference modifiers. A mannequin is

    V = base + D_sex + a_weight D_weight + a_height D_height
        + b D_bust + w D_waist + h D_hips,

each signed coefficient using the ``incr`` target when positive and the ``decr`` one when
negative (MakeHuman's two-sided modifiers), then scaled uniformly about the ground point
(the ``Root`` joint) to the exact height. The rig's joints are means of vertex groups, so
they follow the same blend (``joint_*_deltas``); their frames are Blender bone frames
rebuilt from head, tail and roll, as in ``rigs/build_makehuman.py``; the skin weights are
the bundled ones.

Fitting (:func:`fit_mannequin`): ``a_height`` from the height targets' linear effect,
``a_weight`` so that the three girths' mean error is smallest within [-1, 1], then a few
secant steps on ``b``, ``w`` and ``h`` (each target moves essentially only its own girth)
until every girth of :func:`usdgarment.body.measurements.measure_points` is within 0.1 cm
of the request (at most 12 rounds). The girths are measured at the ISO 8559-1 landmark
heights (see ``measurements``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usdgarment.body.measurements import Measurements, measure_points

__all__ = [
    "SEXES",
    "MadeMannequin",
    "ShapeSpace",
    "bone_frames",
    "fit_mannequin",
    "load_shape_space",
]

SEXES = ("female", "male")
SHAPES_FILE = "makehuman_shapes.npz"
TOLERANCE_CM = 0.1
MAX_ROUNDS = 12
_GIRTHS = ("chest", "waist", "hips")
_MODIFIER = {
    "chest": "measure-bust-circ",
    "waist": "measure-waist-circ",
    "hips": "measure-hips-circ",
}
# Blender (Z up, facing -Y) to USD (Y up, facing +Z): u = C @ b
_C = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])


@dataclass(frozen=True, eq=False)
class ShapeSpace:
    """The shape targets (cm, Y up, facing +Z, Root at the origin).

    base : (n,3) the bundled mannequin's points. deltas : (K,n,3) per target.
    targets : (K,) names. joint_names : (J,). joint_heads, joint_tails : (J,3);
    joint_head_deltas, joint_tail_deltas : (K,J,3). joint_rolls : (J,) radians.

    Example
    -------
    >>> space = load_shape_space()
    >>> space.deltas.shape[1:] == space.base.shape  # one (n,3) delta per target
    True
    """

    base: NDArray[np.float64]
    deltas: NDArray[np.float32]
    targets: tuple[str, ...]
    joint_names: tuple[str, ...]
    joint_heads: NDArray[np.float64]
    joint_tails: NDArray[np.float64]
    joint_head_deltas: NDArray[np.float32]
    joint_tail_deltas: NDArray[np.float32]
    joint_rolls: NDArray[np.float64]

    def index(self, name: str) -> int:
        return self.targets.index(name)


def load_shape_space(path: str | Path | None = None) -> ShapeSpace:
    """Read ``rigs/makehuman_shapes.npz`` (or ``path``).

    Example
    -------
    >>> space = load_shape_space()
    >>> space.base.shape, len(space.targets), space.targets[0]
    ((13380, 3), 18, 'female')
    """
    if path is None:
        from usdgarment._resources import resource_dir

        path = resource_dir("rigs") / SHAPES_FILE
    with np.load(path) as z:
        return ShapeSpace(
            base=z["base"].astype(np.float64),
            deltas=z["deltas"],
            targets=tuple(str(t) for t in z["targets"]),
            joint_names=tuple(str(t) for t in z["joint_names"]),
            joint_heads=z["joint_heads"].astype(np.float64),
            joint_tails=z["joint_tails"].astype(np.float64),
            joint_head_deltas=z["joint_head_deltas"],
            joint_tail_deltas=z["joint_tail_deltas"],
            joint_rolls=z["joint_rolls"].astype(np.float64),
        )


def axis_angle(axis: NDArray, angle: float) -> NDArray[np.float64]:
    """Rotation matrix (column vectors) about ``axis`` by ``angle`` radians (Rodrigues)."""
    x, y, z = axis / np.linalg.norm(axis)
    c, s = np.cos(angle), np.sin(angle)
    K = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def vec_roll_to_mat3(vec: NDArray, roll: float) -> NDArray[np.float64]:
    """Blender's bone frame (columns X, Y = bone, Z) for a bone vector and roll (Z up)."""
    x, y, z = vec / np.linalg.norm(vec)
    theta = 1.0 + y
    theta_alt = x * x + z * z
    if theta > 1e-5 or theta_alt > 1e-9:
        if theta <= 1e-5:
            theta = theta_alt * 0.5 + theta_alt * theta_alt * 0.125
        b = np.array(
            [
                [1 - x * x / theta, x, -x * z / theta],
                [-x, y, -z],
                [-x * z / theta, z, 1 - z * z / theta],
            ]
        )
    else:
        b = np.diag([-1.0, -1.0, 1.0])
    return axis_angle(np.array([x, y, z]), roll) @ b


def bone_frames(heads: ArrayLike, tails: ArrayLike, rolls: ArrayLike) -> NDArray[np.float64]:
    """(J,4,4) world rest transforms (USD row vectors, cm) of Blender bones: the local +Y
    axis runs from head to tail, turned by ``roll`` about it (``rigs/build_makehuman.py``).

    Example
    -------
    >>> import numpy as np
    >>> M = bone_frames([[0.0, 0, 0]], [[0.0, 10, 0]], [0.0])  # a bone along +Y, no roll
    >>> M.shape, bool(np.allclose(M[0], np.eye(4)))
    ((1, 4, 4), True)
    """
    H = np.asarray(heads, np.float64)
    T = np.asarray(tails, np.float64)
    M = np.zeros((len(H), 4, 4))
    for i, roll in enumerate(np.asarray(rolls, np.float64)):
        R = _C @ vec_roll_to_mat3(_C.T @ (T[i] - H[i]), float(roll))
        M[i, :3, :3] = R.T
    M[:, 3, :3] = H
    M[:, 3, 3] = 1.0
    return M


@dataclass(frozen=True, eq=False)
class MadeMannequin:
    """A mannequin made to measure.

    points : (n,3) rest points, cm (the bundled mannequin's topology and skin weights).
    bind : (J,4,4) world rest transforms of the joints (row vectors, cm), in the
        bundled skeleton's joint order.
    scale : the uniform scale applied after the blend (about the Root joint).
    weights : target name -> weight used.
    measurements : what :func:`measure_points` measures on ``points``.
    request : the requested height and girths, cm, and the sex.

    Example
    -------
    >>> import usdgarment as ug
    >>> from usdgarment.body.measurements import arm_vertices
    >>> from usdgarment.usd import read_body
    >>> base = read_body(ug.example("skirt"))
    >>> made = fit_mannequin(height=175, chest=96, waist=80, hips=100, sex="male",
    ...                      faces=base.faces, arms=arm_vertices(base))
    >>> made.points.shape == base.points.shape, sorted(made.request)[:2]
    (True, ['chest', 'height'])
    """

    points: NDArray[np.float64]
    bind: NDArray[np.float64]
    scale: float
    weights: dict[str, float]
    measurements: Measurements
    request: dict = field(default_factory=dict)


def _blend(space: ShapeSpace, coeffs: dict[str, float]):
    V = space.base.copy()
    H = space.joint_heads.copy()
    T = space.joint_tails.copy()
    for name, w in coeffs.items():
        if w == 0.0:
            continue
        k = space.index(name)
        V += w * space.deltas[k]
        H += w * space.joint_head_deltas[k]
        T += w * space.joint_tail_deltas[k]
    return V, H, T


def _signed(prefix: str, value: float, lo: str = "decr", hi: str = "incr") -> dict[str, float]:
    return {f"{prefix}-{hi if value > 0 else lo}": abs(value)} if value else {}


def _weights(sex: str, a_weight: float, a_height: float, g: dict[str, float]) -> dict[str, float]:
    out = {sex: 1.0}
    out.update(_signed(sex, a_weight, "minweight", "maxweight"))
    out.update(_signed(sex, a_height, "minheight", "maxheight"))
    for k, v in g.items():
        out.update(_signed(_MODIFIER[k], v))
    return out


def fit_mannequin(
    *,
    height: float,
    chest: float,
    waist: float,
    hips: float,
    sex: str = "female",
    faces: ArrayLike,
    arms: ArrayLike,
    space: ShapeSpace | None = None,
) -> MadeMannequin:
    """Blend the shape targets to a height and the chest, waist and hip girths (module
    docstring).

    Parameters
    ----------
    height, chest, waist, hips : the request, cm (girths at the ISO 8559-1 landmarks).
    sex : ``"female"`` or ``"male"``.
    faces : (m,3) int, the bundled mannequin's triangles.
    arms : (n,) bool, its arm vertices (left out of the girths).
    space : the shape targets (default: the bundled ones).

    Returns
    -------
    MadeMannequin, height exact (to float precision) and girths within 0.1 cm when the
    request is reachable.

    Raises
    ------
    ValueError
        An unknown sex, a non-finite or non-positive measurement, or a request the targets
        cannot reach within 1 cm (the message says which girth, and what was reached).

    Example
    -------
    >>> import usdgarment as ug
    >>> from usdgarment.body.measurements import arm_vertices
    >>> from usdgarment.usd import read_body
    >>> base = read_body(ug.example("skirt"))
    >>> made = fit_mannequin(height=175, chest=96, waist=80, hips=100, sex="male",
    ...                      faces=base.faces, arms=arm_vertices(base))
    >>> m = made.measurements
    >>> round(m.height, 1), round(m.chest, 1), round(m.waist, 1), round(m.hips, 1)
    (175.0, 96.0, 80.0, 100.0)
    """
    if sex not in SEXES:
        raise ValueError(f"sex must be one of {', '.join(SEXES)}, got {sex!r}")
    req = {"height": height, "chest": chest, "waist": waist, "hips": hips}
    for k, v in req.items():
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{k} must be a positive number of cm, got {v!r}")
    if not 120.0 <= height <= 230.0:
        raise ValueError(f"height {height:g} cm is outside 120-230 cm")
    space = space or load_shape_space()
    F = np.asarray(faces, np.int64)
    arm = np.asarray(arms, bool)
    root = space.joint_names.index("Root")

    def build(a_weight, a_height, g):
        coeffs = _weights(sex, a_weight, a_height, g)
        V, H, T = _blend(space, coeffs)
        origin = H[root].copy()
        V, H, T = V - origin, H - origin, T - origin
        s = height / float(np.ptp(V[:, 1]))
        V, H, T = V * s, H * s, T * s
        return V, H, T, s, coeffs

    def measure(V):
        return measure_points(V, F, arm)

    # height: the height targets grow the body linearly (per unit of weight)
    h0 = float(np.ptp(_blend(space, {sex: 1.0})[0][:, 1]))
    up = float(np.ptp(_blend(space, {sex: 1.0, f"{sex}-maxheight": 1.0})[0][:, 1])) - h0
    down = h0 - float(np.ptp(_blend(space, {sex: 1.0, f"{sex}-minheight": 1.0})[0][:, 1]))
    a_height = float(np.clip((height - h0) / (up if height > h0 else down), -1.0, 1.0))
    # body weight: the girths' mean error, per unit of the weight targets
    m0 = measure(build(0.0, a_height, {})[0])
    err0 = np.mean([req[k] - getattr(m0, k) for k in _GIRTHS])
    m1 = measure(build(1.0 if err0 > 0 else -1.0, a_height, {})[0])
    per = np.mean([abs(getattr(m1, k) - getattr(m0, k)) for k in _GIRTHS])
    a_weight = float(np.clip(err0 / max(per, 1e-6), -1.0, 1.0)) if per > 0 else 0.0
    # girths: secant steps, each modifier acting on its own girth
    g = {k: 0.0 for k in _GIRTHS}
    m = measure(build(a_weight, a_height, g)[0])
    slope = {}
    for k in _GIRTHS:
        probe = dict(g)
        probe[k] = 0.5 if req[k] > getattr(m, k) else -0.5
        mk = measure(build(a_weight, a_height, probe)[0])
        slope[k] = (getattr(mk, k) - getattr(m, k)) / probe[k]
    for _ in range(MAX_ROUNDS):
        errs = {k: req[k] - getattr(m, k) for k in _GIRTHS}
        if max(abs(e) for e in errs.values()) <= TOLERANCE_CM:
            break
        prev = dict(g)
        prev_m = m
        for k in _GIRTHS:
            if abs(slope[k]) > 1e-6:
                g[k] = float(np.clip(g[k] + errs[k] / slope[k], -3.0, 3.0))
        m = measure(build(a_weight, a_height, g)[0])
        for k in _GIRTHS:
            dg = g[k] - prev[k]
            if abs(dg) > 1e-6:
                s_new = (getattr(m, k) - getattr(prev_m, k)) / dg
                if abs(s_new) > 1e-3 and np.sign(s_new) == np.sign(slope[k]):
                    slope[k] = s_new
    V, H, T, s, coeffs = build(a_weight, a_height, g)
    m = measure(V)
    for k in _GIRTHS:
        if abs(getattr(m, k) - req[k]) > 1.0:
            raise ValueError(
                f"cannot reach a {k} girth of {req[k]:g} cm with height {height:g} cm "
                f"(reached {getattr(m, k):.1f} cm; chest/waist/hips "
                f"{m.chest:.1f}/{m.waist:.1f}/{m.hips:.1f})"
            )
    return MadeMannequin(
        points=V,
        bind=bone_frames(H, T, space.joint_rolls),
        scale=s,
        weights=coeffs,
        measurements=m,
        request={**req, "sex": sex},
    )
