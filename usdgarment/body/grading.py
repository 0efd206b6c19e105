"""Grading: carry sketch strokes from the body they were drawn on to another body.

A sketch (Sec. 3 of the paper) is drawn over the front view of one mannequin; garment
makers grade a design onto a size run. Each stroke point ``(x, y)`` of the front view is
moved to the other body:

- **Height**: piecewise linear through the landmark heights of both bodies (the ground,
  crotch, hips, waist, chest, the top of the shoulders, the head joint, the top of the
  head; ISO 8559-1 levels of :mod:`usdgarment.body.measurements`, the top of the
  shoulders being the highest point of the arms' junction with the torso), so a
  waistband on the waist stays on the waist and a hem 10 % of the way from hips to crotch
  stays there.
- **Across**: relative to the front view's silhouette edges at that height. The body is
  split into its arms and its trunk (torso and legs); a point belongs to the part whose
  surface is nearest in the front view. At the point's height, the trunk's horizontal
  cross-section covers runs along x (unions of its segments' x extents: one for the
  torso, two for the legs below the crotch); the point takes the nearest run. Inside
  the run it keeps its relative position between the run's edges (the centre front
  stays on the centre); outside, it keeps its distance from the nearest edge, so a
  side seam 2 cm outside the hip stays 2 cm outside the bigger hip, and the garment
  keeps its ease.
- **Arms** (slanted in the rest pose, so horizontal sections do not suit them): a point
  keeps its place along the nearer bone of the arm (upper arm, forearm; the hand beyond
  the wrist) and its distance from the bone, scaled by the arm's half-width there when
  inside the arm, kept from the arm's edge when outside.

All of it works on arrays (cm, Y up, facing +Z); the frames come from the rest pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from usdgarment.body.measurements import Measurements, cross_section_segments

__all__ = ["GradingFrame", "body_frame", "grade_points", "grading_frame"]

RUN_GAP_CM = 0.5  # cross-section pieces farther apart than this along x are separate runs


@dataclass(frozen=True, eq=False)
class GradingFrame:
    """What grading needs of one body (rest pose).

    points : (n,3), faces : (m,3).
    side : (n,) int, 0 for the trunk, 1 for a vertex of the left arm, 2 of the right arm.
    levels : (L,) increasing landmark heights, cm (ground, crotch, hips, waist, chest,
        top of the shoulders, head joint, top of the head).
    arm_axes : (2,3,2) per arm (left, right) the front-view polyline shoulder, elbow,
        wrist (x, y cm).
    arm_weight : (n,) float, the skin weight of each vertex on the arms (0..1).

    Example
    -------
    >>> import usdgarment as ug
    >>> from usdgarment.usd import read_body
    >>> frame = body_frame(read_body(ug.example("skirt")))
    >>> frame.points.shape == (13380, 3), len(frame.levels)
    (True, 8)
    """

    points: NDArray[np.float64]
    faces: NDArray[np.int64]
    side: NDArray[np.int64]
    levels: NDArray[np.float64]
    arm_axes: NDArray[np.float64]
    arm_weight: NDArray[np.float64]

    def __post_init__(self):
        object.__setattr__(self, "_tree", cKDTree(self.points[:, :2]))
        arm_pts = np.flatnonzero(self.side > 0)
        object.__setattr__(self, "_arm_ids", arm_pts)
        object.__setattr__(self, "_arm_tree", cKDTree(self.points[arm_pts, :2]))
        arm_face = (self.side > 0)[self.faces].any(axis=1)
        object.__setattr__(self, "_part_faces", (self.faces[~arm_face], self.faces[arm_face]))

    def arm_share(self, P2: NDArray[np.float64]) -> tuple[NDArray, NDArray[np.int64]]:
        """For front-view points (k,2): (k,) how much each follows an arm, in 0..1 (the
        arm skin weight of the 8 nearest vertices, inverse-distance weighted, ramped from
        0 at 0.25 to 1 at 0.75), and (k,) which arm (0 left, 1 right: the nearest arm
        vertex's)."""
        d, i = self._tree.query(P2, k=8)
        w = 1.0 / np.maximum(d, 1e-6)
        share = (self.arm_weight[i] * w).sum(axis=1) / w.sum(axis=1)
        share = np.clip((share - 0.25) / 0.5, 0.0, 1.0)
        share = share * share * (3.0 - 2.0 * share)  # smoothstep
        _, j = self._arm_tree.query(P2)
        return share, self.side[self._arm_ids[j]] - 1

    def part_of(self, P2: NDArray[np.float64]) -> NDArray[np.int64]:
        """(k,) 0 (trunk), 1 (left arm) or 2 (right arm) for front-view points (k,2): the
        part of the nearest vertex in the front view."""
        _, i = self._tree.query(P2)
        return self.side[i].astype(np.int64)

    def arm_coordinates(self, arm: int, p: NDArray[np.float64]) -> tuple[int, float, float, float]:
        """(segment, t, d, r) of front-view point ``p`` in arm ``arm`` (0 left, 1 right):
        the nearer bone (0 upper arm, 1 forearm), the position along it (0..1, beyond
        at the shoulder and the hand), the signed distance from it and the arm's
        half-width on that side there."""
        axis = self.arm_axes[arm]
        best = None
        for seg in (0, 1):
            a, b = axis[seg], axis[seg + 1]
            u = b - a
            L2 = float(u @ u)
            t = float((p - a) @ u / L2)
            lo, hi = (-np.inf if seg == 0 else 0.0), (np.inf if seg == 1 else 1.0)
            q = a + np.clip(t, max(lo, -0.5), min(hi, 1.5)) * u
            dist = float(np.linalg.norm(p - q))
            if best is None or dist < best[0]:
                best = (dist, seg, t)
        _, seg, t = best
        return (seg, t, *self._offset(arm, seg, t, p))

    def _offset(self, arm, seg, t, p):
        a, b = self.arm_axes[arm][seg], self.arm_axes[arm][seg + 1]
        u = b - a
        L = float(np.linalg.norm(u))
        n = np.array([-u[1], u[0]]) / L
        d = float((p - a) @ n)
        return d, self._radius(arm, seg, t, 1.0 if d >= 0 else -1.0)

    def _radius(self, arm, seg, t, sign) -> float:
        """The arm's half-width at ``t`` along bone ``seg`` on side ``sign`` of it."""
        a, b = self.arm_axes[arm][seg], self.arm_axes[arm][seg + 1]
        u = b - a
        L = float(np.linalg.norm(u))
        n = np.array([-u[1], u[0]]) / L
        V = self.points[self.side == arm + 1][:, :2]
        tv = (V - a) @ u / (L * L)
        dv = (V - a) @ n
        near = (np.abs(tv - np.clip(t, 0.0, 1.0)) * L < 1.5) & (dv * sign > 0)
        return float(np.abs(dv[near]).max()) if near.any() else 0.0

    def arm_point(self, arm: int, seg: int, t: float, d: float, r_src: float) -> NDArray:
        """The front-view point at (segment, t) of arm ``arm`` whose distance from the bone
        is ``d`` scaled to this arm: inside the arm relative to its half-width, outside
        keeping the distance from its edge."""
        a, b = self.arm_axes[arm][seg], self.arm_axes[arm][seg + 1]
        u = b - a
        n = np.array([-u[1], u[0]]) / float(np.linalg.norm(u))
        sign = 1.0 if d >= 0 else -1.0
        r = self._radius(arm, seg, t, sign)
        if abs(d) <= r_src and r_src > 0:
            d2 = d * r / r_src
        else:
            d2 = sign * (r + abs(d) - r_src)
        return a + t * u + d2 * n

    def runs(self, part: int, y: float) -> NDArray[np.float64]:
        """(r,2) x intervals of the part's horizontal cross-section at height ``y``."""
        seg = cross_section_segments(self.points, self._part_faces[part], float(y))
        if len(seg) == 0:
            return np.zeros((0, 2))
        lo = seg[:, :, 0].min(axis=1)
        hi = seg[:, :, 0].max(axis=1)
        order = np.argsort(lo, kind="stable")
        runs: list[list[float]] = []
        for a, b in zip(lo[order], hi[order], strict=True):
            if runs and a <= runs[-1][1] + RUN_GAP_CM:
                runs[-1][1] = max(runs[-1][1], float(b))
            else:
                runs.append([float(a), float(b)])
        return np.array(runs)


def grading_frame(
    points: ArrayLike,
    faces: ArrayLike,
    side: ArrayLike,
    measurements: Measurements,
    head_y: float,
    arm_axes: ArrayLike,
    arm_weight: ArrayLike | None = None,
) -> GradingFrame:
    """The grading frame of a body from its rest mesh, the part of each vertex (0 trunk,
    1 left arm, 2 right arm), its measurements (:func:`usdgarment.body.measure_points`),
    the height of its head joint, its arms' (2,3,2) front-view axes and the arm skin
    weight of each vertex (default: 1 on the arms' vertices, 0 elsewhere).

    Example
    -------
    >>> import numpy as np
    >>> import usdgarment as ug
    >>> from usdgarment.body import measure_body
    >>> from usdgarment.usd import read_body
    >>> body = read_body(ug.example("skirt"))
    >>> f = body_frame(body)  # what body_frame gives, made again from its parts:
    >>> g = grading_frame(f.points, f.faces, f.side, measure_body(body), f.levels[6], f.arm_axes)
    >>> bool(np.array_equal(g.levels, f.levels)), g.arm_weight.shape
    (True, (13380,))
    """
    V = np.asarray(points, np.float64)
    F = np.asarray(faces, np.int64)
    side = np.asarray(side, np.int64)
    arm = side > 0
    mixed = arm[F].any(axis=1) & ~arm[F].all(axis=1)
    shoulder_top = float(V[F[mixed]][:, :, 1].max()) if mixed.any() else measurements.chest_y
    m = measurements
    levels = np.array(
        [
            float(V[:, 1].min()),
            m.crotch_y,
            m.hips_y,
            m.waist_y,
            m.chest_y,
            shoulder_top,
            float(head_y),
            float(V[:, 1].max()),
        ]
    )
    if np.any(np.diff(levels) <= 0):
        raise ValueError(f"landmark heights are not increasing: {np.round(levels, 2)}")
    aw = (side > 0).astype(np.float64) if arm_weight is None else np.asarray(arm_weight, float)
    return GradingFrame(V, F, side, levels, np.asarray(arm_axes, np.float64), aw)


def body_frame(body) -> GradingFrame:
    """The grading frame of a :class:`usdgarment.body.Body` (its rest pose).

    Raises
    ------
    ValueError
        The body cannot be measured (no arms, no crotch: see ``measure_points``).

    Example
    -------
    >>> import usdgarment as ug
    >>> from usdgarment.usd import read_body
    >>> frame = body_frame(read_body(ug.example("skirt")))
    >>> frame.levels.round(1).tolist()  # landmark heights, cm, ground to head top
    [0.2, 77.4, 87.8, 108.4, 126.7, 139.3, 151.6, 166.7]
    """
    from usdgarment.body.measurements import arm_vertices, measure_points
    from usdgarment.body.skeleton import skeleton_structure

    pos = body.bind_transforms[:, 3, :3]
    s = skeleton_structure(body.joint_parents, pos)
    if s.missing(["arm_l", "arm_r"]):
        raise ValueError("the skeleton has no arms")
    arms = arm_vertices(body)
    m = measure_points(body.points, body.faces, arms, mid_x=s.mid_x)
    dense = np.zeros((len(body.points), len(body.joint_names)))
    rows = np.repeat(np.arange(len(body.points)), body.joint_indices.shape[1])
    np.add.at(dense, (rows, body.joint_indices.ravel()), body.joint_weights.ravel())
    cat = np.array(s.category)
    left = dense[:, cat == "arm_l"].sum(axis=1)
    right = dense[:, cat == "arm_r"].sum(axis=1)
    side = np.where(arms, np.where(left >= right, 1, 2), 0)
    axes = np.array(
        [
            [pos[s.shoulder[a], :2], pos[s.elbow[a], :2], pos[s.wrist[a], :2]]
            for a in ("arm_l", "arm_r")
        ]
    )
    head_y = float(pos[s.spine[-1], 1])
    top = float(body.points[:, 1].max())
    if head_y >= top - 1.0:  # the spine ends at a head-top joint: take the one below
        head_y = float(pos[s.spine[-2], 1])
    return grading_frame(body.points, body.faces, side, m, head_y, axes, left + right)


def _map_height(y: NDArray, a: NDArray, b: NDArray) -> NDArray[np.float64]:
    """Piecewise linear map taking levels ``a`` to ``b``, extended linearly at both ends."""
    out = np.interp(y, a, b)
    lo, hi = y < a[0], y > a[-1]
    out[lo] = b[0] + (y[lo] - a[0]) * (b[1] - b[0]) / (a[1] - a[0])
    out[hi] = b[-1] + (y[hi] - a[-1]) * (b[-1] - b[-2]) / (a[-1] - a[-2])
    return out


def _nearest_run(runs: NDArray, x: float) -> int:
    inside = np.flatnonzero((runs[:, 0] <= x) & (x <= runs[:, 1]))
    if len(inside):
        return int(inside[0])
    gap = np.minimum(np.abs(runs[:, 0] - x), np.abs(runs[:, 1] - x))
    return int(np.argmin(gap))


def _trunk_x(src: GradingFrame, dst: GradingFrame, x: float, y: float, y2: float) -> float:
    """x of a trunk point carried across (module docstring)."""
    a_runs = src.runs(0, y)
    b_runs = dst.runs(0, y2)
    if len(a_runs) == 0 or len(b_runs) == 0:
        return x  # above the head or below the feet: nothing to follow
    i = _nearest_run(a_runs, x)
    if len(b_runs) == len(a_runs):
        j = i
    else:  # match by the run's centre, relative to the whole section's extent

        def rel(r, c):
            span = max(float(r[-1, 1] - r[0, 0]), 1e-9)
            return (c - float(r[0, 0])) / span

        c = rel(a_runs, 0.5 * float(a_runs[i].sum()))
        j = int(np.argmin([abs(rel(b_runs, 0.5 * float(r.sum())) - c) for r in b_runs]))
    (a0, a1), (b0, b1) = a_runs[i], b_runs[j]
    if x < a0:
        return b0 - (a0 - x)
    if x > a1:
        return b1 + (x - a1)
    return b0 + (x - a0) / max(a1 - a0, 1e-9) * (b1 - b0)


def grade_points(P2: ArrayLike, src: GradingFrame, dst: GradingFrame) -> NDArray[np.float64]:
    """Carry front-view points (k,2) cm from body ``src`` to body ``dst`` (module
    docstring); (k,2) float64.

    Where the arms join the torso a point follows both mappings, blended by how much the
    skin around it follows the arm (``GradingFrame.arm_share``), so that a stroke along
    the junction (an armhole) moves smoothly.

    Example
    -------
    >>> import numpy as np
    >>> import usdgarment as ug
    >>> from usdgarment.usd import read_body
    >>> frame = body_frame(read_body(ug.example("skirt")))
    >>> P = np.array([[0.0, 100.0], [10.0, 120.0]])  # front-view points, cm
    >>> bool(np.allclose(grade_points(P, frame, frame), P))  # onto the same body: unmoved
    True
    """
    P = np.asarray(P2, np.float64)
    if P.ndim != 2 or P.shape[1] != 2 or not np.isfinite(P).all():
        raise ValueError(f"points must be a finite (k,2) array, got {P.shape}")
    y2 = _map_height(P[:, 1], src.levels, dst.levels)
    share, arm = src.arm_share(P)
    out = np.empty_like(P)
    for k, (x, y) in enumerate(P):
        trunk = np.array([_trunk_x(src, dst, x, y, y2[k]), y2[k]]) if share[k] < 1 else None
        if share[k] > 0:
            seg, t, d, r = src.arm_coordinates(int(arm[k]), P[k])
            limb = dst.arm_point(int(arm[k]), seg, t, d, r)
            out[k] = limb if trunk is None else share[k] * limb + (1 - share[k]) * trunk
        else:
            out[k] = trunk
    return out
