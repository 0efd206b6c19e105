"""The mannequin (usdgarment.body, paper Sec. 3 and 6.2): rig load, distance field, skinning.

On the bundled MakeHuman mannequin (``rigs/makehuman.usd*``, read with
``usdgarment.usd.read_body``) or, where it is missing, on a stand-in: an ellipsoid 170 cm
tall (20,480 triangles) with two 3 cm "eye" holes; the figure ``mesh_is_mannequin`` says
which (1 or 0).

Figures: ``rig_load_s``; the distance field at 1 cm: ``df_build_s`` (best of two) and
``df_build_cpu_s`` (its CPU time over all threads, steadier on a shared machine),
``df_nx/ny/nz``, ``df_samples``; the field shipped for the mannequin (``rigs/fields``):
``df_shipped`` (1 when there is one), ``df_shipped_load_s`` (best of three),
``df_shipped_max_diff_cm`` (from the field built here) and its errors ``shipped_err_*``
as below; the built field's error against libigl's exact signed distance
(AABB tree, winding-number sign) at 5,000 uniform points in the grid box
(``err_box_p50/p95/max_cm``) and 5,000 points within a few cm of the surface (surface
samples moved along N(0, 3 cm); ``err_near_*``), the number of sign mismatches where the
exact distance exceeds half a voxel (``*_sign_errors``); ``sample_pts_per_s`` and
``gradient_pts_per_s`` for 10^6 points in the box; ``sample_outside_box_pts_per_s`` and
``err_outside_box_*`` for points up to 30 cm beyond the grid box (extrapolated);
``push_out_s`` for 10^4 points near the body; ``holes_*``: grid samples whose sign
changes when 2.8 cm holes are cut at the eyes and the mouth (and how far from a hole
centre they lie). Skinning: ``lbs_all_poses_s`` (all T poses
at once), ``lbs_max_diff_cm`` against UsdSkel's own posed points, and
``transfer_weights_s`` for 5,000 points near the surface.

    python benchmarks/run.py --only body
"""

import time

import numpy as np

from usdgarment.body import DistanceField, linear_blend_skin, transfer_weights
from usdgarment.body.field_cache import load_shipped_field

VOXEL = 1.0


def _standin():
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=5, radius=1.0)
    V = np.asarray(m.vertices) * np.array([25.0, 85.0, 15.0]) + np.array([0.0, 85.0, 0.0])
    F = np.asarray(m.faces, dtype=np.int64)
    c = V[F].mean(axis=1)
    eyes = np.array([[6.0, 150.0, 0.0], [-6.0, 150.0, 0.0]])
    eyes[:, 2] = 15.0 * np.sqrt(1.0 - (eyes[:, 0] / 25) ** 2 - ((eyes[:, 1] - 85) / 85) ** 2)
    hole = (np.linalg.norm(c[:, None, :] - eyes[None], axis=2) < 1.5).any(axis=1)
    return V, F[~hole]


def _load():
    """(body or None, V, F, load seconds)."""
    try:
        from usdgarment import resource_dir
        from usdgarment.usd import read_body

        rigs = resource_dir("rigs")
        path = next(p for ext in ("usda", "usdc", "usd") for p in rigs.glob(f"makehuman.{ext}"))
    except (ImportError, FileNotFoundError, StopIteration):
        V, F = _standin()
        return None, V, F, float("nan")
    t0 = time.perf_counter()
    body = read_body(str(path))
    return body, body.points, body.faces, time.perf_counter() - t0


def _percentiles(prefix, e):
    p50, p95, mx = np.percentile(e, [50, 95, 100])
    return {
        f"{prefix}_p50_cm": float(p50),
        f"{prefix}_p95_cm": float(p95),
        f"{prefix}_max_cm": float(mx),
    }


def _holes(V, F, closed):
    """Cut 2.8 cm holes at the eyes and the mouth; count grid samples whose sign changes."""
    top = V[:, 1].max()

    def front(x, y):
        near = np.flatnonzero((np.abs(V[:, 0] - x) < 1.0) & (np.abs(V[:, 1] - y) < 1.0))
        return V[near[np.argmax(V[near, 2])]]

    centres = np.array([front(3.2, top - 9.5), front(-3.2, top - 9.5), front(0.0, top - 18.0)])
    c = V[F].mean(axis=1)
    hole = (np.linalg.norm(c[:, None, :] - centres[None], axis=2) < 1.4).any(axis=1)
    holed = DistanceField.from_mesh(V, F[~hole], VOXEL)
    changed = np.argwhere(np.sign(holed.grid) != np.sign(closed.grid))
    X = closed.origin + VOXEL * changed
    dist = np.linalg.norm(X[:, None, :] - centres[None], axis=2).min(axis=1)
    return {
        "holes_faces_removed": int(hole.sum()),
        "holes_sign_changes": int(changed.shape[0]),
        "holes_sign_change_max_dist_cm": float(dist.max()) if dist.size else 0.0,
    }


def bench_body():
    import igl

    body, V, F, load_s = _load()
    out = {"mesh_is_mannequin": int(body is not None), "mesh_vertices": int(V.shape[0])}
    out["mesh_faces"] = int(F.shape[0])
    out["rig_load_s"] = load_s

    times, cpu = [], []
    for _ in range(2):
        t0, c0 = time.perf_counter(), time.process_time()
        df = DistanceField.from_mesh(V, F, VOXEL)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    out["df_build_s"] = min(times)
    out["df_build_cpu_s"] = min(cpu)
    out["df_nx"], out["df_ny"], out["df_nz"] = df.shape
    out["df_samples"] = int(np.prod(df.shape))

    rng = np.random.default_rng(0)
    lo, hi = df.bounds
    box = rng.uniform(lo, hi, (5000, 3))
    area = np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)
    tri = rng.choice(F.shape[0], 5000, p=area / area.sum())
    r = rng.random((5000, 2))
    r = np.where(r.sum(axis=1, keepdims=True) > 1, 1 - r, r)
    on = (1 - r.sum(1))[:, None] * V[F[tri, 0]] + r[:, :1] * V[F[tri, 1]] + r[:, 1:] * V[F[tri, 2]]
    near = on + rng.normal(0.0, 3.0, (5000, 3))
    kind = igl.SignedDistanceType.SIGNED_DISTANCE_TYPE_WINDING_NUMBER
    shipped, times = None, []
    for _ in range(3):
        t0 = time.perf_counter()
        shipped = load_shipped_field(V, F, VOXEL)
        times.append(time.perf_counter() - t0)
    out["df_shipped"] = int(shipped is not None)
    fields = {"": df}
    if shipped is not None:
        out["df_shipped_load_s"] = min(times)
        out["df_shipped_max_diff_cm"] = float(np.abs(shipped.grid - df.grid).max())
        fields["shipped_"] = shipped
    for prefix, field in fields.items():
        for name, P in (("err_box", box), ("err_near", near)):
            exact = igl.signed_distance(P, V, F.astype(np.int64), sign_type=kind)[0]
            d = field.sample(P)
            out.update(_percentiles(prefix + name, np.abs(d - exact)))
            clear = np.abs(exact) > 0.5 * VOXEL
            wrong = int((np.sign(d[clear]) != np.sign(exact[clear])).sum())
            out[f"{prefix}{name}_sign_errors"] = wrong

    many = rng.uniform(lo, hi, (1_000_000, 3))
    t0 = time.perf_counter()
    df.sample(many)
    out["sample_pts_per_s"] = 1e6 / (time.perf_counter() - t0)
    beyond = rng.uniform(lo - 30.0, hi + 30.0, (20000, 3))
    beyond = beyond[~np.all((beyond >= lo) & (beyond <= hi), axis=1)]
    t0 = time.perf_counter()
    d = df.sample(beyond)
    out["sample_outside_box_pts_per_s"] = beyond.shape[0] / (time.perf_counter() - t0)
    exact = igl.signed_distance(beyond, V, F.astype(np.int64), sign_type=kind)[0]
    out.update(_percentiles("err_outside_box", np.abs(d - exact)))
    t0 = time.perf_counter()
    df.gradient(many)
    out["gradient_pts_per_s"] = 1e6 / (time.perf_counter() - t0)
    pts = near[:5000].repeat(2, axis=0) + rng.normal(0.0, 0.5, (10000, 3))
    t0 = time.perf_counter()
    pushed = df.push_out(pts, 0.5)
    out["push_out_s"] = time.perf_counter() - t0
    out["push_out_moved"] = int((np.abs(pushed - pts).sum(axis=1) > 0).sum())
    out["push_out_min_d_cm"] = float(df.sample(pushed).min())

    if body is not None:
        out.update(_holes(V, F, df))
        t0 = time.perf_counter()
        posed = linear_blend_skin(
            body.points, body.joint_indices, body.joint_weights, body.skinning_transforms
        )
        out["lbs_all_poses_s"] = time.perf_counter() - t0
        out["lbs_poses"] = int(posed.shape[0])
        out["lbs_max_diff_cm"] = float(np.abs(posed - body.posed_points).max())
        t0 = time.perf_counter()
        transfer_weights(near, body.points, body.faces, body.joint_indices, body.joint_weights)
        out["transfer_weights_s"] = time.perf_counter() - t0
    return out


BENCHMARKS = {"body": bench_body}
