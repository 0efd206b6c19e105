"""Sketch stage (Sec. 3): seconds per Table 1 example on the MakeHuman mannequin.

The distance field is built once (reported as ``field_s``, not counted in the per-example
times); each example's ``sketch_garment`` is timed as the best of three runs. Goal: under
1 s per example.

    python benchmarks/run.py --only sketch
"""

import time

EXAMPLES = ("skirt", "shirt", "bra", "miniskirt", "pantleg", "skirt_nodarts")


def _sketch() -> dict:
    from usdgarment import resource_dir
    from usdgarment.body import DistanceField
    from usdgarment.sketch import sketch_garment
    from usdgarment.usd.read_sketch import read_sketches
    from usdgarment.usd.scene import read_scene

    root = resource_dir("examples")
    body = read_scene(root / "skirt" / "skirt.usda").body
    t0 = time.perf_counter()
    field = DistanceField.from_mesh(body.points, body.faces, voxel=1.0)
    out = {"field_s": time.perf_counter() - t0}
    for name in EXAMPLES:
        (sketch,) = read_sketches(root / name / f"{name}.usda")
        best = float("inf")
        for _ in range(3):
            t0 = time.perf_counter()
            g = sketch_garment(sketch, field, body.points)
            best = min(best, time.perf_counter() - t0)
        out[f"{name}_s"] = best
        out[f"{name}_faces"] = int(len(g.F))
        out[f"{name}_panels"] = len(g.panel_names)
    return out


BENCHMARKS = {"sketch": _sketch}
