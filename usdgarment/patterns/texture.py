"""A checker / grid texture for checking the pattern UVs (paper Sec. 4.4, Fig. 4:
"distortion free texture mapping")."""

import logging
from os import PathLike

import numpy as np

log = logging.getLogger(__name__)


def write_checker(path: str | PathLike, *, size: int = 1024, squares: int = 16) -> None:
    """Write a ``size`` x ``size`` RGB 8-bit checker texture with OpenImageIO.

    ``squares`` x ``squares`` cells alternate light and dark; a thin dark grid line runs
    along every cell border, and the cell colours drift from warm (left) to cool (right)
    and from dark (bottom) to light (top) so the orientation of the texture on a panel can
    be read. On the garment, with st from ``pack`` (``Packing.scale`` st per cm), a cell
    is ``1 / (squares * scale)`` cm wide on every panel: squares stay square where the
    pattern is isometric. Deterministic (pure function of its arguments).

    Parameters
    ----------
    path : output file; the format follows the extension (use ``.png``).
    size : image width and height in pixels, 8..16384.
    squares : cells per side, 1..size/4, dividing ``size`` is not required.

    Examples
    --------
    >>> import os, tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as out:
    ...     write_checker(os.path.join(out, "checker.png"), size=64, squares=4)
    ...     head = Path(os.path.join(out, "checker.png")).read_bytes()[:4]
    >>> head[1:]
    b'PNG'
    """
    import OpenImageIO as oiio

    if not (isinstance(size, int | np.integer) and 8 <= size <= 16384):
        raise ValueError(f"size must be an int in [8, 16384], got {size!r}")
    if not (isinstance(squares, int | np.integer) and 1 <= squares <= size // 4):
        raise ValueError(f"squares must be an int in [1, size/4], got {squares!r}")
    px = (np.arange(size) + 0.5) / size  # pixel centre in [0,1]
    cell = np.floor(px * squares).astype(np.int64)
    u = px[None, :]
    v = 1.0 - px[:, None]  # image row 0 is the top, where t = 1
    odd = (cell[None, :] + cell[::-1][:, None]) % 2 == 1
    tint = np.stack(
        [
            np.broadcast_to(1.0 - 0.5 * u, (size, size)),
            np.full((size, size), 0.85),
            np.broadcast_to(0.5 + 0.5 * u, (size, size)),
        ],
        axis=-1,
    )
    shade = np.where(odd, 0.35, 0.9)[..., None] * (0.75 + 0.25 * v)[..., None]
    rgb = tint * shade
    pos = px * squares
    line_w = max(1.0, size / 512) * squares / size  # about 1-2 px, in cell units
    near = np.abs(pos - np.round(pos)) < line_w
    rgb[near[None, :] | near[:, None]] = 0.05
    img = np.round(np.clip(rgb, 0.0, 1.0) * 255.0).astype(np.uint8)
    out = oiio.ImageOutput.create(str(path))
    if out is None:
        raise ValueError(f"path: OpenImageIO cannot write {path!r}: {oiio.geterror()}")
    spec = oiio.ImageSpec(size, size, 3, "uint8")
    if not out.open(str(path), spec):
        raise OSError(f"cannot open {path!r} for writing: {out.geterror()}")
    ok = out.write_image(img)
    out.close()
    if not ok:
        raise OSError(f"cannot write {path!r}: {out.geterror()}")
    log.info("wrote %s (%d px, %d squares)", path, size, squares)
