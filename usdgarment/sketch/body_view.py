"""The body seen from the front: its outline, its depth and the medial surface P (Sec. 3).

[TCH04] place the silhouette lines in "the medial plane P that faces the user and cuts the
mannequin between its front and back parts". A single constant-z plane does that badly for
a real body: the arms, the legs and the torso do not share one mid-depth (the MakeHuman
arms hang slightly forward, the buttocks reach farther back than the belly reaches forward),
so a silhouette line beside an arm would sit off-centre and the front and back of a sleeve
would get unequal depths. We use instead the *medial height field* ``z_m(x, y)``: over the
body's front-view outline it is the mid-depth ``(z_front + z_back) / 2`` of the body along
the view ray; outside the outline it is extended harmonically (the smoothest continuation,
so P stays a smooth surface facing the viewer) and lightly smoothed. Where the body is a
single convex part (a limb, the torso) this is exactly the plane through its middle.

Everything is sampled on a regular grid in the view plane through the signed distance
field (columns along z), vectorised.
"""

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from usdgarment.sketch._geometry import _harmonic_fill

if TYPE_CHECKING:
    from usdgarment.body import DistanceField


@dataclass(frozen=True, eq=False)
class BodyView:
    """The body on a front-view grid: cell ``(j, i)`` is at ``(x0 + i*h, y0 + j*h)``.

    Attributes
    ----------
    x0, y0, h : grid origin and spacing in cm.
    over : (ny,nx) bool, the body covers this point in the front view.
    z_front, z_back : (ny,nx) float64, body depth along the view ray (nan off the body).
    z_mid : (ny,nx) float64, the medial surface P (defined everywhere).
    z_lo, z_hi : the field's box along z in cm (the depth range rays may search).

    Example
    -------
    >>> import numpy as np
    >>> from usdgarment.body import DistanceField, capsule_body
    >>> body = capsule_body()
    >>> field = DistanceField.from_mesh(body.points, body.faces, voxel=2.0)
    >>> view = body_view(field, [-40.0, 60.0], [40.0, 140.0], spacing=2.0)  # hips to chest
    >>> bool(abs(view.medial(np.array([[0.0, 100.0]]))[0]) < 0.5)  # the body's middle in z
    True
    """

    x0: float
    y0: float
    h: float
    over: NDArray[np.bool_]
    z_front: NDArray[np.float64]
    z_back: NDArray[np.float64]
    z_mid: NDArray[np.float64]
    z_lo: float
    z_hi: float

    def medial(self, P2: ArrayLike) -> NDArray[np.float64]:
        """z of the medial surface P at the points P2 (k,2) cm (bilinear)."""
        return _bilinear(self.z_mid, self.x0, self.y0, self.h, np.asarray(P2, float))

    def covers(self, P2: ArrayLike) -> NDArray[np.bool_]:
        """(k,) True where the body covers the points P2 (k,2) in the front view."""
        P2 = np.asarray(P2, float)
        i = np.rint((P2[:, 0] - self.x0) / self.h).astype(np.int64)
        j = np.rint((P2[:, 1] - self.y0) / self.h).astype(np.int64)
        ny, nx = self.over.shape
        ok = (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
        out = np.zeros(len(P2), bool)
        out[ok] = self.over[j[ok], i[ok]]
        return out

    def part(self, P2: ArrayLike) -> list[str]:
        """Body part under (or nearest to) each point: ``"torso"``, ``"arm"`` or ``"leg"``.

        In each grid row the body's outline splits into runs; the run holding x = 0 is the
        torso (the mannequin is centred on x = 0), other runs are arms above the crotch and
        legs below it (the crotch is the lowest covered cell on the column x = 0).
        """
        P2 = np.atleast_2d(np.asarray(P2, float))
        ny, nx = self.over.shape
        i0 = int(np.clip(np.rint(-self.x0 / self.h), 0, nx - 1))
        centre = np.flatnonzero(self.over[:, i0])
        crotch = self.y0 + self.h * (centre.min() if len(centre) else -1e9)
        out = []
        for x, y in P2:
            j = int(np.clip(np.rint((y - self.y0) / self.h), 0, ny - 1))
            row = self.over[j]
            cells = np.flatnonzero(row)
            if len(cells) == 0:
                out.append("torso")
                continue
            i = int(np.clip(np.rint((x - self.x0) / self.h), 0, nx - 1))
            k = cells[np.argmin(np.abs(cells - i))]
            lo, hi = k, k
            while lo > 0 and row[lo - 1]:
                lo -= 1
            while hi < nx - 1 and row[hi + 1]:
                hi += 1
            if lo <= i0 <= hi:
                out.append("torso")
            else:
                out.append("leg" if y < crotch else "arm")
        return out


def body_view(
    field: "DistanceField",
    lo: ArrayLike,
    hi: ArrayLike,
    *,
    spacing: float = 1.0,
    z_range: tuple[float, float] | None = None,
) -> BodyView:
    """Sample the body's front view and medial surface over the box ``lo``-``hi`` (Sec. 3).

    Parameters
    ----------
    field : the body's signed distance field (``sample((k,3)) -> (k,)`` cm, negative inside,
        and ``bounds`` (2,3) cm).
    lo, hi : (2,) corners of the view-plane rectangle to sample, cm.
    spacing : grid spacing in cm (also the step along the view ray).
    z_range : depth range to search along the view ray; default the field's box along z.

    Returns
    -------
    BodyView. The z_front/z_back crossings are located to a fraction of ``spacing`` by
    linear interpolation of the distance between the samples around the sign change.

    Example
    -------
    >>> import numpy as np
    >>> from usdgarment.body import DistanceField, capsule_body
    >>> body = capsule_body()
    >>> field = DistanceField.from_mesh(body.points, body.faces, voxel=2.0)
    >>> view = body_view(field, [-40.0, 60.0], [40.0, 140.0], spacing=2.0)  # hips to chest
    >>> view.over.shape  # (rows along y, columns along x) of 2 cm cells
    (41, 41)
    >>> view.part(np.array([[0.0, 100.0]]))
    ['torso']
    """
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    h = float(spacing)
    if not h > 0:
        raise ValueError(f"spacing must be positive, got {spacing}")
    nx = int(np.ceil((hi[0] - lo[0]) / h)) + 1
    ny = int(np.ceil((hi[1] - lo[1]) / h)) + 1
    b = np.asarray(field.bounds, float)
    z_lo, z_hi = float(b[0, 2]), float(b[1, 2])
    if z_range is None:
        z_range = (z_lo, z_hi)
    zs = np.arange(max(z_range[0], z_lo), min(z_range[1], z_hi) + 0.5 * h, h)
    X, Y = np.meshgrid(lo[0] + h * np.arange(nx), lo[1] + h * np.arange(ny))
    nz = len(zs)
    Pc = np.empty((ny * nx * nz, 3))
    Pc[:, 0] = np.repeat(X.ravel(), nz)
    Pc[:, 1] = np.repeat(Y.ravel(), nz)
    Pc[:, 2] = np.tile(zs, ny * nx)
    S = field.sample(Pc).reshape(ny * nx, nz)
    inside = S < 0
    over = inside.any(axis=1)
    k_f = nz - 1 - np.argmax(inside[:, ::-1], axis=1)  # last inside sample
    k_b = np.argmax(inside, axis=1)  # first inside sample
    r = np.arange(ny * nx)
    z_front = np.full(ny * nx, np.nan)
    z_back = np.full(ny * nx, np.nan)
    kf1 = np.minimum(k_f + 1, nz - 1)
    kb0 = np.maximum(k_b - 1, 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        tf = np.clip(S[r, k_f] / (S[r, k_f] - S[r, kf1]), 0, 1)
        tb = np.clip(S[r, k_b] / (S[r, k_b] - S[r, kb0]), 0, 1)
    z_front[over] = (zs[k_f] + h * np.nan_to_num(tf))[over]
    z_back[over] = (zs[k_b] - h * np.nan_to_num(tb))[over]
    mid = np.where(over, 0.5 * (z_front + z_back), 0.0)
    L = _grid_laplacian(ny, nx)
    if over.any():
        mid = _harmonic_fill(L, mid, over)
        A = sp.identity(ny * nx) + 0.25 * L  # one step of the 5-point smoothing mask
        for _ in range(4):
            mid = A @ mid
    shape = (ny, nx)
    return BodyView(
        float(lo[0]),
        float(lo[1]),
        h,
        over.reshape(shape),
        z_front.reshape(shape),
        z_back.reshape(shape),
        mid.reshape(shape),
        float(z_lo),
        float(z_hi),
    )


def _grid_laplacian(ny: int, nx: int) -> sp.csr_matrix:
    """5-point graph Laplacian (negative semi-definite) of an ny x nx grid, row-major."""
    idx = np.arange(ny * nx).reshape(ny, nx)
    a = np.concatenate([idx[:, :-1].ravel(), idx[:-1, :].ravel()])
    b = np.concatenate([idx[:, 1:].ravel(), idx[1:, :].ravel()])
    W = sp.coo_matrix((np.ones(2 * len(a)), (np.r_[a, b], np.r_[b, a])), shape=(ny * nx,) * 2)
    W = W.tocsr()
    return W - sp.diags(np.asarray(W.sum(axis=1)).ravel())


def _bilinear(G: NDArray, x0: float, y0: float, h: float, P2: NDArray) -> NDArray[np.float64]:
    ny, nx = G.shape
    u = np.clip((P2[:, 0] - x0) / h, 0, nx - 1 - 1e-9)
    v = np.clip((P2[:, 1] - y0) / h, 0, ny - 1 - 1e-9)
    i, j = np.floor(u).astype(np.int64), np.floor(v).astype(np.int64)
    i1, j1 = np.minimum(i + 1, nx - 1), np.minimum(j + 1, ny - 1)
    fu, fv = u - i, v - j
    return (
        G[j, i] * (1 - fu) * (1 - fv)
        + G[j, i1] * fu * (1 - fv)
        + G[j1, i] * (1 - fu) * fv
        + G[j1, i1] * fu * fv
    )
