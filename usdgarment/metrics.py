"""Distortion of a sewing pattern: how far the map from the 2D pattern to the 3D panel is
from an isometry (paper Sec. 4.4-4.5, Table 1).

The map studied is the piecewise-linear map S from the pattern (UV, 2D) onto the surface
(V, 3D), as in Sander, Snyder, Gortler, Hoppe, "Texture Mapping Progressive Meshes",
SIGGRAPH 2001 (SSGH01), Sec. 3. On triangle T with pattern edges E = [u1-u0, u2-u0] (2x2)
and surface edges X = [x1-x0, x2-x0] (3x2) its Jacobian is J = X E^-1 (3x2); with
a = S_s.S_s, b = S_s.S_t, c = S_t.S_t (the columns of J) the singular values are

    Gamma = sqrt(((a + c) + sqrt((a - c)^2 + 4 b^2)) / 2)   (largest stretch)
    gamma = sqrt(((a + c) - sqrt((a - c)^2 + 4 b^2)) / 2)   (smallest stretch)

Before any stretch figure the pattern is uniformly rescaled so that its total area equals
the total 3D area, so 1 means isometric (the stretch norms depend on the pattern's scale;
this is the normalisation SSGH01 use to compare parametrizations, as we read them). Every mesh-wide
figure weights triangle T by its **3D** area A'(T), as SSGH01 do ("A'(T_i) is the surface
area of triangle T_i in 3D").

Public functions: ``l2_stretch``, ``linf_stretch``, ``l2_shear``, ``angle_error``,
``flipped`` and ``distortion`` (all of them at once, as a dict).
"""

import numpy as np
from numpy.typing import ArrayLike

from usdgarment.geometry.mesh import corner_angles
from usdgarment.geometry.mesh import signed_areas as _signed_area_2d
from usdgarment.geometry.mesh import triangle_areas as _area_3d
from usdgarment.geometry.mesh import validate_faces as _check_faces
from usdgarment.geometry.mesh import validate_points as _check_points

__all__ = [
    "angle_error",
    "corner_angles",
    "distortion",
    "flipped",
    "l2_shear",
    "l2_stretch",
    "linf_stretch",
]


def _inputs(V, F, UV):
    V = _check_points(V, "V", 3)
    UV = _check_points(UV, "UV", 2)
    if len(UV) != len(V):
        raise ValueError(f"UV has {len(UV)} rows but V has {len(V)}")
    F = _check_faces(F, len(V))
    return V, F, UV


def _singular_values(V, F, UV):
    """Per triangle (Gamma, gamma, A3D) of the 2D->3D map after area normalisation.

    A triangle with zero pattern area and positive 3D area gets Gamma = gamma = inf
    (SSGH01: stretch is infinite for a degenerate domain triangle); one with zero 3D area
    carries zero weight in every mean.
    """
    A3 = _area_3d(V, F)
    total3 = A3.sum()
    if not total3 > 0:
        raise ValueError("V: the triangles of F have zero total 3D area")
    total2 = np.abs(_signed_area_2d(F, UV)).sum()
    if not total2 > 0:
        raise ValueError("UV: the pattern has zero total area")
    UVn = UV * np.sqrt(total3 / total2)
    E1 = UVn[F[:, 1]] - UVn[F[:, 0]]
    E2 = UVn[F[:, 2]] - UVn[F[:, 0]]
    det = E1[:, 0] * E2[:, 1] - E1[:, 1] * E2[:, 0]
    X1 = V[F[:, 1]] - V[F[:, 0]]
    X2 = V[F[:, 2]] - V[F[:, 0]]
    # J = X E^-1 = X adj(E) / det(E): S_s, S_t are the columns of X adj(E) / det.
    Ss = X1 * E2[:, 1:2] - X2 * E1[:, 1:2]
    St = X2 * E1[:, 0:1] - X1 * E2[:, 0:1]
    a = np.einsum("ij,ij->i", Ss, Ss)
    b = np.einsum("ij,ij->i", Ss, St)
    c = np.einsum("ij,ij->i", St, St)
    root = np.sqrt((a - c) ** 2 + 4.0 * b * b)
    big = np.sqrt(np.maximum(0.5 * ((a + c) + root), 0.0))
    small = np.sqrt(np.maximum(0.5 * ((a + c) - root), 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        Gamma = np.where(det != 0, big / np.abs(det), np.inf)
        gamma = np.where(det != 0, small / np.abs(det), np.inf)
    return Gamma, gamma, A3, big, small


def l2_stretch(V: ArrayLike, F: ArrayLike, UV: ArrayLike) -> float:
    """L2 stretch of the map from the pattern ``UV`` to the surface ``V`` (SSGH01, Sec. 3).

    ``L2 = sqrt( sum_T A'(T) (Gamma_T^2 + gamma_T^2) / 2  /  sum_T A'(T) )`` with A'(T) the
    3D area of triangle T, after rescaling ``UV`` so its total area equals the 3D area.
    It is 1 for an isometric pattern and larger otherwise (paper Sec. 4.5, Table 1).

    Parameters
    ----------
    V : (n,3) float array, surface vertices in cm.
    F : (m,3) int array, triangles.
    UV : (n,2) float array, pattern vertices (any unit; the figure is scale invariant).

    Returns
    -------
    float, >= 1; inf when a triangle with positive 3D area is degenerate in the pattern.

    Example
    -------
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])  # a unit square, cm
    >>> F = np.array([[0, 1, 2], [0, 2, 3]])
    >>> l2_stretch(V, F, V[:, :2])  # the square laid flat: an isometry
    1.0
    >>> round(l2_stretch(V, F, V[:, :2] * [2.0, 1.0]), 4)  # drawn twice as wide
    1.118
    """
    V, F, UV = _inputs(V, F, UV)
    Gamma, gamma, A3, _, _ = _singular_values(V, F, UV)
    w = A3 > 0
    with np.errstate(invalid="ignore"):
        t = 0.5 * (Gamma[w] ** 2 + gamma[w] ** 2)
    return float(np.sqrt(np.sum(A3[w] * t) / np.sum(A3[w])))


def linf_stretch(V: ArrayLike, F: ArrayLike, UV: ArrayLike) -> float:
    """L-infinity stretch (SSGH01, Sec. 3): ``max_T Gamma_T`` over triangles of positive 3D
    area, after the same area normalisation as ``l2_stretch``. Shapes as in ``l2_stretch``.

    Example
    -------
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])  # a unit square, cm
    >>> F = np.array([[0, 1, 2], [0, 2, 3]])
    >>> round(linf_stretch(V, F, V[:, :2] * [2.0, 1.0]), 4)  # sqrt(2) after normalising
    1.4142
    """
    V, F, UV = _inputs(V, F, UV)
    Gamma, _, A3, _, _ = _singular_values(V, F, UV)
    return float(np.max(Gamma[A3 > 0]))


def l2_shear(V: ArrayLike, F: ArrayLike, UV: ArrayLike) -> float:
    """L2 shear of the map from the pattern ``UV`` to the surface ``V`` (paper Sec. 4.5).

    Our formula (stated because we could not recover the exact SLMB05 definition from the
    sources at hand): the 3D-area-weighted mean, over triangles T, of

        shear_T = (Gamma_T - gamma_T)^2 / (Gamma_T^2 + gamma_T^2)
                = 1 - 2 Gamma_T gamma_T / (Gamma_T^2 + gamma_T^2),

    ``L2_shear = sum_T A'(T) shear_T / sum_T A'(T)``, where Gamma_T >= gamma_T are the
    singular values of the Jacobian of the 2D->3D map (module docstring). It is 0 exactly
    for a conformal (similarity-per-triangle) map, grows with the anisotropy Gamma/gamma
    (about 2 e^2 for singular values 1 +- e, so it is quadratic in the shear like the small
    values of Table 1), is at most 1, and is invariant to rotating, mirroring or uniformly
    scaling the pattern. A triangle degenerate in the pattern but not in 3D counts 1.

    Shapes as in ``l2_stretch``; returns a float in [0, 1].


    Example
    -------
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])  # a unit square, cm
    >>> F = np.array([[0, 1, 2], [0, 2, 3]])
    >>> l2_shear(V, F, 3.0 * V[:, :2])  # a similarity: no shear
    0.0
    >>> round(l2_shear(V, F, V[:, :2] * [2.0, 1.0]), 4)
    0.2
    """
    V, F, UV = _inputs(V, F, UV)
    _, _, A3, big, small = _singular_values(V, F, UV)
    w = A3 > 0
    # The ratio is scale free, so use the singular values before dividing by det(E).
    den = big[w] ** 2 + small[w] ** 2
    shear = np.where(den > 0, (big[w] - small[w]) ** 2 / np.where(den > 0, den, 1.0), 1.0)
    return float(np.sum(A3[w] * shear) / np.sum(A3[w]))


def angle_error(V: ArrayLike, F: ArrayLike, UV: ArrayLike, *, degrees: bool = False) -> float:
    """Mean absolute angle error ``mean_c |alpha_2D(c) - alpha_3D(c)|`` over all 3m corners c
    (unweighted), in radians (degrees with ``degrees=True``).

    Shapes as in ``l2_stretch``. Angles are unsigned, so a flipped triangle counts by the
    shape of its image; count flips with ``flipped``.

    Example
    -------
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])  # a unit square, cm
    >>> F = np.array([[0, 1, 2], [0, 2, 3]])
    >>> round(angle_error(V, F, V[:, :2] * [2.0, 1.0], degrees=True), 2)
    12.29
    """
    V, F, UV = _inputs(V, F, UV)
    err = float(np.mean(np.abs(corner_angles(UV, F) - corner_angles(V, F))))
    return float(np.degrees(err)) if degrees else err


def flipped(F: ArrayLike, UV: ArrayLike) -> int:
    """Number of triangles of the pattern whose orientation disagrees with the layout's.

    The layout's orientation is the sign of its total signed area, so a mirrored pattern
    has no flips; a triangle of zero signed area counts as flipped (degenerate).

    Parameters
    ----------
    F : (m,3) int array, triangles.
    UV : (n,2) float array, pattern vertices.

    Example
    -------
    >>> F = np.array([[0, 1, 2], [0, 2, 3]])
    >>> flipped(F, np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]]))
    0
    >>> flipped(F, np.array([[0.0, 0], [1, 0], [1, 1], [1.5, -1]]))  # the second folded over
    1
    """
    UV = _check_points(UV, "UV", 2)
    F = _check_faces(F, len(UV))
    s = _signed_area_2d(F, UV)
    sign = 1.0 if s.sum() >= 0 else -1.0
    return int(np.count_nonzero(s * sign <= 0))


def distortion(V: ArrayLike, F: ArrayLike, UV: ArrayLike) -> dict[str, float | int]:
    """All distortion figures of the pattern ``UV`` of the surface ``(V, F)`` at once.

    Returns ``{"l2_stretch", "linf_stretch", "l2_shear", "angle_error_rad",
    "angle_error_deg", "flipped", "area_ratio"}`` where ``area_ratio`` is the pattern's
    total area over the 3D area before normalisation (1 for a true-size pattern).
    Definitions in the functions of the same names; shapes as in ``l2_stretch``.

    Example
    -------
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])  # a unit square, cm
    >>> F = np.array([[0, 1, 2], [0, 2, 3]])
    >>> d = distortion(V, F, V[:, :2] * [2.0, 1.0])
    >>> round(d["l2_stretch"], 4), d["flipped"], d["area_ratio"]
    (1.118, 0, 2.0)
    """
    V, F, UV = _inputs(V, F, UV)
    ang = angle_error(V, F, UV)
    return {
        "l2_stretch": l2_stretch(V, F, UV),
        "linf_stretch": linf_stretch(V, F, UV),
        "l2_shear": l2_shear(V, F, UV),
        "angle_error_rad": ang,
        "angle_error_deg": float(np.degrees(ang)),
        "flipped": flipped(F, UV),
        "area_ratio": float(np.abs(_signed_area_2d(F, UV)).sum() / _area_3d(V, F).sum()),
    }
