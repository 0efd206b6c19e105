"""Continuity and stretch of the posed folds over a dense animation (docs/dress/README.md).

The bundled mannequin's ten poses are strung into one animation: between consecutive
poses ``--between`` frames, joint rotations slerped (translations and scales linear), as
a new SkelAnimation on a copy of ``rigs/makehuman.usda`` read back by
``usdgarment.usd.read_body``. The example garment (default the shirt) is made by the
pipeline, dressed on that body as ``process`` does, posed on every frame, and measured
with ``usdgarment.dress.shot_metrics``: the fold vertices' steps beyond the body point
under them (max and 99th percentile per frame pair), each panel's area over its pattern
area, edge lengths over pattern lengths, penetration (vertices more than 3 mm inside).

    PYTHONPATH=. .venv/bin/python docs/dress/shot_continuity.py [--example shirt]
        [--between 10 20] [--json OUT.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def dense_rig(between: int, out: Path) -> Path:
    """A copy of the bundled rig whose animation has ``between`` slerped frames from each
    pose to the next (9 * between + 1 time codes); returns its path."""
    from pxr import Gf, Usd, UsdSkel, Vt

    from usdgarment import resource_dir

    stage = Usd.Stage.Open(str(resource_dir("rigs") / "makehuman.usda"))
    anim = next(UsdSkel.Animation(p) for p in stage.Traverse() if p.IsA(UsdSkel.Animation))
    rot, tra, sca = anim.GetRotationsAttr(), anim.GetTranslationsAttr(), anim.GetScalesAttr()
    times = rot.GetTimeSamples()
    R = [list(rot.Get(t)) for t in times]
    T = [np.array(tra.Get(t), np.float64) for t in times]
    S = [np.array(sca.Get(t), np.float64) for t in times]
    for a in (rot, tra, sca):
        a.Clear()
    n = 0
    for i in range(len(times) - 1):
        for s in range(between + (i == len(times) - 2)):
            f = s / between
            rot.Set([Gf.Slerp(f, a, b) for a, b in zip(R[i], R[i + 1], strict=True)], n)
            tra.Set(((1 - f) * T[i] + f * T[i + 1]).astype(np.float32), n)
            sca.Set(((1 - f) * S[i] + f * S[i + 1]).astype(np.float16), n)
            n += 1
    anim.GetPrim().SetCustomDataByKey("poseNames", Vt.StringArray([f"f{k}" for k in range(n)]))
    stage.SetEndTimeCode(n - 1)
    stage.Export(str(out))
    return out


def inputs(example: str):
    """The pipeline's result and patterns for an example."""
    from usdgarment import resource_dir
    from usdgarment.pipeline import run
    from usdgarment.products import patterns_of

    result = run(resource_dir("examples") / example / f"{example}.usda")
    return result, patterns_of(result)[0]


def measure(example: str, between: int, *, options: dict | None = None, made=None) -> dict:
    """The figures of the module docstring for one sampling (``made``: the ``inputs`` of
    the example, if already computed)."""
    from usdgarment.dress import Dressing, penetration
    from usdgarment.dress import shot_metrics as sm
    from usdgarment.usd.read_body import read_body

    result, patterns = made or inputs(example)
    with tempfile.TemporaryDirectory() as tmp:
        body = read_body(dense_rig(between, Path(tmp) / "dense.usda"))
    t0 = time.perf_counter()
    dr = Dressing(
        result.garment,
        patterns,
        body,
        result.field,
        result.sketch.fabric,
        parts=result.parts or None,
        **(options or {}),
    )
    setup = time.perf_counter() - t0
    t0 = time.perf_counter()
    V = np.stack([dr.pose(k) for k in range(dr.n_poses)])
    per_frame = (time.perf_counter() - t0) / dr.n_poses
    tri, bary = sm.fold_anchors(dr)
    B = sm.anchor_points(body.posed_points, body.faces, tri, bary)
    steps = sm.frame_steps(V, B)
    summ = sm.step_summary(steps)
    body_step = np.linalg.norm(np.diff(B, axis=0), axis=2).max()
    areas = np.stack([sm.area_ratios(X, dr.faces, dr.pattern_uv, dr.panel_of_face) for X in V])
    edges = np.stack([sm.edge_ratios(X, dr.faces, dr.pattern_uv).max() for X in V])
    inside = [
        penetration(V[k], body.posed_points[k], body.faces)[0]
        for k in range(0, len(V), max(1, between // 2))
    ]
    out = {
        "example": example,
        "frames": int(dr.n_poses),
        "between": between,
        **summ,
        "pairs_over_5cm": int((steps.max(axis=1) > 5).sum()),
        "body_max_step_cm": float(body_step),
        "area_ratio_min": float(areas.min()),
        "area_ratio_max": float(areas.max()),
        "edge_ratio_max": float(edges.max()),
        "edge_ratio_max_frame": int(edges.argmax()),
        "inside_max_sampled": int(max(inside)),
        "setup_s": setup,
        "pose_ms_mean": per_frame * 1000,
    }
    names = [p.name for p in patterns]
    ids = np.unique(dr.panel_of_face)
    for j, i in enumerate(ids):
        out[f"area_{names[i]}"] = [
            round(float(areas[:, j].min()), 3),
            round(float(areas[:, j].max()), 3),
        ]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--example", default="shirt")
    ap.add_argument("--between", type=int, nargs="+", default=[10, 20])
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    made = inputs(a.example)
    rows = [measure(a.example, b, made=made) for b in a.between]
    text = json.dumps(rows, indent=1)
    print(text)
    if a.json:
        Path(a.json).write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
