"""Demo fabric cylinders of the buckling mesh, after the paper's Fig. 6 and Fig. 9.

:func:`demo_meshes` makes them as arrays (``usdgarment.usd.folds_demo.folds_demo`` writes
each as a USD layer and a PNG), seen from the front, turned 25 degrees about the axis and
20 degrees from above so that the folds' relief and the tube's section show:

- ``fig6_diamond``: axial compression, diamond buckling (Fig. 6 left and middle);
- ``fig6_twist``: one end twisted, parallel oblique folds (Fig. 6 right);
- ``fig7_full_compression``: the tube totally compressed, seen from the top: the
  diamonds' triangles lie flat in one plane, between the circle through the black
  control points and the polygon of the white ones (Fig. 7 right);
- ``fig9_diamond_twist``: compression and twist together (Fig. 9 left);
- ``fig9_bending``: progressive bending, the inner side compressed (Fig. 9 right, top);
  time-sampled in the USD layer, three stages side by side in the PNG;
- ``fig9_axis_twist``: compression across the axis (axis-aligned, curtain folds)
  combined with twist, as for a skirt in the wind (Fig. 9 right, bottom).
"""

from __future__ import annotations

import logging
import math

import numpy as np

from usdgarment.folds.cylinder import cylinder, cylinder_controls
from usdgarment.folds.fabrics import fabric

__all__ = ["COLOUR", "demo_meshes"]

log = logging.getLogger(__name__)

_RADIUS = 6.0  # cm, a forearm
_HEIGHT = 24.0
_FABRIC = "linen"
COLOUR = (0.78, 0.80, 0.92)  # the demos' colour (linear RGB)
_BEND_STAGES = (0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0)


def _oblique(V: np.ndarray, yaw_deg: float = 25.0, pitch_deg: float = 20.0) -> np.ndarray:
    """V turned about +Y by yaw, then about +X by pitch (seen a little from above)."""
    a, b = math.radians(yaw_deg), math.radians(pitch_deg)
    Ry = np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])
    Rx = np.array([[1, 0, 0], [0, math.cos(b), -math.sin(b)], [0, math.sin(b), math.cos(b)]])
    return V @ (Rx @ Ry).T


def _bent_controls(rest: np.ndarray, radius: float, height: float, bend_deg: float):
    """Bend the tube's control points towards +X about an axis parallel to Z.

    The outer side (x = -R) keeps its length, the inner side (x = +R) is compressed by
    (rho - R) / (rho + R), rho the bend radius of the tube axis, as on a bent elbow.
    """
    theta_total = math.radians(bend_deg)
    if theta_total <= 0:
        return rest.copy()
    rho = height / theta_total - radius
    x, y, z = rest[..., 0], rest[..., 1], rest[..., 2]
    d = rho - x
    th = y / (rho + radius)
    return np.stack([rho - d * np.cos(th), d * np.sin(th), z], axis=-1)


def demo_meshes() -> list[tuple[str, np.ndarray, np.ndarray, tuple]]:
    """The demo cylinders as arrays, in the order of the module docstring.

    Returns one ``(name, points, faces, picture)`` per demo: ``points`` (n,3) cm, or
    (T,n,3) for the time-sampled bending; ``faces`` (m,3); ``picture`` the arguments of
    its preview, ``(meshes, view, size)`` for :func:`usdgarment.preview.render` (the tube
    turned so that its folds show).

    Examples
    --------
    The fully compressed tube lies flat (its diamonds in one plane, Fig. 7); the bending
    is sampled at 7 stages:

    >>> demos = {name: (points, faces) for name, points, faces, _ in demo_meshes()}
    >>> list(demos)  # doctest: +NORMALIZE_WHITESPACE
    ['fig6_diamond', 'fig6_twist', 'fig7_full_compression', 'fig9_diamond_twist',
     'fig9_axis_twist', 'fig9_bending']
    >>> points, faces = demos["fig7_full_compression"]
    >>> bool(np.ptp(points[:, 1]) < 1e-6), faces.shape[1]
    (True, 3)
    >>> demos["fig9_bending"][0].shape[0]
    7
    """
    lam = fabric(_FABRIC).lam
    R, H = _RADIUS, _HEIGHT
    demos = {
        "fig6_diamond": (dict(compression=0.35), "front"),
        "fig6_twist": (dict(twist_deg=150.0), "front"),
        "fig7_full_compression": (dict(compression=1.0), "top"),
        "fig9_diamond_twist": (dict(compression=0.3, twist_deg=120.0), "front"),
        "fig9_axis_twist": (dict(axis_folds=0.3, twist_deg=90.0), "front"),
    }
    out = []
    for name, (kw, view) in demos.items():
        V, F = cylinder(R, H, lam, **kw)
        size = (420, 420) if view == "top" else (420, 560)
        shown = V if view == "top" else _oblique(V)
        out.append((name, V, F, ([(shown, F, COLOUR)], "top" if view == "top" else "front", size)))
        log.info("folds demo %s: %d vertices", name, len(V))

    mesh, rest, _ = cylinder_controls(R, H, lam)
    frames = np.stack([mesh.evaluate(_bent_controls(rest, R, H, b)) for b in _BEND_STAGES])
    shown = [0, 3, 6]
    meshes = [
        # turned so that the compressed inner side (+X) faces the viewer
        (_oblique(frames[k], -35.0, 15.0) + np.array([i * 4.4 * R, 0.0, 0.0]), mesh.faces, COLOUR)
        for i, k in enumerate(shown)
    ]
    out.append(("fig9_bending", frames, mesh.faces, (meshes, "front", (840, 480))))
    return out
