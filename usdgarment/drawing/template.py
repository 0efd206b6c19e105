"""The template's picture of the mannequin: a shaded view and its outline, per side.

What the designer draws over (Sec. 3: the strokes are drawn over front and back views of
the mannequin). The shading is ``usdgarment.preview.render``'s flat Lambert view of the
rest mesh, framed so that its pixels fall exactly on the sheet's view rectangle; the
outline is the boundary of the covered pixels, smoothed, as a vector path in page mm.
"""

import base64
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usdgarment.drawing.png import png_bytes
from usdgarment.drawing.sheet import MM_PER_CM, Sheet
from usdgarment.preview.render import render

BODY_RGB = (0.86, 0.80, 0.74)


@dataclass(frozen=True, eq=False)
class BodyPicture:
    """One view of the body on the sheet.

    Attributes
    ----------
    side : ``"front"`` or ``"back"``.
    image : (h,w,4) uint8 RGBA shading, transparent off the body; it spans the view's
        rectangle ``Sheet.view_box(side)`` exactly.
    outline : closed loops (k,2) float64 in page mm, the body's outline in this view.

    Example
    -------
    >>> from usdgarment.body import capsule_body
    >>> from usdgarment.drawing import sheet_for_body
    >>> body = capsule_body()
    >>> sheet = sheet_for_body(body.points)
    >>> front, back = body_pictures(body.points, body.faces, sheet, px_per_cm=1.0)
    >>> len(front.outline), front.outline[0].shape[1]  # one closed loop, in page mm
    (1, 2)
    """

    side: str
    image: NDArray[np.uint8]
    outline: tuple[NDArray[np.float64], ...]

    def png(self) -> bytes:
        return png_bytes(self.image)

    def data_uri(self) -> str:
        return "data:image/png;base64," + base64.b64encode(self.png()).decode("ascii")


def body_pictures(
    V: ArrayLike, F: ArrayLike, sheet: Sheet, *, px_per_cm: float = 4.0
) -> tuple[BodyPicture, BodyPicture]:
    """The front and back pictures of the rest mesh V (n,3) cm, F (m,3) on ``sheet``.

    ``px_per_cm`` sets the shading's resolution (4: one pixel per 2.5 mm); the outline is
    traced on the same pixels and smoothed, so it is within about one pixel of the body.

    Example
    -------
    >>> from usdgarment.body import capsule_body
    >>> from usdgarment.drawing import sheet_for_body
    >>> body = capsule_body()
    >>> sheet = sheet_for_body(body.points)
    >>> front, back = body_pictures(body.points, body.faces, sheet, px_per_cm=1.0)
    >>> front.side, back.side, front.image.shape  # 160 x 190 cm at one pixel per cm, RGBA
    ('front', 'back', (190, 160, 4))
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    w = int(round(2 * sheet.x_half * px_per_cm))
    h = int(round((sheet.y_hi - sheet.y_lo) * px_per_cm))
    # render() fits the bounds with a 5 % margin: bounds of 0.9 x the view make its scale
    # exactly px_per_cm and the image exactly the view's rectangle.
    ex, ey = 0.9 * sheet.x_half, 0.45 * (sheet.y_hi - sheet.y_lo)
    cy = 0.5 * (sheet.y_lo + sheet.y_hi)
    zlo, zhi = float(V[:, 2].min()), float(V[:, 2].max())
    bounds = ((-ex, cy - ey, zlo), (ex, cy + ey, zhi))
    out = []
    for side in ("front", "back"):
        rgb = render([(V, F, BODY_RGB)], view=side, size=(w, h), bounds=bounds)
        mask = np.any(rgb != 255, axis=2)
        alpha = np.where(mask, 255, 0).astype(np.uint8)
        image = np.concatenate([rgb, alpha[..., None]], axis=2)
        x, y, _, _ = sheet.view_box(side)
        mm = MM_PER_CM / px_per_cm
        loops = tuple(x_y * mm + (x, y) for x_y in mask_outline(mask))
        out.append(BodyPicture(side, image, loops))
    return out[0], out[1]


def mask_outline(mask: ArrayLike, *, min_pixels: int = 12, smoothing: int = 3) -> list:
    """Closed outlines of the True regions of a (h,w) bool mask, in pixel units.

    The boundary between covered and empty pixels is chained into loops (pixel corners at
    integer coordinates; pixel (j, i) covers [i, i+1] x [j, j+1]); each loop is replaced
    by its edge midpoints and smoothed by ``smoothing`` passes of a [1 2 1] mask. Loops
    shorter than ``min_pixels`` edges (specks) are dropped. Loops come out in a fixed
    order (by their first corner), so the result is deterministic.

    Example
    -------
    >>> import numpy as np
    >>> mask = np.zeros((5, 5), bool)
    >>> mask[1:4, 1:4] = True  # a 3 x 3 pixel square
    >>> loops = mask_outline(mask)
    >>> len(loops), bool(np.all((loops[0] > 1) & (loops[0] < 4)))
    (1, True)
    """
    m = np.pad(np.asarray(mask, dtype=bool), 1)
    nxt: dict[tuple[int, int], list[tuple[int, int]]] = {}

    def add(a, b):
        nxt.setdefault(a, []).append(b)

    # directed edges with the covered pixel on the left (y down: clockwise on screen)
    jj, ii = np.nonzero(m[1:, :] & ~m[:-1, :])  # covered below, empty above: top edge
    for j, i in zip(jj + 1, ii, strict=True):
        add((i, j), (i + 1, j))
    jj, ii = np.nonzero(m[:-1, :] & ~m[1:, :])  # bottom edge
    for j, i in zip(jj + 1, ii, strict=True):
        add((i + 1, j), (i, j))
    jj, ii = np.nonzero(m[:, 1:] & ~m[:, :-1])  # left edge
    for j, i in zip(jj, ii + 1, strict=True):
        add((i, j + 1), (i, j))
    jj, ii = np.nonzero(m[:, :-1] & ~m[:, 1:])  # right edge
    for j, i in zip(jj, ii + 1, strict=True):
        add((i, j), (i, j + 1))
    loops = []
    for start in sorted(nxt, key=lambda p: (p[1], p[0])):
        while nxt.get(start):
            loop = [start]
            cur = nxt[start].pop()
            while cur != start:
                loop.append(cur)
                cur = nxt[cur].pop()
            if len(loop) >= min_pixels:
                P = np.array(loop, dtype=np.float64) - 1.0  # undo the padding
                P = 0.5 * (P + np.roll(P, -1, axis=0))
                for _ in range(smoothing):
                    P = 0.25 * np.roll(P, 1, axis=0) + 0.5 * P + 0.25 * np.roll(P, -1, axis=0)
                loops.append(P)
    return loops
