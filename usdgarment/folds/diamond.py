"""Diamond buckling geometry of a fabric cylinder (paper Sec. 5.1, Eq. 4-8).

A cylinder of fabric of radius R compressed along its axis buckles into ``n`` diamonds
around its circumference; each diamond is two triangles of width ``a`` and height ``b``
folded onto each other (Fig. 7). The three relations of the paper are

    R^2 = (a/2)^2 + (R - b)^2            (Eq. 4, the triangles superpose when flat)
    a/2 = R sin(pi/n)                    (Eq. 5, n diamonds around)
    b   = lambda sqrt(R)                 (Eq. 6, lambda a fabric constant, cm^0.5)

from which lambda follows from one measurement (R0, n0) (Eq. 7) and n for any R (Eq. 8).

The three functions are kept in one module because they are one system of equations;
each is re-exported from :mod:`usdgarment.folds`.

Reconciling Eq. 8's floor with Eq. 4
------------------------------------
Eq. 8 rounds n down to an integer, so with a from Eq. 5 the value b = lambda sqrt(R) of
Eq. 6 no longer satisfies Eq. 4 exactly: Eq. 4 with Eq. 5 gives b = R (1 - cos(pi/n)),
which is >= lambda sqrt(R) because n is rounded down. :func:`diamond_size` returns Eq. 6's
b by default (the paper's step 3) and, with ``consistent=True``, the b of Eq. 4 computed
from a and R, as Sec. 6.1 of the paper does when it lays out the control mesh. The
buckling mesh uses the consistent value: only then do the diamond triangles fold flat.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["diamond_count", "diamond_size", "fabric_lambda"]


def _positive(x: ArrayLike, name: str) -> NDArray[np.float64]:
    arr = np.asarray(x, dtype=np.float64)
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
        raise ValueError(f"{name} must be finite and > 0, got {x!r}")
    return arr


def fabric_lambda(R0: ArrayLike, n0: ArrayLike) -> float | NDArray[np.float64]:
    """The fabric constant lambda from one measurement (paper Sec. 5.1, Eq. 7).

    ``lambda = sqrt(R0) (1 - cos(pi / n0))``.

    Parameters
    ----------
    R0 : radius of the measured fabric cylinder, cm (> 0); scalar or array.
    n0 : number of diamonds observed around it under axial compression (integer >= 2).

    Returns
    -------
    lambda in cm^0.5 (scalar for scalar input, else an array broadcast from the inputs).

    Raises
    ------
    ValueError if R0 is not positive or n0 is not an integer >= 2.

    Example
    -------
    >>> round(fabric_lambda(5.0, 6), 4)   # a 5 cm cylinder that buckles into 6 diamonds
    0.2996
    """
    R0a = _positive(R0, "R0")
    n0a = np.asarray(n0, dtype=np.float64)
    if not np.all(np.isfinite(n0a)) or np.any(n0a < 2) or np.any(n0a != np.round(n0a)):
        raise ValueError(f"n0 must be an integer >= 2 (diamonds around), got {n0!r}")
    lam = np.sqrt(R0a) * (1.0 - np.cos(np.pi / n0a))
    return float(lam) if lam.ndim == 0 else lam


def diamond_count(lam: ArrayLike, R: ArrayLike) -> int | NDArray[np.int64]:
    """Number of diamonds around a fabric cylinder of radius R (paper Sec. 5.1, Eq. 8).

    ``n = floor(pi / arccos(1 - lambda / sqrt(R)))``.

    Parameters
    ----------
    lam : fabric constant lambda, cm^0.5 (> 0), e.g. from :func:`fabric_lambda`.
    R : cylinder radius, cm (> 0). Scalars or broadcastable arrays.

    Returns
    -------
    n (int, or an int64 array), >= 2.

    Raises
    ------
    ValueError if lam or R is not positive, if ``lam / sqrt(R) >= 2`` (Eq. 8 has no
    solution: the arccos argument is <= -1) or if n < 2 (``lam / sqrt(R) > 1``: the
    cylinder is too thin for this fabric to form two diamonds).

    Example
    -------
    >>> lam = fabric_lambda(5.0, 6)
    >>> diamond_count(lam, 5.0), diamond_count(lam, 10.0)   # the measurement, a wider one
    (6, 7)
    """
    lama = _positive(lam, "lam")
    Ra = _positive(R, "R")
    q = lama / np.sqrt(Ra)
    if np.any(q >= 2.0):
        raise ValueError(
            f"Eq. 8 has no solution: lambda/sqrt(R) = {np.max(q):.4g} >= 2 "
            f"(lam={lam!r}, R={R!r}); the radius is too small for this fabric"
        )
    # The tiny slack keeps exact measurements (R = R0 of the fabric) on their n0.
    n = np.floor(np.pi / np.arccos(1.0 - q) * (1.0 + 1e-12)).astype(np.int64)
    if np.any(n < 2):
        raise ValueError(
            f"Eq. 8 gives n < 2 diamonds (lambda/sqrt(R) = {np.max(q):.4g} > 1, "
            f"lam={lam!r}, R={R!r}); the radius is too small for this fabric"
        )
    return int(n) if n.ndim == 0 else n


def diamond_size(
    lam: ArrayLike, R: ArrayLike, *, consistent: bool = False
) -> tuple[int | NDArray[np.int64], float | NDArray, float | NDArray]:
    """Diamond count and size on a fabric cylinder (paper Sec. 5.1, Eq. 5, 6, 8).

    Parameters
    ----------
    lam : fabric constant lambda, cm^0.5 (> 0).
    R : cylinder radius, cm (> 0). Scalars or broadcastable arrays.
    consistent : if False (default) b is Eq. 6's ``lambda sqrt(R)``; if True b is computed
        from a and R with Eq. 4, ``b = R - sqrt(R^2 - (a/2)^2) = R (1 - cos(pi/n))``, so
        that (a, b, R) satisfy Eq. 4 exactly despite Eq. 8's floor (see the module
        docstring); this is what the buckling mesh uses.

    Returns
    -------
    (n, a, b): n diamonds around (Eq. 8), their width a = 2 R sin(pi/n) in cm (Eq. 5) and
    half-height b in cm.

    Raises
    ------
    ValueError as :func:`diamond_count`.

    Example
    -------
    >>> n, a, b = diamond_size(fabric_lambda(5.0, 6), 10.0)
    >>> n, round(a, 3), round(b, 3)
    (7, 8.678, 0.947)
    """
    n = diamond_count(lam, R)
    Ra = np.asarray(R, dtype=np.float64)
    na = np.asarray(n, dtype=np.float64)
    a = 2.0 * Ra * np.sin(np.pi / na)
    if consistent:
        b = Ra * (1.0 - np.cos(np.pi / na))
    else:
        b = np.asarray(lam, dtype=np.float64) * np.sqrt(Ra) * np.ones_like(a)
    if np.ndim(n) == 0:
        return n, float(a), float(b)
    return n, a, b
