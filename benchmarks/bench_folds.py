"""The buckling mesh (usdgarment.folds, paper Sec. 5.3): precompute and per-pose evaluation.

A cotton tube of radius 8 cm and height 33 cm: Eq. 8 gives n = 7 patches around and 20
rows, subdiv 6, so the buckling mesh has 84 x 241 = 20,244 refined vertices (the size
asked for). Figures: ``precompute_s`` (best of 3; ``BucklingMesh`` construction, done
once per control-mesh topology), ``evaluate_ms`` (median of 30 evaluations of a
compressed and twisted pose, the per-pose cost; goal < 20 ms), ``evaluate_min_ms``,
``vertices``, ``patches``, ``cylinder_ms`` (the whole ``cylinder()`` call, layout cached).

    python benchmarks/run.py --only folds
"""

import time

import numpy as np

from usdgarment.folds import BucklingMesh, cylinder, fabric
from usdgarment.folds.cylinder import cylinder_controls

R, H = 8.0, 33.0


def bench_folds() -> dict:
    lam = fabric("cotton").lam
    mesh, rest, P = cylinder_controls(R, H, lam, 0.3, 40.0, 0.1, subdiv=6)
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        BucklingMesh(rest, periodic=True, subdiv=6)
        times.append(time.perf_counter() - t0)
    mesh.evaluate(P)  # warm up
    ev = []
    for _ in range(30):
        t0 = time.perf_counter()
        V = mesh.evaluate(P)
        ev.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    cylinder(R, H, lam, compression=0.3, twist_deg=40.0, axis_folds=0.1)
    cyl = time.perf_counter() - t0
    return {
        "precompute_s": min(times),
        "evaluate_ms": 1e3 * float(np.median(ev)),
        "evaluate_min_ms": 1e3 * min(ev),
        "vertices": int(len(V)),
        "patches": int(mesh.n_patches[0] * mesh.n_patches[1]),
        "cylinder_ms": 1e3 * cyl,
    }


BENCHMARKS = {"folds": bench_folds}
