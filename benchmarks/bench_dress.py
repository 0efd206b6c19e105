"""The 3D garment with folds (usdgarment.dress, paper Sec. 6): set-up, per-pose time, collisions.

On the bundled shirt example (``examples/shirt/shirt.usda``, else the skirt) on the MakeHuman
mannequin: the garment is made by the pipeline (``usdgarment.pipeline.run``, then
``output.patterns_of``), then ``Dressing`` is built as ``process`` builds it and every pose
is evaluated.

Figures: ``inputs_s`` (the stages before dressing, not ours), ``setup_s`` (Dressing:
control mesh, lift, buckling meshes, weight transfers),
``panels``, ``control_points``, ``fold_vertices``, ``fold_faces``; ``pose_ms_median`` and
``pose_ms_max`` (best of five sweeps over the poses, each call building its pose's
k-d tree and geometry of the posed body), ``bake_ms_per_frame_median`` (the same with the
frame's crate layer written, what ``usdgarment bake`` spends per frame); per pose
``<pose>_inside`` (fold vertices more than 3 mm inside the posed body) and
``<pose>_min_cm`` (smallest signed distance), from the independent check
``usdgarment.dress.penetration`` (exact distances to the posed body, winding-number sign),
``check_s`` its total time, and ``check_distance_s`` and ``check_winding_s`` the time of
its two libigl calls (AABB distances, fast winding numbers) run one after the other.

    python benchmarks/run.py --only dress
"""

import tempfile
import time
from pathlib import Path

import numpy as np


def dress_inputs(name):
    from usdgarment import resource_dir
    from usdgarment.pipeline import run
    from usdgarment.products import patterns_of

    result = run(resource_dir("examples") / name / f"{name}.usda")
    patterns, _ = patterns_of(result)
    return result, patterns


def bench_dress():
    import usdgarment  # noqa: F401
    from usdgarment import resource_dir
    from usdgarment.dress import penetration
    from usdgarment.products import dressing_of
    from usdgarment.usd.write_garment import write_folds

    name = "shirt" if (resource_dir("examples") / "shirt" / "shirt.usda").exists() else "skirt"
    t0 = time.perf_counter()
    result, pats = dress_inputs(name)
    body = result.body
    out = {"example_is_shirt": int(name == "shirt"), "inputs_s": time.perf_counter() - t0}
    t0 = time.perf_counter()
    dr = dressing_of(result, pats, None)
    out["setup_s"] = time.perf_counter() - t0
    out.update(
        panels=len(pats),
        control_points=int(dr._c_rest.shape[0]),
        fold_vertices=dr.n_vertices,
        fold_faces=len(dr.faces),
    )
    # Best of five sweeps over all poses, so every call builds its pose's posed-body
    # structures (Dressing keeps only the last pose's) as a bake of a shot does; the best
    # of five, as the machine's load (shared, 2 cores) changes by 20-30 % within seconds.
    times = np.full(dr.n_poses, np.inf)
    posed = [None] * dr.n_poses
    for _ in range(5):
        for k in range(dr.n_poses):
            t = time.perf_counter()
            posed[k] = dr.pose(k)
            times[k] = min(times[k], (time.perf_counter() - t) * 1000)
    out["pose_ms_median"] = float(np.median(times))
    out["pose_ms_max"] = float(np.max(times))
    # What `usdgarment bake` spends per frame: the pose and its crate layer.
    with tempfile.TemporaryDirectory() as tmp:
        frame = np.full(dr.n_poses, np.inf)
        for _ in range(5):
            for k in range(dr.n_poses):
                t = time.perf_counter()
                write_folds(Path(tmp) / f"f{k}.usdc", body.times[k : k + 1], dr.pose(k)[None])
                frame[k] = min(frame[k], (time.perf_counter() - t) * 1000)
    out["bake_ms_per_frame_median"] = float(np.median(frame))
    t0 = time.perf_counter()
    for k, V in enumerate(posed):
        count, dmin = penetration(V, body.posed_points[k], body.faces)
        out[f"{body.pose_names[k]}_inside"] = count
        out[f"{body.pose_names[k]}_min_cm"] = dmin
    out["check_s"] = time.perf_counter() - t0
    # Where the check's time goes: libigl's two calls, each with its own tree per pose
    # (usdgarment.body.signed_distance), one after the other.
    import igl

    F = np.ascontiguousarray(body.faces, np.int64)
    for name, call in (
        ("check_distance_s", lambda P, V: igl.point_mesh_squared_distance(P, V, F)),
        ("check_winding_s", lambda P, V: igl.fast_winding_number(V, F, P)),
    ):
        t0 = time.perf_counter()
        for k, P in enumerate(posed):
            call(np.ascontiguousarray(P, np.float64), np.ascontiguousarray(body.posed_points[k]))
        out[name] = time.perf_counter() - t0
    return out


BENCHMARKS = {"dress": bench_dress}
