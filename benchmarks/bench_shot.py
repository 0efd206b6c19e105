"""The shirt's folds through a shot (usdgarment.dress, paper Sec. 5.2, 6.2): continuity in
time, cloth that keeps its threads, collisions, time per frame.

On ``examples/shot/shot.usda`` (the shirt on the mannequin, 240 frames at 24 fps; built by
``examples/shot/build_shot.py``), sampled as shipped (``24fps``) and twice as finely
(``48fps``: the shot's joint rotations slerped, its translations lerped, half-way between
frames, in memory on the stage's session layer). The garment is made once by the pipeline
(``usdgarment.pipeline.run``) and dressed as ``process`` dresses it (``output.dressing_of``);
every frame is posed independently (``Dressing.pose``).

Figures per sampling ``<s>`` (``24fps``, ``48fps``):

- ``<s>_rel_step_max_cm`` / ``_p99_cm``: over fold vertices and consecutive frame pairs,
  ``|(V[t+1] - V[t]) - (B[t+1] - B[t])|``, the fold vertex's step less the step of the body
  point it lies over (``B``: the closest point of the rest body to the vertex in the first
  frame, a rest pose, carried by the posed body's triangle at the same barycentric
  coordinates), cm; ``<s>_rel_step_p99_worst_pair_cm``: the largest over frame pairs of the
  99th percentile over the vertices; ``<s>_rel_step_pairs_over_5cm``: frame pairs in which
  some vertex moves more than 5 cm beyond the body; ``<s>_body_step_max_cm``: the largest
  step of those body points;
- ``<s>_area_ratio_min`` / ``_max``: per panel, the fold mesh's 3D area over its area on the
  pattern (the mesh's pattern coordinates, cm), over every panel and frame, and per panel
  ``<s>_area_ratio_<panel>_min`` / ``_max``;
- ``<s>_edge_ratio_max`` / ``_p999``: fold-mesh edge length over its length on the pattern,
  over every edge and frame (p999: of each frame's largest, the 99.9th percentile over all
  edges and frames);
- ``<s>_pose_ms_median`` / ``_max``: ``Dressing.pose`` per frame (one call each, busy shared
  machine: noisy).

``rel_step_max_ratio`` and ``rel_step_p99_ratio``: 24 fps over 48 fps (2 for folds that move
continuously with the pose, 1 for jumps that finer sampling does not shrink);
``body_step_max_ratio`` the same for the body points (about 2). At 24 fps only, from the
independent check ``usdgarment.dress.penetration`` (exact distances to the posed body,
winding-number sign): ``24fps_inside_vertices_max`` (fold vertices more than 3 mm inside,
the worst frame), ``24fps_frames_with_inside``, ``24fps_min_distance_cm`` and ``check_s``.
``setup_s``: the pipeline's stages before dressing plus the Dressing set-up;
``frames_24fps`` / ``frames_48fps``, ``fold_vertices``.

Goals (the shot's acceptance): max 2 cm and p99 0.5 cm at 24 fps, area ratios within
0.95-1.05, edges at most 1.1, no vertex inside, pose median at most 20 ms.

    python benchmarks/run.py --only shot
"""

import dataclasses
import time

import numpy as np

SHOT_ANIMATION = "/Mannequin/Skeleton/Shot"


def _shot():
    from usdgarment import resource_dir

    return resource_dir("examples") / "shot" / "shot.usda"


def resample_twice(path):
    """The shot's body sampled at every half frame: a stage of the shot whose session layer
    holds a SkelAnimation with the rotations slerped (the midpoint of the shorter arc) and
    the translations lerped between the shot's samples, bound to the skeleton; read with
    ``read_body``."""
    from pxr import Sdf, Usd, UsdSkel, Vt

    from usdgarment.usd import read_body

    stage = Usd.Stage.Open(str(path))
    anim = UsdSkel.Animation(stage.GetPrimAtPath(SHOT_ANIMATION))
    times = list(anim.GetRotationsAttr().GetTimeSamples())
    R = np.stack([np.asarray(anim.GetRotationsAttr().Get(t), np.float64) for t in times])
    T = np.stack([np.asarray(anim.GetTranslationsAttr().Get(t), np.float64) for t in times])
    a, b = R[:-1], R[1:].copy()
    b[np.einsum("tjc,tjc->tj", a, b) < 0] *= -1.0
    mid = a + b  # slerp at 1/2 of unit quaternions: their normalised sum
    mid /= np.linalg.norm(mid, axis=-1, keepdims=True)
    n = len(times)
    R2 = np.empty((2 * n - 1, *R.shape[1:]))
    T2 = np.empty((2 * n - 1, *T.shape[1:]))
    R2[0::2], R2[1::2] = R, mid
    T2[0::2], T2[1::2] = T, 0.5 * (T[:-1] + T[1:])
    t2 = np.empty(2 * n - 1)
    t2[0::2], t2[1::2] = times, 0.5 * (np.asarray(times[:-1]) + np.asarray(times[1:]))

    with Usd.EditContext(stage, stage.GetSessionLayer()):
        fine = UsdSkel.Animation.Define(stage, SHOT_ANIMATION + "Twice")
        fine.CreateJointsAttr(anim.GetJointsAttr().Get())
        fine.CreateScalesAttr(anim.GetScalesAttr().Get())
        rot = fine.CreateRotationsAttr()
        tra = fine.CreateTranslationsAttr()
        for t, Rk, Tk in zip(t2, R2, T2, strict=True):
            rot.Set(Vt.QuatfArray.FromNumpy(Rk.astype(np.float32)), float(t))
            tra.Set(Vt.Vec3fArray.FromNumpy(Tk.astype(np.float32)), float(t))
        skel = UsdSkel.BindingAPI(stage.GetPrimAtPath("/Mannequin/Skeleton"))
        skel.CreateAnimationSourceRel().SetTargets([Sdf.Path(SHOT_ANIMATION + "Twice")])
    return read_body(stage)


def _body_points(field, V0, body):
    """Triangle and barycentric coordinates of the rest body point under each vertex."""
    s = field.closest_surface_point(V0)
    return body.faces[s.triangles], s.barycentric


def _run(result, patterns, label):
    from usdgarment.products import dressing_of

    body = result.body
    t0 = time.perf_counter()
    dr = dressing_of(result, patterns, None)
    setup = time.perf_counter() - t0
    F = dr.faces
    uv = dr.pattern_uv
    e = np.unique(np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), 1), axis=0)
    e_pattern = np.linalg.norm(uv[e[:, 0]] - uv[e[:, 1]], axis=1)
    e_ok = e_pattern > 1e-9
    a, b, c = uv[F[:, 0]], uv[F[:, 1]], uv[F[:, 2]]
    area_pattern_face = 0.5 * np.abs(
        (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    )
    panels = np.unique(dr.panel_of_face)
    area_pattern = np.bincount(dr.panel_of_face, area_pattern_face)[panels]

    times, steps, body_steps, area, edge_max, edge_all = [], [], [], [], [], []
    posed = []
    prev = prev_b = None
    corners = bary = None
    for k in range(dr.n_poses):
        t = time.perf_counter()
        V = dr.pose(k)
        times.append((time.perf_counter() - t) * 1000)
        if corners is None:
            corners, bary = _body_points(result.field, V, body)
        B = np.einsum("vc,vcj->vj", bary, body.posed_points[k][corners])
        if prev is not None:
            rel = (V - prev) - (B - prev_b)
            steps.append(np.sqrt(np.einsum("ij,ij->i", rel, rel)).astype(np.float32))
            body_steps.append(float(np.linalg.norm(B - prev_b, axis=1).max()))
        prev, prev_b = V, B
        P = V[F]
        cross = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
        area3 = 0.5 * np.linalg.norm(cross, axis=1)
        area.append(np.bincount(dr.panel_of_face, area3)[panels] / area_pattern)
        ratio = np.linalg.norm(V[e[:, 0]] - V[e[:, 1]], axis=1)[e_ok] / e_pattern[e_ok]
        edge_max.append(float(ratio.max()))
        edge_all.append(ratio.astype(np.float32))
        if label == "24fps":
            posed.append(V.astype(np.float32))
    steps = np.stack(steps)
    area = np.stack(area)
    names = [result.garment.panel_names[p] for p in panels]
    out = {
        f"{label}_rel_step_max_cm": float(steps.max()),
        f"{label}_rel_step_p99_cm": float(np.percentile(steps, 99)),
        f"{label}_rel_step_p99_worst_pair_cm": float(np.percentile(steps, 99, axis=1).max()),
        f"{label}_rel_step_pairs_over_5cm": int((steps.max(axis=1) > 5.0).sum()),
        f"{label}_body_step_max_cm": float(max(body_steps)),
        f"{label}_area_ratio_min": float(area.min()),
        f"{label}_area_ratio_max": float(area.max()),
        f"{label}_edge_ratio_max": float(max(edge_max)),
        f"{label}_edge_ratio_p999": float(np.percentile(np.concatenate(edge_all), 99.9)),
        f"{label}_pose_ms_median": float(np.median(times)),
        f"{label}_pose_ms_max": float(np.max(times)),
        f"frames_{label}": int(dr.n_poses),
    }
    for i, name in enumerate(names):
        out[f"{label}_area_ratio_{name}_min"] = float(area[:, i].min())
        out[f"{label}_area_ratio_{name}_max"] = float(area[:, i].max())
    return out, setup, dr, posed


def bench_shot():
    import usdgarment  # noqa: F401
    from usdgarment.dress import penetration
    from usdgarment.pipeline import run
    from usdgarment.products import patterns_of

    path = _shot()
    t0 = time.perf_counter()
    result = run(path)
    patterns, _ = patterns_of(result)
    inputs = time.perf_counter() - t0
    out, setup, dr, posed = _run(result, patterns, "24fps")
    out["setup_s"] = inputs + setup
    out["fold_vertices"] = int(dr.n_vertices)
    body = result.body
    t0 = time.perf_counter()
    inside = [penetration(V, body.posed_points[k], body.faces) for k, V in enumerate(posed)]
    out["check_s"] = time.perf_counter() - t0
    out["24fps_inside_vertices_max"] = int(max(c for c, _ in inside))
    out["24fps_frames_with_inside"] = int(sum(c > 0 for c, _ in inside))
    out["24fps_min_distance_cm"] = float(min(d for _, d in inside))
    del posed, dr

    fine = dataclasses.replace(result, body=resample_twice(path))
    out48, _, _, _ = _run(fine, patterns, "48fps")
    out.update(out48)
    for key in ("rel_step_max", "rel_step_p99"):
        out[f"{key}_ratio"] = out[f"24fps_{key}_cm"] / max(out[f"48fps_{key}_cm"], 1e-12)
    out["body_step_max_ratio"] = out["24fps_body_step_max_cm"] / out["48fps_body_step_max_cm"]
    return out


BENCHMARKS = {"shot": bench_shot}
