"""The mannequin's distance field computed once and kept on disk (content-addressed).

Every garment made on one mannequin needs the same field. Two stores are looked up, in
this order, before the field is built:

1. *Shipped fields* (``rigs/fields/``, made by ``rigs/build_fields.py``) for the bundled
   mannequins. The key is a SHA-256 of the body's points and triangles, the voxel size and
   the default parameters of :meth:`DistanceField.from_mesh` (margin, band, seal), so a
   body that differs by one bit, or another voxel, builds its own field. An entry holds the
   grid quantised to ``1/QUANTUM`` cm (every nonzero sample keeps its sign) as int16
   differences along the last axis, compressed. The samples are within ``1/QUANTUM`` cm of
   the field built here (within ``1/(2 QUANTUM)`` away from zero) and, being integers
   times a power of two, the same numbers on every CPU, so every output made on the
   mannequin is too.
2. *The cache folder* (``$USDGARMENT_CACHE``; see :func:`usdgarment.pipeline.cache_dir`).
   The key is a SHA-256 of the body's points and triangles, the voxel size and the source
   of the modules that build the field (a change to the algorithm makes new entries); an
   entry holds the grid exactly (float64), so a cached run writes byte-identical outputs.
   Entries are written to a temporary file and renamed, so parallel farm jobs sharing a
   cache folder never read half an entry; a cache that cannot be read or written only
   costs the time (a warning in the log).
"""

from __future__ import annotations

import hashlib
import inspect
import logging
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usdgarment._files import replacing
from usdgarment._resources import resource_dir
from usdgarment.body import distance_field, field_build, triangle_search
from usdgarment.body.distance_field import DistanceField
from usdgarment.geometry import triangles

__all__ = [
    "QUANTUM",
    "cached_distance_field",
    "load_shipped_field",
    "save_shipped_field",
    "shipped_field_key",
    "shipped_fields_dir",
]

log = logging.getLogger(__name__)

#: Shipped grids are stored in steps of ``1 / QUANTUM`` cm (a power of two: exact in binary).
QUANTUM = 256

# The defaults of DistanceField.from_mesh that shape the field, part of a shipped key.
_BUILD_DEFAULTS = sorted(
    (name, p.default)
    for name, p in inspect.signature(DistanceField.from_mesh).parameters.items()
    if name in ("margin", "band", "seal")
)


def cached_distance_field(
    V: ArrayLike,
    F: ArrayLike,
    voxel: float = 1.0,
    *,
    cache_dir: Path | None,
    shipped: bool = True,
) -> DistanceField:
    """``DistanceField.from_mesh(V, F, voxel)``, read from a shipped field or ``cache_dir``.

    Parameters
    ----------
    V : (n,3) body points, cm; F : (m,3) triangles.
    voxel : grid spacing, cm.
    cache_dir : folder of the cache entries (made when missing); None: no cache folder.
    shipped : look up the fields shipped for the bundled mannequins first (``rigs/fields``).

    Returns
    -------
    DistanceField
        With ``vertices=V`` and ``faces=F`` (exact queries and extrapolation).

    Examples
    --------
    >>> import usdgarment.body as ub
    >>> capsule = ub.capsule_body()
    >>> field = ub.cached_distance_field(capsule.points, capsule.faces, 2.0, cache_dir=None)
    >>> field.voxel
    2.0
    """
    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    if shipped:
        field = load_shipped_field(V, F, voxel)
        if field is not None:
            return field
    if cache_dir is None:
        return DistanceField.from_mesh(V, F, voxel=voxel)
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


def shipped_fields_dir() -> Path:
    """The folder of the shipped fields, ``rigs/fields`` (in a checkout or a wheel).

    Examples
    --------
    >>> shipped_fields_dir().name, any(shipped_fields_dir().glob("field-*.npz"))
    ('fields', True)
    """
    return resource_dir("rigs") / "fields"


def shipped_field_key(V: ArrayLike, F: ArrayLike, voxel: float) -> str:
    """Hex SHA-256 naming the shipped field of the body ``(V, F)`` at ``voxel`` cm.

    It covers the points (float64) and triangles (int64) bit for bit, the voxel and the
    default ``margin``, ``band`` and ``seal`` of :meth:`DistanceField.from_mesh`.

    Examples
    --------
    >>> import numpy as np
    >>> V = np.eye(3); F = np.array([[0, 1, 2]])
    >>> shipped_field_key(V, F, 1.0) == shipped_field_key(V, F, 2.0)
    False
    """
    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    key = hashlib.sha256(b"usdgarment shipped distance field\n")
    key.update(repr((V.shape, F.shape, float(voxel), _BUILD_DEFAULTS)).encode())
    key.update(V.tobytes())
    key.update(F.tobytes())
    return key.hexdigest()


def _shipped_path(key: str, folder: Path | None) -> Path:
    return (shipped_fields_dir() if folder is None else Path(folder)) / f"field-{key[:40]}.npz"


def load_shipped_field(
    V: ArrayLike, F: ArrayLike, voxel: float = 1.0, *, folder: Path | None = None
) -> DistanceField | None:
    """The shipped field of the body ``(V, F)`` at ``voxel`` cm, or None when none is shipped.

    ``folder``: where to look (default :func:`shipped_fields_dir`). An unreadable entry is
    logged and gives None (the caller builds the field).

    Examples
    --------
    >>> import usdgarment.body as ub
    >>> capsule = ub.capsule_body()
    >>> load_shipped_field(capsule.points, capsule.faces, 2.0) is None  # not a bundled body
    True
    """
    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    key = shipped_field_key(V, F, voxel)
    try:
        path = _shipped_path(key, folder)
    except FileNotFoundError:
        return None
    if not path.is_file():
        return None
    try:
        with np.load(path) as z:
            if str(z["key"]) != key or int(z["quantum"]) != QUANTUM:
                raise ValueError("key or quantum mismatch")
            grid = _dequantise(z["steps"])
            field = DistanceField(grid, z["origin"], float(z["voxel"]), vertices=V, faces=F)
    except (OSError, ValueError, KeyError) as error:
        log.warning("shipped distance field %s unreadable (%s); building it", path, error)
        return None
    log.info("distance field shipped in %s", path)
    return field


def save_shipped_field(field: DistanceField, V: ArrayLike, F: ArrayLike, folder: Path) -> Path:
    """Write ``field`` (built from ``(V, F)`` with the default parameters) as a shipped
    entry under ``folder``; returns its path. Used by ``rigs/build_fields.py``.

    Examples
    --------
    >>> import tempfile
    >>> import usdgarment.body as ub
    >>> capsule = ub.capsule_body()
    >>> field = ub.DistanceField.from_mesh(capsule.points, capsule.faces, voxel=4.0)
    >>> folder = Path(tempfile.mkdtemp())
    >>> path = save_shipped_field(field, capsule.points, capsule.faces, folder)
    >>> again = load_shipped_field(capsule.points, capsule.faces, 4.0, folder=folder)
    >>> bool(np.abs(again.grid - field.grid).max() <= 1.0 / QUANTUM)
    True
    """
    key = shipped_field_key(V, F, field.voxel)
    path = _shipped_path(key, folder)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as f:
        np.savez_compressed(
            f,
            key=np.array(key),
            quantum=np.array(QUANTUM),
            origin=field.origin,
            voxel=np.array(field.voxel),
            steps=_quantise(field.grid),
        )
    return path


def _quantise(grid: NDArray[np.float64]) -> NDArray[np.int16]:
    """Grid in steps of 1/QUANTUM cm (nonzero samples keep their sign), as int16
    differences along the last axis (small numbers: the distance is 1-Lipschitz)."""
    q = np.round(grid * QUANTUM)
    q = np.where((q == 0) & (grid != 0), np.sign(grid), q).astype(np.int64)
    steps = np.diff(q, axis=2, prepend=0)
    if np.abs(steps).max() > np.iinfo(np.int16).max:
        raise ValueError("grid steps too large for int16 quantisation")
    return steps.astype(np.int16)


def _dequantise(steps: NDArray[np.int16]) -> NDArray[np.float64]:
    if steps.ndim != 3:
        raise ValueError("steps must be a 3D array")
    return np.cumsum(steps, axis=2, dtype=np.int64).astype(np.float64) / QUANTUM
