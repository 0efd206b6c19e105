#!/usr/bin/env python
"""Build ``rigs/fields/``: the distance fields shipped for the bundled mannequin.

The pipeline reads a shipped field instead of building it when the body's points and
triangles, the voxel and the field's parameters match bit for bit
(``usdgarment.body.field_cache``). Shipped here: ``makehuman.usda`` at 1 cm (the voxel of
``usdgarment process``). Run after a change to the mannequin or to the field's algorithm:
``.venv/bin/python rigs/build_fields.py`` (a few seconds); ``tests/test_body_field_cache.py``
fails when an entry no longer matches a fresh build.
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from usdgarment.body import DistanceField  # noqa: E402
from usdgarment.body.field_cache import save_shipped_field  # noqa: E402
from usdgarment.usd.read_body import read_body  # noqa: E402

BODIES = {"makehuman.usda": (1.0,)}


def main() -> int:
    out = HERE / "fields"
    for old in out.glob("field-*.npz"):
        old.unlink()
    for name, voxels in BODIES.items():
        body = read_body(HERE / name)
        for voxel in voxels:
            field = DistanceField.from_mesh(body.points, body.faces, voxel=voxel)
            path = save_shipped_field(field, body.points, body.faces, out)
            size = path.stat().st_size / 1e6
            print(f"{name} at {voxel:g} cm: {path.relative_to(HERE.parent)} ({size:.1f} MB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
