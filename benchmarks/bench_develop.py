"""Developable approximation (usdgarment.develop, paper Sec. 4.1-4.3): time per iteration.

The panel is a deterministic bumpy cylinder patch (radius 20 cm, 40 cm high, 2 radians of
arc, bumps of 2 % of the radius), triangulated from a square grid: ~7,000 faces (the
paper's skirt: 6,818 faces, 29 s per iteration on a 3 GHz Pentium IV), then ~25,000 and
~100,000 faces for the growth. ``iter_s`` is one iteration (local fit, transform, glue)
without the one-off set-up (neighbourhoods, glue pattern), best of three; ``solve_s`` is
one sparse solve of the glue system of the same mesh (SuperLU factorisation and three
right-hand sides), so ``iter_over_solve`` shows what the rest costs, and ``iter_over_lscm_7k``
compares the iteration with one ``igl.lscm`` of the same mesh in the same run (libigl's
assembly, factorisation and solve); the iterations use the default
neighbourhood (one panel of 6,962 faces: 6 rings, see ``RINGS_PER_WIDTH``), and
``iter_s_7k_angle`` is one iteration with ``plane_test="angle"`` (the angle residual is
evaluated over every neighbourhood entry). Where
``usdgarment.flatten.abf`` and ``usdgarment.metrics`` are present, the 7k panel is also
flattened before and after three iterations and its L2 stretch reported.

    python benchmarks/run.py --only develop
"""

import time

import numpy as np
import scipy.sparse.linalg as spla

from usdgarment.develop import approximate_with_history
from usdgarment.develop.glue import Glue
from usdgarment.develop.local_fit import local_fit
from usdgarment.develop.transform import transform_triangles


def _panel(k):
    """A (k+1) x (k+1) vertex grid on a bumpy cylinder: 2 k^2 faces."""
    u, v = np.meshgrid(np.linspace(0, 1, k + 1), np.linspace(0, 1, k + 1), indexing="ij")
    u, v = u.ravel(), v.ravel()
    r = 20.0 * (1.0 + 0.02 * np.sin(5 * np.pi * u) * np.sin(4 * np.pi * v))
    phi = 2.0 * u
    V = np.column_stack([r * np.cos(phi), r * np.sin(phi), 40.0 * v])
    idx = np.arange((k + 1) ** 2).reshape(k + 1, k + 1)
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
    c, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    F = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return V, F


def _iteration_seconds(V, F, repeat, **options):
    best = np.inf
    for _ in range(repeat):
        _, hist = approximate_with_history(V, F, iterations=1, **options)
        best = min(best, hist[1]["seconds"])
    return best


def _solve_seconds(V, F, repeat=3):
    """One glue solve of this mesh: assemble nothing, factor K_ff and solve 3 columns
    (free: every vertex but the component's anchor, its first vertex, as ``Glue`` fixes)."""
    n = len(V)
    fit = local_fit(V, F)
    moved = transform_triangles(V, F, fit.axis, fit.cos_theta, fit.plane)
    glue = Glue(F, n)
    K, b = glue.matrix(moved.P)
    free = np.flatnonzero(~glue.pinned)[1:]
    Kff = K.tocsr()[free][:, free].tocsc()
    rhs = b[free]
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        lu = spla.splu(
            Kff,
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )
        lu.solve(rhs)
        best = min(best, time.perf_counter() - t0)
    return best


def _lscm_seconds(V, F, repeat=3):
    """One ``igl.lscm`` of the same mesh (libigl: assembly, factorisation and solve of a
    2n-unknown sparse system), best of ``repeat``; None without libigl."""
    try:
        import igl
    except ImportError:
        return None
    b = np.array([0, len(V) - 1], np.int64)
    bc = np.array([[0.0, 0.0], [1.0, 0.0]])
    V = np.ascontiguousarray(V, np.float64)
    F = np.ascontiguousarray(F, np.int64)
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        igl.lscm(V, F, b, bc)
        best = min(best, time.perf_counter() - t0)
    return best


def _stretch(V0, V1, F):
    try:
        from usdgarment import metrics
        from usdgarment.flatten import abf
    except ImportError:
        return {}
    out = {}
    for name, V in (("before", V0), ("after", V1)):
        UV = abf(V, F)
        out[f"l2_stretch_{name}_7k"] = float(metrics.l2_stretch(V, F, UV))
    return out


def bench_develop():
    figures = {}
    V, F = _panel(59)
    figures["faces_7k"] = len(F)
    t0 = time.perf_counter()
    V3, hist = approximate_with_history(V, F, iterations=3)
    total = time.perf_counter() - t0
    figures["setup_plus_3_iter_s_7k"] = total
    figures["iter_s_7k"] = _iteration_seconds(V, F, repeat=3)
    figures["iter_s_7k_angle"] = _iteration_seconds(V, F, repeat=2, plane_test="angle")
    figures["solve_s_7k"] = _solve_seconds(V, F)
    figures["iter_over_solve_7k"] = figures["iter_s_7k"] / figures["solve_s_7k"]
    lscm = _lscm_seconds(V, F)
    if lscm is not None:
        figures["lscm_s_7k"] = lscm
        figures["iter_over_lscm_7k"] = figures["iter_s_7k"] / lscm
    for i in (0, 1, 3):
        figures[f"angle_defect_rms_iter{i}_7k"] = hist[i]["angle_defect_rms"]
    figures["deviation_max_cm_iter3_7k"] = hist[3]["deviation_max"]
    figures["deviation_rms_cm_iter3_7k"] = hist[3]["deviation_rms"]
    figures.update(_stretch(V, V3, F))
    for k, label in ((112, "25k"), (224, "100k")):
        V, F = _panel(k)
        figures[f"faces_{label}"] = len(F)
        figures[f"iter_s_{label}"] = _iteration_seconds(V, F, repeat=2)
        figures[f"solve_s_{label}"] = _solve_seconds(V, F, repeat=2)
    per_face_7k = figures["iter_s_7k"] / figures["faces_7k"]
    figures["growth_100k_over_linear"] = (
        figures["iter_s_100k"] / figures["faces_100k"] / per_face_7k
    )
    return figures


BENCHMARKS = {"develop": bench_develop}
