"""The ideal fabric cylinder dressed with a buckling mesh (paper Sec. 5.3, Fig. 6, Fig. 9).

The rest fabric is a tube of radius R and height H (cm) around the +Y axis, its front at
+Z. Its control mesh has Eq. 8's n patches around (2 n control columns at angles
k pi / n) and rows of patches of height 2 b. As in Sec. 6.1, a = l / n = 2 pi R / n is
the fabric width of a diamond and b follows from a with Eq. 4; Eq. 5 is then taken on the
radius R_c = a / (2 sin(pi/n)) of the folded tube (slightly larger than R: the folded
diamonds' edges are chords), so b = R_c (1 - cos(pi/n)) and the triangles superpose
exactly when fully compressed (Fig. 7). Sec. 6.1's literal b = R - sqrt(R^2 - (a/2)^2)
has no solution for n <= 3. The row count is rounded so that an integer number of rows
fills H (as Sec. 6.1 scales its control mesh).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from usdgarment.folds.buckling_mesh import BucklingMesh
from usdgarment.folds.diamond import diamond_count

__all__ = ["cylinder", "cylinder_controls"]


def _finite(x, name: str) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {x!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {x!r}")
    return v


@lru_cache(maxsize=16)
def _cylinder_layout(radius: float, height: float, lam: float, subdiv: int):
    """Rest control mesh of the tube: (mesh, n, rows, phi (2n,), y (2 rows + 1,))."""
    n = diamond_count(lam, radius)
    # a = 2 pi R / n of fabric per diamond; Eq. 5 then holds on the folded radius
    # R_c = a / (2 sin(pi/n)) and Eq. 4 gives b = R_c (1 - cos(pi/n)).
    r_folded = math.pi * radius / (n * math.sin(math.pi / n))
    b = r_folded * (1.0 - math.cos(math.pi / n))
    rows = max(1, int(round(height / (2.0 * b))))
    phi = np.arange(2 * n) * (math.pi / n)
    y = np.linspace(0.0, height, 2 * rows + 1)
    rest = _rest_rings(radius, y, phi)
    uv = np.stack(np.broadcast_arrays(radius * phi[None, :], y[:, None]), axis=-1)
    mesh = BucklingMesh(rest, uv, periodic=True, subdiv=subdiv)
    return mesh, n, rows, phi, y


def _rest_rings(radius, y, phi) -> NDArray[np.float64]:
    """(len(y), len(phi), 3) the tube's control rings at rest: radius, heights y, no turn."""
    return _tube_points(np.full_like(y, radius), y, np.zeros_like(y), phi)


def _tube_points(r, y, psi, phi) -> NDArray[np.float64]:
    """(len(y), len(phi), 3) points of rings at heights y, radii r, turned by psi."""
    ang = phi[None, :] + psi[:, None]
    return np.stack(
        [
            r[:, None] * np.sin(ang),
            np.broadcast_to(y[:, None], ang.shape),
            r[:, None] * np.cos(ang),
        ],
        axis=-1,
    )


def _posed_rings(radius, height, y, n, compression, twist_deg, axis_folds):
    """Ring radii, heights and turn angles of the deformed tube's control rows."""
    c = compression
    # The folded diamonds' horizontal edges are chords (n a = 2 n R sin(pi/n) < 2 pi R):
    # the black control points move out as the diamonds deepen, so that a ring of fabric
    # keeps its rest length (3 % for n = 7 at full compression).
    bulge = math.pi / (n * math.sin(math.pi / n)) - 1.0
    alpha = math.sqrt(max(1.0 - (1.0 - c) ** 2, 0.0))
    r = np.full_like(y, radius * (1.0 - axis_folds) * (1.0 + bulge * alpha))
    psi = np.radians(twist_deg) * y / height
    dy = np.diff(y)
    chord = 2.0 * r[1:] * np.abs(np.sin(0.5 * np.diff(psi)))
    # Axial threads become helices of their compressed length (1 - c) dy.
    if c < 1.0 and np.any(chord > (1.0 - c) * dy):
        max_twist = np.degrees(2 * np.arcsin(min((1 - c) * dy.min() / (2 * r[0]), 1.0))) * (
            len(dy)
        )
        raise ValueError(
            f"twist_deg={twist_deg} is too large for this tube: its axial threads would have "
            f"to stretch (at most about {max_twist:.0f} degrees at compression {c})"
        )
    dy_new = np.sqrt(np.maximum(((1.0 - c) * dy) ** 2 - chord**2, 0.0))
    return r, np.concatenate([[0.0], np.cumsum(dy_new)]), psi


def cylinder(
    radius: float,
    height: float,
    fabric_lambda: float,
    compression: float = 0.0,
    twist_deg: float = 0.0,
    axis_folds: float = 0.0,
    *,
    subdiv: int = 6,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """A buckled fabric tube: the buckling mesh of an ideal cylinder (Sec. 5.3, Fig. 6, 9).

    Parameters
    ----------
    radius : rest radius R of the tube, cm (> 0).
    height : rest height H, cm (> 0); the tube stands on y = 0 along +Y.
    fabric_lambda : the fabric's lambda, cm^0.5 (Eq. 7; e.g. ``fabric("cotton").lam``).
    compression : axial compression in [0, 1]: the axial threads shorten to
        ``1 - compression`` of their length (0.3: the untwisted tube is 70 % as high);
        diamond buckling (Sec. 5.1).
    twist_deg : the top ring turns by this angle about +Y relative to the bottom
        (right-handed); the ends approach so that the axial threads, now helices, keep
        their (compressed) length; twist buckling (Sec. 5.2).
    axis_folds : compression across the axis in [0, 1): the control rings shrink to
        ``1 - axis_folds`` of the radius and the buckling mesh throws axis-aligned
        (curtain) folds to keep the horizontal threads' length (Sec. 5.2, step 4).
    subdiv : refined quads per control cell side (a patch is 2 subdiv quads wide).

    Returns
    -------
    V : (NV, 3) float64, cm.
    F : (m, 3) int64 triangles, counter-clockwise seen from outside.

    Raises
    ------
    ValueError for a non-positive radius or height, parameters out of range, or a
    radius too small for the fabric (Eq. 8).

    Examples
    --------
    A 4 cm cotton tube, 10 cm high: at rest it keeps its height and (nearly) its radius;
    compressed by 0.3 it is 7 cm high:

    >>> from usdgarment.folds import fabric
    >>> V, F = cylinder(4.0, 10.0, fabric("cotton").lam, subdiv=2)
    >>> V.shape[1], F.shape[1], round(float(V[:, 1].max()), 3)
    (3, 3, 10.0)
    >>> bool(np.allclose(np.hypot(V[:, 0], V[:, 2]), 4.0, atol=0.05))
    True
    >>> V, F = cylinder(4.0, 10.0, fabric("cotton").lam, compression=0.3, subdiv=2)
    >>> round(float(V[:, 1].max() - V[:, 1].min()), 3)
    7.0
    """
    radius = _finite(radius, "radius")
    height = _finite(height, "height")
    lam = _finite(fabric_lambda, "fabric_lambda")
    if radius <= 0:
        raise ValueError(f"radius must be > 0 cm, got {radius}")
    if height <= 0:
        raise ValueError(f"height must be > 0 cm, got {height}")
    compression = _finite(compression, "compression")
    if not 0.0 <= compression <= 1.0:
        raise ValueError(f"compression must be in [0, 1], got {compression}")
    axis_folds = _finite(axis_folds, "axis_folds")
    if not 0.0 <= axis_folds < 1.0:
        raise ValueError(f"axis_folds must be in [0, 1), got {axis_folds}")
    twist = _finite(twist_deg, "twist_deg")
    mesh, _, _, posed = _posed_controls(
        radius, height, lam, compression, twist, axis_folds, subdiv
    )
    V = mesh.evaluate(posed)
    return V, mesh.faces.copy()


def _posed_controls(radius, height, lam, compression, twist, axis_folds, subdiv):
    """The tube's buckling mesh, its rows' heights y and angles phi, the posed rings."""
    mesh, n, _, phi, y = _cylinder_layout(radius, height, lam, int(subdiv))
    r, yy, psi = _posed_rings(radius, height, y, n, compression, twist, axis_folds)
    return mesh, y, phi, _tube_points(r, yy, psi, phi)


def cylinder_controls(
    radius: float,
    height: float,
    fabric_lambda: float,
    compression: float = 0.0,
    twist_deg: float = 0.0,
    axis_folds: float = 0.0,
    *,
    subdiv: int = 6,
) -> tuple[BucklingMesh, NDArray[np.float64], NDArray[np.float64]]:
    """The pieces of :func:`cylinder` before evaluation: its buckling mesh (precomputed
    once per layout and shared), the rest and the posed control rings (Sec. 5.3).

    ``mesh.evaluate(posed)`` is :func:`cylinder`'s V. The parameters are
    :func:`cylinder`'s (checked there; here taken as given).

    Returns
    -------
    mesh : the :class:`BucklingMesh` of the tube (periodic around it).
    rest : (rows, 2n, 3) float64, cm, the control rings at rest (radius, heights y).
    posed : (rows, 2n, 3) float64, cm, the control rings compressed, twisted and shrunk.

    Examples
    --------
    >>> from usdgarment.folds import fabric
    >>> mesh, rest, posed = cylinder_controls(4.0, 10.0, fabric("cotton").lam, 0.3, subdiv=2)
    >>> rest.shape == posed.shape, round(float(np.ptp(posed[..., 1])), 3)
    (True, 7.0)
    >>> V, F = cylinder(4.0, 10.0, fabric("cotton").lam, 0.3, subdiv=2)
    >>> bool(np.array_equal(mesh.evaluate(posed), V))
    True
    """
    radius = float(radius)
    mesh, y, phi, posed = _posed_controls(
        radius,
        float(height),
        float(fabric_lambda),
        float(compression),
        float(twist_deg),
        float(axis_folds),
        subdiv,
    )
    return mesh, _rest_rings(radius, y, phi), posed
