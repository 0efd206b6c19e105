"""Pattern data as per-face-corner / per-face arrays in the garment's face order.

These are the ``primvars:st``, ``primvars:pattern`` (faceVarying) and ``primvars:stretch``
(uniform) values of ``/Garment/Surface`` (paper Sec. 4.4, Fig. 4).
"""

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from usdgarment.patterns.pack import Packing
from usdgarment.patterns.pattern import Pattern
from usdgarment.patterns.stretch import face_stretch
from usdgarment.sketch.garment_mesh import GarmentMesh


def st_per_corner(
    patterns: Sequence[Pattern], packing: Packing, garment: GarmentMesh
) -> NDArray[np.float64]:
    """(m*3,2) faceVarying st in [0,1] in the face-corner order of ``garment.F``.

    Row ``3 f + k`` is corner ``k`` of garment face ``f``. ``patterns[i]`` must be the
    pattern that ``packing.offsets[i]`` places; every garment face must belong to exactly
    one pattern (else ValueError).

    Examples
    --------
    Two flat 10 x 30 cm panels, mirror images through x = 0 sewn along it (their own
    xy is an exact flattening):

    >>> import numpy as np
    >>> from usdgarment.patterns import make_pattern
    >>> from usdgarment.sketch import GarmentMesh, Seam
    >>> V = np.array([[-10.0, 0, 0], [0, 0, 0], [10, 0, 0], [-10, 30, 0], [0, 30, 0], [10, 30, 0]])
    >>> F = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
    >>> side = Seam("side", "seam", (0, 1), np.array([[1, 4]]))
    >>> g = GarmentMesh(V, F, np.array([0, 0, 1, 1]), ("left", "right"), (side,))
    >>> left, right = (make_pattern(g, p, g.split_panel(p).V[:, :2]) for p in (0, 1))
    >>> from usdgarment.patterns import pack
    >>> st = st_per_corner([left, right], pack([left, right]), g)
    >>> st.shape, bool(((st >= 0) & (st <= 1)).all())
    ((12, 2), True)
    """
    if len(packing.offsets) != len(patterns):
        raise ValueError(f"packing has {len(packing.offsets)} pieces, patterns {len(patterns)}")
    values = [packing.st(i, pt) for i, pt in enumerate(patterns)]
    return _per_corner(values, patterns, garment, "st")


def pattern_per_corner(patterns: Sequence[Pattern], garment: GarmentMesh) -> NDArray[np.float64]:
    """(m*3,2) faceVarying true-size pattern positions (cm) in ``garment.F`` corner order.

    Examples
    --------
    Two flat 10 x 30 cm panels, mirror images through x = 0 sewn along it (their own
    xy is an exact flattening):

    >>> import numpy as np
    >>> from usdgarment.patterns import make_pattern
    >>> from usdgarment.sketch import GarmentMesh, Seam
    >>> V = np.array([[-10.0, 0, 0], [0, 0, 0], [10, 0, 0], [-10, 30, 0], [0, 30, 0], [10, 30, 0]])
    >>> F = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
    >>> side = Seam("side", "seam", (0, 1), np.array([[1, 4]]))
    >>> g = GarmentMesh(V, F, np.array([0, 0, 1, 1]), ("left", "right"), (side,))
    >>> left, right = (make_pattern(g, p, g.split_panel(p).V[:, :2]) for p in (0, 1))
    >>> UV = pattern_per_corner([left, right], g)
    >>> UV.shape, bool(np.allclose(UV[:, 1], V[F.ravel(), 1]))  # flat panels: y is kept
    ((12, 2), True)
    """
    return _per_corner([pt.UV for pt in patterns], patterns, garment, "pattern")


def stretch_per_face(patterns: Sequence[Pattern], garment: GarmentMesh) -> NDArray[np.float64]:
    """(m,) L2 stretch (Sander et al. 2001, see ``face_stretch``) of every garment face.

    Each pattern is normalised to its own 3D area, as ``face_stretch`` does.

    Examples
    --------
    Two flat 10 x 30 cm panels, mirror images through x = 0 sewn along it (their own
    xy is an exact flattening); the right one's pattern stretched 2:1 in x gives
    ``sqrt(1.25)`` on its two faces.

    >>> import numpy as np
    >>> from usdgarment.patterns import make_pattern
    >>> from usdgarment.sketch import GarmentMesh, Seam
    >>> V = np.array([[-10.0, 0, 0], [0, 0, 0], [10, 0, 0], [-10, 30, 0], [0, 30, 0], [10, 30, 0]])
    >>> F = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
    >>> side = Seam("side", "seam", (0, 1), np.array([[1, 4]]))
    >>> g = GarmentMesh(V, F, np.array([0, 0, 1, 1]), ("left", "right"), (side,))
    >>> left, right = (make_pattern(g, p, g.split_panel(p).V[:, :2]) for p in (0, 1))
    >>> wide = make_pattern(g, 1, g.split_panel(1).V[:, :2] * [2, 1])
    >>> stretch_per_face([left, right], g).round(3).tolist()
    [1.0, 1.0, 1.0, 1.0]
    >>> stretch_per_face([left, wide], g).round(3).tolist()
    [1.0, 1.0, 1.118, 1.118]
    """
    out = np.full(len(garment.F), np.nan)
    hits = np.zeros(len(garment.F), np.int64)
    for pt in patterns:
        out[pt.faces] = face_stretch(pt.V, pt.F, pt.UV)
        np.add.at(hits, pt.faces, 1)
    _check_cover(hits, "stretch")
    return out


def _per_corner(
    values: list[NDArray], patterns: Sequence[Pattern], garment: GarmentMesh, what: str
) -> NDArray[np.float64]:
    m = len(garment.F)
    out = np.full((m, 3, 2), np.nan)
    hits = np.zeros(m, np.int64)
    for val, pt in zip(values, patterns, strict=True):
        # cut_mesh keeps each face's corner order, so corner k of a pattern triangle is
        # corner k of its garment face.
        if not np.array_equal(pt.vertices[pt.F], garment.F[pt.faces]):
            raise ValueError(f"pattern {pt.name!r} does not match the garment's faces")
        out[pt.faces] = val[pt.F]
        np.add.at(hits, pt.faces, 1)
    _check_cover(hits, what)
    return out.reshape(3 * m, 2)


def _check_cover(hits: NDArray, what: str) -> None:
    bad = np.flatnonzero(hits != 1)
    if len(bad):
        raise ValueError(
            f"{what}: {len(bad)} garment faces are not covered by exactly one pattern "
            f"(first: face {int(bad[0])})"
        )
