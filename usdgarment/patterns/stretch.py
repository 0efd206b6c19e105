"""Per-face L2 stretch of a pattern against its 3D panel (Sander et al. 2001; paper Sec. 4.4).

Used for the ``stretch`` heat-map primvar. The area-weighted global value and the other
distortion measures live in ``usdgarment.metrics``.
"""

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usdgarment.geometry import validate_faces, validate_points


def face_stretch(V: ArrayLike, F: ArrayLike, UV: ArrayLike) -> NDArray[np.float64]:
    """L2 stretch of every triangle of the map from the 2D pattern to the 3D surface.

    Sander, Snyder, Gortler, Hoppe 2001, "Texture mapping progressive meshes", Sec. 3: for
    a triangle with pattern corners ``(s_i, t_i)`` and 3D corners ``q_i`` the affine map
    ``S(s, t)`` has the partial derivatives

        S_s = (q1 (t2 - t3) + q2 (t3 - t1) + q3 (t1 - t2)) / (2 A)
        S_t = (q1 (s3 - s2) + q2 (s1 - s3) + q3 (s2 - s1)) / (2 A)

    with ``A`` the signed 2D area; with ``a = S_s.S_s``, ``b = S_s.S_t``, ``c = S_t.S_t``
    the singular values are ``Gamma, gamma = sqrt(((a + c) +- sqrt((a - c)^2 + 4 b^2)) / 2)``
    and the per-triangle L2 stretch is ``sqrt((Gamma^2 + gamma^2) / 2) = sqrt((a + c) / 2)``.

    The pattern is first scaled uniformly so that its total 2D area equals the total 3D
    area, so 1 means isometric for every face of a developable panel and a 2:1 stretch in
    one direction gives ``sqrt(1.25)``.

    Parameters
    ----------
    V : (n,3) float, 3D vertex positions in cm.
    F : (m,3) int, triangles.
    UV : (n,2) float, pattern positions (any unit; normalised as above).

    Returns
    -------
    (m,) float64, L2 stretch per face; ``inf`` for a face with zero 2D area, and for a
    flipped face the value of its mirror image (stretch does not see orientation).

    Examples
    --------
    >>> import numpy as np
    >>> V = np.array([[0.0, 0, 0], [4, 0, 0], [0, 3, 0], [4, 3, 0]])
    >>> F = np.array([[0, 1, 3], [0, 3, 2]])
    >>> face_stretch(V, F, V[:, :2]).round(3).tolist()  # isometric
    [1.0, 1.0]
    >>> face_stretch(V, F, V[:, :2] * [2, 1]).round(3).tolist()  # 2:1 in u
    [1.118, 1.118]
    """
    V = validate_points(V, "V")
    UV = validate_points(UV, "UV", dim=2)
    if len(UV) != len(V):
        raise ValueError(f"UV must have shape ({len(V)},2), got {UV.shape}")
    F = np.asarray(F)
    if F.shape == (0, 3) and np.issubdtype(F.dtype, np.integer):
        return np.zeros(0)
    F = validate_faces(F, len(V))
    q1, q2, q3 = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    s1, s2, s3 = (UV[F[:, i], 0] for i in range(3))
    t1, t2, t3 = (UV[F[:, i], 1] for i in range(3))
    area2d = 0.5 * ((s2 - s1) * (t3 - t1) - (s3 - s1) * (t2 - t1))
    area3d = 0.5 * np.linalg.norm(np.cross(q2 - q1, q3 - q1), axis=1)
    total2d = np.abs(area2d).sum()
    if total2d <= 0.0:
        raise ValueError("UV has zero total area")
    # Scaling UV by k scales S_s, S_t by 1/k: k^2 = total3d / total2d.
    k = np.sqrt(area3d.sum() / total2d)
    with np.errstate(divide="ignore", invalid="ignore"):
        Ss = (q1 * (t2 - t3)[:, None] + q2 * (t3 - t1)[:, None] + q3 * (t1 - t2)[:, None]) / (
            2.0 * area2d[:, None]
        )
        St = (q1 * (s3 - s2)[:, None] + q2 * (s1 - s3)[:, None] + q3 * (s2 - s1)[:, None]) / (
            2.0 * area2d[:, None]
        )
        out = np.sqrt(0.5 * ((Ss * Ss).sum(1) + (St * St).sum(1))) / k
    out[area2d == 0.0] = np.inf
    return out
