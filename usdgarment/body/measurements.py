"""Body measurements at the ISO 8559-1 landmarks: height and chest, waist and hip girths.

A tape measure laid horizontally around the torso spans the body's hollows, so a girth is
the perimeter of the convex hull of the horizontal cross-section of the mesh (arms left
out). The landmark heights, found on the rest mesh, follow ISO 8559-1:2017:

- **height**: the body's extent along Y (standing, top of the head to the soles).
- **chest girth** (5.3.4): at the armpits, arms excluded: the level of the lowest point of
  the junction between the arms and the torso (the lowest body triangle with both arm and
  torso vertices).
- **waist girth** (5.3.10, natural waist): the smallest girth between the crotch and the
  armpits, searched in the middle part of that span (35 % to 80 % of it from the crotch;
  sampled every 0.5 cm, then refined by golden-section search).
- **hip girth** (5.3.13): at the buttocks' fullest, the level between the crotch and
  the waist where the torso reaches farthest back (smallest z; the body faces +Z). With
  the legs apart the largest girth would be at the crotch, around the spread thighs.

The crotch is the lowest point of the torso on the body's mid-plane ``x = mid_x``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import ConvexHull, QhullError

__all__ = ["Measurements", "arm_vertices", "girth", "measure_body", "measure_points"]

STEP_CM = 0.5  # spacing of the cross-sections searched for the waist and the hips
_WAIST_SPAN = (0.35, 0.80)


@dataclass(frozen=True)
class Measurements:
    """A body's measurements (cm) and the landmark heights (y, cm) they were taken at.

    Example
    -------
    >>> m = Measurements(170.0, 90.0, 70.0, 96.0, 125.0, 105.0, 88.0, 78.0)
    >>> m.waist, m.waist_y  # the girth and the height it was taken at, cm
    (70.0, 105.0)
    """

    height: float
    chest: float
    waist: float
    hips: float
    chest_y: float
    waist_y: float
    hips_y: float
    crotch_y: float

    def as_dict(self) -> dict[str, float]:
        """The fields rounded to 0.01 cm."""
        return {k: round(float(v), 2) for k, v in asdict(self).items()}


def cross_section_segments(V: ArrayLike, F: ArrayLike, y: float) -> NDArray[np.float64]:
    """(s,2,2) the segments (x, z endpoints) where the triangles ``F`` of the mesh ``V``
    cross the plane Y = y (a vertex on the plane counts as below it)."""
    V = np.asarray(V, np.float64)
    T = V[np.asarray(F, np.int64)]  # (m,3,3)
    d = T[:, :, 1] - y
    above = d > 0
    cut = above.any(axis=1) & ~above.all(axis=1)
    T, d, above = T[cut], d[cut], above[cut]
    a_idx, b_idx = np.array([0, 1, 2]), np.array([1, 2, 0])
    crosses = above[:, a_idx] != above[:, b_idx]  # (k,3), two per triangle
    da, db = d[:, a_idx], d[:, b_idx]
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(crosses, da / (da - db), 0.0)
    P = T[:, a_idx] + t[:, :, None] * (T[:, b_idx] - T[:, a_idx])  # (k,3,3)
    return P[crosses][:, [0, 2]].reshape(-1, 2, 2)


def _cross_section(V: NDArray, F: NDArray, y: float) -> NDArray[np.float64]:
    """(k,2) x, z points where the triangles ``F`` cross the plane Y = y."""
    return cross_section_segments(V, F, y).reshape(-1, 2)


def _hull_perimeter(P: NDArray[np.float64]) -> float:
    """Perimeter of the convex hull of 2D points (0 for fewer than 3 distinct points)."""
    P = np.unique(np.round(P, 9), axis=0)
    if len(P) < 3:
        return 0.0
    try:
        return float(ConvexHull(P).area)  # in 2D, scipy's "area" is the perimeter
    except QhullError:  # all points on a line
        return 2.0 * float(np.ptp(P @ (P[-1] - P[0]) / np.linalg.norm(P[-1] - P[0])))


def girth(points: ArrayLike, faces: ArrayLike, y: float) -> float:
    """Tape-measure girth (cm) of the mesh at height ``y``: the perimeter of the convex
    hull of its horizontal cross-section.

    Example
    -------
    >>> import usdgarment as ug
    >>> from usdgarment.usd import read_body
    >>> body = read_body(ug.example("skirt"))
    >>> arms = arm_vertices(body)
    >>> torso = body.faces[~arms[body.faces].any(axis=1)]  # the arms left out
    >>> round(girth(body.points, torso, 108.4), 1)  # at the waist's height, cm
    66.9
    """
    V = np.asarray(points, np.float64)
    return _hull_perimeter(_cross_section(V, np.asarray(faces, np.int64), float(y)))


def _refine(ys: NDArray, values: NDArray, f, rounds: int = 12) -> float:
    """The y of the smallest of ``values`` (sampled at ``ys``), refined by golden-section
    search of ``f`` within one step on either side, so that the landmark moves
    continuously with the body rather than by steps of the sampling."""
    i = int(np.argmin(values))
    lo = float(ys[max(i - 1, 0)])
    hi = float(ys[min(i + 1, len(ys) - 1)])
    g = (np.sqrt(5.0) - 1.0) / 2.0
    a, b = hi - g * (hi - lo), lo + g * (hi - lo)
    fa, fb = f(a), f(b)
    for _ in range(rounds):
        if fa <= fb:
            hi, b, fb = b, a, fa
            a = hi - g * (hi - lo)
            fa = f(a)
        else:
            lo, a, fa = a, b, fb
            b = lo + g * (hi - lo)
            fb = f(b)
    return float(0.5 * (lo + hi))


def measure_points(
    points: ArrayLike, faces: ArrayLike, arms: ArrayLike, *, mid_x: float = 0.0
) -> Measurements:
    """Measure a rest-pose body mesh (module docstring).

    Parameters
    ----------
    points : (n,3) float, rest points, cm, Y up, facing +Z.
    faces : (m,3) int, triangles.
    arms : (n,) bool, the vertices of the arms (left out of every girth).
    mid_x : x of the body's mid-plane, cm.

    Raises
    ------
    ValueError
        Bad shapes, or no arm/torso junction or crotch to be found (not a standing body
        with arms and legs).

    Example
    -------
    >>> import usdgarment as ug
    >>> from usdgarment.usd import read_body
    >>> body = read_body(ug.example("skirt"))
    >>> arms = arm_vertices(body)
    >>> m = measure_points(body.points, body.faces, arms)
    >>> round(m.waist, 1), round(m.waist_y, 1)  # cm
    (66.9, 108.4)
    """
    V = np.asarray(points, np.float64)
    F = np.asarray(faces, np.int64)
    arm = np.asarray(arms, bool)
    if V.ndim != 2 or V.shape[1] != 3 or arm.shape != (len(V),):
        raise ValueError(f"points must be (n,3) and arms (n,), got {V.shape} and {arm.shape}")
    torso_faces = F[~arm[F].any(axis=1)]
    mixed = arm[F].any(axis=1) & ~arm[F].all(axis=1)
    if not mixed.any():
        raise ValueError("no junction between the arms and the torso")
    chest_y = float(V[F[mixed]][:, :, 1].max(axis=1).min())
    # crotch: the lowest point where the torso's triangles cross the mid-plane x = mid_x
    T = V[torso_faces]
    dx = T[:, :, 0] - mid_x
    crossing = (dx.max(axis=1) >= 0) & (dx.min(axis=1) <= 0)
    high = T[:, :, 1].min(axis=1) > V[:, 1].min() + 0.3 * np.ptp(V[:, 1])
    if not (crossing & high).any():
        raise ValueError("no crotch found on the mid-plane")
    crotch_y = float(T[crossing & high][:, :, 1].min())
    span = chest_y - crotch_y
    if span <= 0:
        raise ValueError("the armpits are below the crotch")
    ty = V[torso_faces][:, :, 1]
    torso_faces = torso_faces[(ty.max(axis=1) >= crotch_y) & (ty.min(axis=1) <= chest_y)]
    ys = np.arange(crotch_y + _WAIST_SPAN[0] * span, crotch_y + _WAIST_SPAN[1] * span, STEP_CM)
    g = np.array([girth(V, torso_faces, y) for y in ys])
    waist_y = _refine(ys, g, lambda y: girth(V, torso_faces, y))
    ys2 = np.arange(crotch_y + STEP_CM, waist_y, STEP_CM)
    back = np.array([_cross_section(V, torso_faces, y)[:, 1].min() for y in ys2])
    hips_y = _refine(ys2, back, lambda y: _cross_section(V, torso_faces, y)[:, 1].min())
    return Measurements(
        height=float(np.ptp(V[:, 1])),
        chest=girth(V, torso_faces, chest_y),
        waist=girth(V, torso_faces, waist_y),
        hips=girth(V, torso_faces, hips_y),
        chest_y=chest_y,
        waist_y=waist_y,
        hips_y=hips_y,
        crotch_y=crotch_y,
    )


def arm_vertices(body) -> NDArray[np.bool_]:
    """(n,) True at the vertices of ``body`` (a :class:`usdgarment.body.Body`) whose skin
    weights are mostly (> 0.5) on its arms (:func:`usdgarment.body.skeleton_structure`).

    Example
    -------
    >>> import usdgarment as ug
    >>> from usdgarment.usd import read_body
    >>> arms = arm_vertices(read_body(ug.example("skirt")))
    >>> arms.shape, int(arms.sum())
    ((13380,), 4246)
    """
    from usdgarment.body.skeleton import skeleton_structure

    s = skeleton_structure(body.joint_parents, body.bind_transforms[:, 3, :3])
    dense = np.zeros((len(body.points), len(body.joint_names)))
    rows = np.repeat(np.arange(len(body.points)), body.joint_indices.shape[1])
    np.add.at(dense, (rows, body.joint_indices.ravel()), body.joint_weights.ravel())
    is_arm = np.array([c.startswith("arm") for c in s.category])
    return dense[:, is_arm].sum(axis=1) > 0.5


def measure_body(body) -> Measurements:
    """Measurements of a :class:`usdgarment.body.Body` in its rest pose; its arms
    (:func:`arm_vertices`) are left out of the girths.

    Raises
    ------
    ValueError as :func:`measure_points`, or when the skeleton has no arms.

    Example
    -------
    >>> import usdgarment as ug
    >>> from usdgarment.usd import read_body
    >>> m = measure_body(read_body(ug.example("skirt")))
    >>> round(m.height, 1), round(m.chest, 1), round(m.waist, 1), round(m.hips, 1)
    (166.6, 84.9, 66.9, 95.5)
    """
    from usdgarment.body.skeleton import skeleton_structure

    s = skeleton_structure(body.joint_parents, body.bind_transforms[:, 3, :3])
    if s.missing(["arm_l", "arm_r"]):
        raise ValueError("the skeleton has no arms")
    return measure_points(body.points, body.faces, arm_vertices(body), mid_x=s.mid_x)
