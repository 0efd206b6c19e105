"""The mannequin's distance field computed once and kept on disk (content-addressed).

Every garment made on one mannequin needs the same field. The cache key is a SHA-256 of the
body's points and triangles, the voxel size and the source of the modules that build the
field (a change to the algorithm makes new entries); an entry holds the grid exactly
(float64), so a cached run writes byte-identical outputs. Entries are written to a
temporary file and renamed, so parallel farm jobs sharing a cache folder never read half
an entry; a cache that cannot be read or written only costs the time (a warning in the log).
"""

from __future__ import annotations

import hashlib
import logging
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from usdgarment._files import replacing
from usdgarment.body import distance_field, field_build, triangle_search
from usdgarment.body.distance_field import DistanceField
from usdgarment.geometry import triangles

log = logging.getLogger(__name__)


def cached_distance_field(
    V: ArrayLike, F: ArrayLike, voxel: float = 1.0, *, cache_dir: Path | None
) -> DistanceField:
    """``DistanceField.from_mesh(V, F, voxel)``, read from ``cache_dir`` when it holds it.

    Parameters
    ----------
    V : (n,3) body points, cm; F : (m,3) triangles.
    voxel : grid spacing, cm.
    cache_dir : folder of the cache entries (made when missing); None computes the field.
    """
    if cache_dir is None:
        return DistanceField.from_mesh(V, F, voxel=voxel)
    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    key = hashlib.sha256()
    for module in (distance_field, field_build, triangle_search, triangles):
        key.update(Path(module.__file__).read_bytes())
    key.update(repr((V.shape, F.shape, float(voxel))).encode())
    key.update(V.tobytes())
    key.update(F.tobytes())
    path = Path(cache_dir) / f"distance-field-{key.hexdigest()[:40]}.npz"
    if path.is_file():
        try:
            with np.load(path) as z:
                field = DistanceField(
                    z["grid"], z["origin"], float(z["voxel"]), vertices=V, faces=F
                )
            log.info("distance field from the cache %s", path)
            return field
        except (OSError, ValueError, KeyError) as error:
            log.warning("distance field cache %s unreadable (%s); recomputing", path, error)
    field = DistanceField.from_mesh(V, F, voxel=voxel)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with replacing(path, ".distance-field-", ".tmp") as tmp, open(tmp, "wb") as f:
            np.savez(f, grid=field.grid, origin=field.origin, voxel=field.voxel)
    except OSError as error:
        log.warning("distance field cache %s not written: %s", path, error)
    return field
