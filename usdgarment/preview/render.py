"""Orthographic flat-shaded previews of triangle meshes and polylines.

A z-buffer rasteriser in numpy, used to look at the mannequin, its poses and the
garments at every stage. It is a viewing aid, not part of the paper's method.

Views (world in cm, Y up, the mannequin facing +Z):

- ``"front"``: the camera looks along -Z; +X to the right, +Y up (the body faces us).
- ``"back"``: looks along +Z; -X to the right, +Y up.
- ``"side"``: looks along -X from +X; -Z to the right, +Y up (the body faces left).
- ``"top"``: looks along -Y from above; +X to the right, -Z up (the front at the bottom).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

_log = logging.getLogger(__name__)

# Per view: rows are the world directions of image right, image up and towards the camera.
VIEWS: dict[str, NDArray[np.float64]] = {
    "front": np.array([[1.0, 0, 0], [0, 1, 0], [0, 0, 1]]),
    "back": np.array([[-1.0, 0, 0], [0, 1, 0], [0, 0, -1]]),
    "side": np.array([[0, 0, -1.0], [0, 1, 0], [1, 0, 0]]),
    "top": np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]),
}

# Light direction in camera space (towards the light): from the upper left, in front.
_LIGHT = np.array([-0.35, 0.45, 1.0]) / np.linalg.norm([-0.35, 0.45, 1.0])
_AMBIENT = 0.25
_MARGIN = 0.05
# Bound on (triangle, pixel) candidate pairs processed at once, to cap memory.
_CHUNK = 2_000_000


def _as_colour(rgb: ArrayLike, m: int, name: str) -> NDArray[np.float64]:
    c = np.asarray(rgb, dtype=np.float64)
    if c.shape == (3,):
        c = np.broadcast_to(c, (m, 3))
    if c.shape != (m, 3) or not np.all(np.isfinite(c)):
        raise ValueError(f"{name}: colour must be an RGB triple or an ({m},3) array")
    return np.clip(c, 0.0, 1.0)


def _check_meshes(meshes):
    out = []
    for k, item in enumerate(meshes):
        try:
            V, F, rgb = item
        except (TypeError, ValueError):
            raise ValueError(f"meshes[{k}] must be a (V, F, rgb) triple") from None
        V = np.asarray(V, dtype=np.float64)
        F = np.asarray(F, dtype=np.int64)
        if V.ndim != 2 or V.shape[1] != 3:
            raise ValueError(f"meshes[{k}]: V must have shape (n,3), got {V.shape}")
        if F.size == 0:
            F = F.reshape(0, 3)
        if F.ndim != 2 or F.shape[1] != 3:
            raise ValueError(f"meshes[{k}]: F must have shape (m,3), got {F.shape}")
        if F.size and (F.min() < 0 or F.max() >= len(V)):
            raise ValueError(f"meshes[{k}]: F indexes outside V")
        if not np.all(np.isfinite(V)):
            raise ValueError(f"meshes[{k}]: V holds non-finite values")
        out.append((V, F, _as_colour(rgb, len(F), f"meshes[{k}]")))
    return out


def _check_lines(lines):
    out = []
    for k, item in enumerate(lines):
        try:
            P, rgb = item
        except (TypeError, ValueError):
            raise ValueError(f"lines[{k}] must be a (P, rgb) pair") from None
        P = np.asarray(P, dtype=np.float64)
        if P.ndim != 2 or P.shape[1] != 3:
            raise ValueError(f"lines[{k}]: P must have shape (k,3), got {P.shape}")
        if not np.all(np.isfinite(P)):
            raise ValueError(f"lines[{k}]: P holds non-finite values")
        out.append((P, _as_colour(rgb, 1, f"lines[{k}]")[0]))
    return out


def _frame(view_pts: NDArray[np.float64], width: int, height: int):
    """Scale and offset mapping view-plane (u, v) to pixel (x, y), y growing downwards."""
    lo = view_pts[:, :2].min(axis=0)
    hi = view_pts[:, :2].max(axis=0)
    extent = np.maximum(hi - lo, 1e-9)
    scale = (1.0 - 2 * _MARGIN) * min(width / extent[0], height / extent[1])
    centre = 0.5 * (lo + hi)
    return scale, centre


def _to_pixels(Q, scale, centre, width, height):
    x = (Q[:, 0] - centre[0]) * scale + 0.5 * width
    y = 0.5 * height - (Q[:, 1] - centre[1]) * scale
    return np.stack([x, y, Q[:, 2]], axis=1)


def _rasterise(S, F, width, height):
    """Nearest face per pixel: (h*w,) int64 face index or -1. S: (n,3) pixel x, y, depth."""
    depth = np.full(width * height, -np.inf)
    face = np.full(width * height, -1, dtype=np.int64)
    if len(F) == 0:
        return face
    A, B, C = S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]
    area = (B[:, 0] - A[:, 0]) * (C[:, 1] - A[:, 1]) - (C[:, 0] - A[:, 0]) * (B[:, 1] - A[:, 1])
    xs = np.stack([A[:, 0], B[:, 0], C[:, 0]], axis=1)
    ys = np.stack([A[:, 1], B[:, 1], C[:, 1]], axis=1)
    # pixel centres at integer + 0.5: covered columns are ceil(min - 0.5) .. floor(max - 0.5)
    x0 = np.clip(np.ceil(xs.min(axis=1) - 0.5), 0, width).astype(np.int64)
    x1 = np.clip(np.floor(xs.max(axis=1) - 0.5), -1, width - 1).astype(np.int64)
    y0 = np.clip(np.ceil(ys.min(axis=1) - 0.5), 0, height).astype(np.int64)
    y1 = np.clip(np.floor(ys.max(axis=1) - 0.5), -1, height - 1).astype(np.int64)
    bw = x1 - x0 + 1
    bh = y1 - y0 + 1
    keep = np.flatnonzero((bw > 0) & (bh > 0) & (np.abs(area) > 1e-12))
    counts = bw[keep] * bh[keep]
    ends = np.cumsum(counts)
    start = 0
    while start < len(keep):
        base = ends[start - 1] if start else 0
        stop = int(np.searchsorted(ends, base + _CHUNK, side="right"))
        stop = max(stop, start + 1)
        tri = keep[start:stop]
        cnt = counts[start:stop]
        total = int(cnt.sum())
        t = np.repeat(tri, cnt)
        off = np.arange(total) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        px = x0[t] + off % bw[t]
        py = y0[t] + off // bw[t]
        cx = px + 0.5
        cy = py + 0.5
        a, b, c = A[t], B[t], C[t]
        inv = 1.0 / area[t]
        w0 = ((b[:, 0] - cx) * (c[:, 1] - cy) - (c[:, 0] - cx) * (b[:, 1] - cy)) * inv
        w1 = ((c[:, 0] - cx) * (a[:, 1] - cy) - (a[:, 0] - cx) * (c[:, 1] - cy)) * inv
        w2 = 1.0 - w0 - w1
        eps = -1e-9
        inside = (w0 >= eps) & (w1 >= eps) & (w2 >= eps)
        z = w0 * a[:, 2] + w1 * b[:, 2] + w2 * c[:, 2]
        pix = (py * width + px)[inside]
        z = z[inside]
        t = t[inside]
        # nearest (largest depth towards the camera) per pixel within the chunk
        order = np.lexsort((-z, pix))
        pix, z, t = pix[order], z[order], t[order]
        first = np.ones(len(pix), dtype=bool)
        first[1:] = pix[1:] != pix[:-1]
        pix, z, t = pix[first], z[first], t[first]
        better = z > depth[pix]
        depth[pix[better]] = z[better]
        face[pix[better]] = t[better]
        start = stop
    return face


def _draw_lines(image, lines_px, width, height):
    for P, rgb in lines_px:
        if len(P) == 0:
            continue
        if len(P) == 1:
            pts = P[:, :2]
        else:
            seg = np.diff(P[:, :2], axis=0)
            n = np.maximum(np.ceil(np.linalg.norm(seg, axis=1) * 2).astype(np.int64), 1)
            s = np.repeat(np.arange(len(seg)), n)
            f = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
            pts = np.vstack([P[s, :2] + f[:, None] * seg[s], P[-1:, :2]])
        # the 2x2 pixels whose centres are nearest the sample: lines 2 px wide
        base = np.floor(pts - 0.5).astype(np.int64)
        for dx in (0, 1):
            for dy in (0, 1):
                x = base[:, 0] + dx
                y = base[:, 1] + dy
                ok = (x >= 0) & (x < width) & (y >= 0) & (y < height)
                image[y[ok], x[ok]] = rgb


def render(
    meshes: Sequence,
    *,
    view: str = "front",
    size: tuple[int, int] = (512, 768),
    lines: Sequence = (),
    bounds: ArrayLike | None = None,
    background: tuple[float, float, float] = (1.0, 1.0, 1.0),
) -> NDArray[np.uint8]:
    """Render triangle meshes (and polylines on top) in an orthographic view.

    Flat Lambert shading, two-sided, with a fixed light from the upper left in front of
    the camera; a z-buffer resolves visibility (the nearer triangle wins).

    Parameters
    ----------
    meshes : sequence of ``(V, F, rgb)``: V (n,3) float, cm; F (m,3) int triangles;
        rgb an RGB triple in [0, 1] or an (m,3) array of per-face colours.
    view : ``"front"`` | ``"back"`` | ``"side"`` | ``"top"`` (see the module docstring).
    size : (width, height) of the image in pixels.
    lines : sequence of ``(P, rgb)``: P (k,3) polyline in cm, drawn 2 px wide over the
        meshes without depth test.
    bounds : optional ``((xmin, ymin, zmin), (xmax, ymax, zmax))`` in cm that frames the
        view, so that several images share one framing; by default all geometry is fitted
        with a 5 % margin.
    background : RGB in [0, 1].

    Returns
    -------
    (height, width, 3) uint8 image.

    Example
    -------
    >>> from usdgarment.body import capsule_body
    >>> body = capsule_body()
    >>> image = render([(body.points, body.faces, (0.8, 0.7, 0.6))], size=(64, 96))
    >>> image.shape, image.dtype.name, image[0, 0].tolist()  # (h,w,3); white background
    ((96, 64, 3), 'uint8', [255, 255, 255])
    """
    if view not in VIEWS:
        raise ValueError(f"view must be one of {sorted(VIEWS)}, got {view!r}")
    try:
        width, height = (int(s) for s in size)
    except (TypeError, ValueError):
        raise ValueError(f"size must be (width, height), got {size!r}") from None
    if width < 1 or height < 1:
        raise ValueError(f"size must be positive, got {size!r}")
    bg = _as_colour(background, 1, "background")[0]
    mesh_list = _check_meshes(meshes)
    line_list = _check_lines(lines)
    R = VIEWS[view]

    if bounds is not None:
        b = np.asarray(bounds, dtype=np.float64)
        if b.shape != (2, 3) or not np.all(np.isfinite(b)) or np.any(b[1] < b[0]):
            raise ValueError("bounds must be ((xmin,ymin,zmin),(xmax,ymax,zmax))")
        corners = np.array(
            [[b[i, 0], b[j, 1], b[k, 2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)]
        )
        frame_pts = corners @ R.T
    else:
        parts = [V for V, _, _ in mesh_list if len(V)] + [P for P, _ in line_list if len(P)]
        frame_pts = np.vstack(parts) @ R.T if parts else np.zeros((1, 3))
    scale, centre = _frame(frame_pts, width, height)

    image = np.empty((height, width, 3), dtype=np.float64)
    image[:] = bg
    if mesh_list:
        offsets = np.cumsum([0] + [len(V) for V, _, _ in mesh_list])
        V = np.vstack([V for V, _, _ in mesh_list])
        F = np.vstack([F + o for (_, F, _), o in zip(mesh_list, offsets[:-1], strict=True)])
        col = np.vstack([c for _, _, c in mesh_list])
        Q = V @ R.T
        S = _to_pixels(Q, scale, centre, width, height)
        face = _rasterise(S, F, width, height)
        if len(F):
            n = np.cross(Q[F[:, 1]] - Q[F[:, 0]], Q[F[:, 2]] - Q[F[:, 0]])
            norm = np.linalg.norm(n, axis=1, keepdims=True)
            n = np.divide(n, norm, out=np.zeros_like(n), where=norm > 0)
            lambert = _AMBIENT + (1.0 - _AMBIENT) * np.abs(n @ _LIGHT)
            shade = col * lambert[:, None]
            hit = face >= 0
            image.reshape(-1, 3)[hit] = shade[face[hit]]
    if line_list:
        lines_px = [
            (_to_pixels(P @ R.T, scale, centre, width, height), rgb) for P, rgb in line_list
        ]
        _draw_lines(image, lines_px, width, height)
    return np.round(np.clip(image, 0.0, 1.0) * 255.0).astype(np.uint8)


def save_png(path: str | Path, image: ArrayLike) -> None:
    """Write an (h,w,3) or (h,w,4) uint8 image as PNG with OpenImageIO.

    Example
    -------
    >>> import os, tempfile
    >>> image = np.zeros((4, 6, 3), np.uint8)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     save_png(os.path.join(d, "black.png"), image)
    ...     head = open(os.path.join(d, "black.png"), "rb").read(8)
    >>> head[1:4]  # the PNG signature
    b'PNG'
    """
    import OpenImageIO as oiio

    img = np.ascontiguousarray(np.asarray(image))
    if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] not in (3, 4):
        raise ValueError(f"image must be an (h,w,3|4) uint8 array, got {img.dtype} {img.shape}")
    path = str(path)
    out = oiio.ImageOutput.create(path)
    if out is None:
        raise OSError(f"cannot create an image writer for {path}: {oiio.geterror()}")
    spec = oiio.ImageSpec(img.shape[1], img.shape[0], img.shape[2], "uint8")
    if not out.open(path, spec) or not out.write_image(img):
        msg = out.geterror()
        out.close()
        raise OSError(f"cannot write {path}: {msg}")
    out.close()
    _log.debug("wrote %s (%dx%d)", path, img.shape[1], img.shape[0])
