"""A minimal PNG encoder (RGB or RGBA, 8 bit), deterministic byte for byte.

The template embeds its shading image in the SVG as a data URI, so it needs the PNG's
bytes in memory; zlib at a fixed level makes the same bytes on every machine.
"""

import struct
import zlib

import numpy as np
from numpy.typing import ArrayLike


def png_bytes(image: ArrayLike) -> bytes:
    """The PNG file of an (h,w,3) or (h,w,4) uint8 image (no filtering, zlib level 9)."""
    img = np.ascontiguousarray(np.asarray(image))
    if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] not in (3, 4):
        raise ValueError(f"image must be an (h,w,3|4) uint8 array, got {img.dtype} {img.shape}")
    h, w, c = img.shape
    raw = np.concatenate([np.zeros((h, 1), np.uint8), img.reshape(h, w * c)], axis=1)

    def chunk(tag: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))
        )

    header = struct.pack(">IIBBBBB", w, h, 8, 6 if c == 4 else 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw.tobytes(), 9))
        + chunk(b"IEND", b"")
    )
