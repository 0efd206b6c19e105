"""Flattening stage: ABF++ (usdgarment.flatten.abf) beside libigl's LSCM on one panel.

``bench_flatten``: a deterministic, non-developable ~7,200-face patch: a 60 x 60 grid laid
on a sphere cap of radius 30 cm with small bumps, so ABF++ has real work to do. Times are
the best of three runs. ``python benchmarks/run.py --only flatten``

``bench_flatten_set``: ABF++ time over igl.lscm time on the same mesh in the same run, for
sphere caps (a shallow and a deep one), noisy cylinder patches and skirt-like panels with
a dart, of 7k to 30k faces, each also with its vertices shuffled (the labelling a mesh
from another tool may have), with both methods' angle errors. Best of three runs each,
the two methods alternated; ``max_abf_over_lscm`` and ``median_abf_over_lscm`` sum it
up. ``python benchmarks/run.py --only flatten_set``
"""

import time

import numpy as np

from usdgarment import metrics
from usdgarment.flatten import abf


def _panel(n=60, radius=30.0, half_width=18.0):
    x, y = np.meshgrid(np.linspace(-1, 1, n + 1), np.linspace(-1, 1, n + 1), indexing="ij")
    x, y = half_width * x.ravel(), half_width * y.ravel()
    bump = 0.6 * np.sin(x / 3.0) * np.cos(y / 4.0)
    z = np.sqrt(radius**2 - x**2 - y**2) + bump
    V = np.column_stack([x, y, z])
    return V, _grid_faces(n, n)


def _grid_faces(nu, nv):
    idx = np.arange((nu + 1) * (nv + 1)).reshape(nu + 1, nv + 1)
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
    c, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    return np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])


def sphere_cap(nr, nt, cap, radius=30.0):
    """Polar-grid cap of a sphere (centre vertex, ``nr`` rings of ``nt``), ``cap`` radians
    from the pole to the rim: 2 nr nt - nt faces."""
    r = np.concatenate([[0.0], np.repeat(np.arange(1, nr + 1) / nr, nt)])
    t = np.concatenate([[0.0], np.tile(2 * np.pi * np.arange(nt) / nt, nr)])
    j = np.arange(nt)
    F = [np.column_stack([np.zeros(nt, np.int64), 1 + j, 1 + (j + 1) % nt])]
    for i in range(1, nr):
        a, b = 1 + (i - 1) * nt + j, 1 + (i - 1) * nt + (j + 1) % nt
        c, d = 1 + i * nt + j, 1 + i * nt + (j + 1) % nt
        F += [np.column_stack([a, c, d]), np.column_stack([a, d, b])]
    th = r * cap
    V = radius * np.column_stack([np.sin(th) * np.cos(t), np.sin(th) * np.sin(t), np.cos(th)])
    return V, np.concatenate(F).astype(np.int64)


def noisy_cylinder(n, radius=12.0, height=40.0, span_deg=300.0, noise=0.15, seed=1):
    """An (n x n)-quad patch of a cylinder (``span_deg`` of its turn), every vertex moved
    radially by up to ``noise`` cm (seeded): 2 n^2 faces, developable but for the noise."""
    p, z = np.meshgrid(
        np.linspace(0, np.radians(span_deg), n + 1), np.linspace(0, height, n + 1), indexing="ij"
    )
    rr = radius + noise * np.random.default_rng(seed).uniform(-1, 1, p.shape)
    V = np.column_stack([(rr * np.cos(p)).ravel(), (rr * np.sin(p)).ravel(), z.ravel()])
    return V, _grid_faces(n, n)


def skirt_panel(n, dart=0.3):
    """A skirt-like panel: (n x n) quads on a cone frustum (waist 12 cm, hem 40 cm from the
    apex line, 150 degrees of the turn) with hip bumps (not developable), cut open by a
    dart slit down the middle column from the waist over ``dart`` of the length."""
    s, t = np.meshgrid(np.linspace(0, 1, n + 1), np.linspace(-1, 1, n + 1), indexing="ij")
    half = np.radians(15.0)
    rad = 12.0 + 50.0 * s
    ang = np.radians(75.0) * t
    bump = 1.5 * np.exp(-(((s - 0.35) / 0.15) ** 2)) * np.cos(1.5 * np.pi * t)
    r = (rad + bump) * np.sin(half)
    V = np.column_stack([(r * np.cos(ang)).ravel(), (r * np.sin(ang)).ravel(), (-rad).ravel()])
    F = _grid_faces(n, n)
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    col = n // 2
    rows = np.arange(int(dart * n))  # the slit: column ``col`` from row 0 (waist) down
    lips = idx[rows, col]
    copy = len(V) + np.arange(len(lips))
    V = np.concatenate([V, V[lips]])
    # Faces right of the slit (their other vertices in column col + 1) take the copies.
    right = np.isin(F, idx[: len(rows) + 1, col + 1]).any(1)
    remap = np.arange(len(V))
    remap[lips] = copy
    F = np.where(right[:, None], remap[F], F)
    return V, F


def _shuffled(V, F, seed=0):
    p = np.random.default_rng(seed).permutation(len(V))
    inv = np.empty_like(p)
    inv[p] = np.arange(len(p))
    return V[p], inv[F]


def _best_of(fn, repeat=3):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _figures(prefix, V, F, UV):
    d = metrics.distortion(V, F, UV)
    return {
        f"{prefix}_angle_error_deg": d["angle_error_deg"],
        f"{prefix}_l2_stretch": d["l2_stretch"],
        f"{prefix}_linf_stretch": d["linf_stretch"],
        f"{prefix}_l2_shear": d["l2_shear"],
        f"{prefix}_flipped": d["flipped"],
    }


def _lscm(igl, V, F):
    p = int(np.argmax(np.linalg.norm(V - V.mean(0), axis=1)))
    q = int(np.argmax(np.linalg.norm(V - V[p], axis=1)))
    return igl.lscm(V, F, np.array([p, q]), np.array([[0.0, 0.0], [1.0, 0.0]]))[0]


def bench_flatten():
    V, F = _panel()
    t_abf, (UV, info) = _best_of(lambda: abf(V, F, return_info=True))
    out = {
        "faces": len(F),
        "vertices": len(V),
        "abf_s": t_abf,
        "abf_iterations": info.iterations,
        "abf_residual": info.residual,
        "abf_converged": int(info.converged),
        **_figures("abf", V, F, UV),
    }
    try:
        import igl
    except ImportError:  # libigl is a benchmark-only dependency
        return out
    t_lscm, uv = _best_of(lambda: _lscm(igl, V, F))
    out["igl_lscm_s"] = t_lscm
    out.update(_figures("igl_lscm", V, F, uv))
    return out


MESHES = {
    "cap_7k": lambda: sphere_cap(50, 72, np.pi / 3),
    "deep_cap_14k": lambda: sphere_cap(70, 100, 2 * np.pi / 3),
    "cap_30k": lambda: sphere_cap(100, 150, np.pi / 3),
    "cylinder_7k": lambda: noisy_cylinder(60),
    "cylinder_30k": lambda: noisy_cylinder(122),
    "skirt_panel_7k": lambda: skirt_panel(60),
    "skirt_panel_30k": lambda: skirt_panel(122),
}


def bench_flatten_set(names=None):
    import igl  # libigl: the peer of this benchmark

    out = {}
    for name, make in MESHES.items():
        if names is not None and name not in names:
            continue
        V0, F0 = make()
        for label, (V, F) in ((name, (V0, F0)), (f"{name}_shuffled", _shuffled(V0, F0))):
            # Alternated, so that a change of the machine's load hits both alike.
            t_abf = t_lscm = np.inf
            for _ in range(3):
                t, (UV, info) = _best_of(lambda V=V, F=F: abf(V, F, return_info=True), 1)
                t_abf = min(t_abf, t)
                t, uv = _best_of(lambda V=V, F=F: _lscm(igl, V, F), 1)
                t_lscm = min(t_lscm, t)
            figures = {
                "faces": len(F),
                "abf_s": round(t_abf, 4),
                "igl_lscm_s": round(t_lscm, 4),
                "abf_over_lscm": round(t_abf / t_lscm, 2),
                "abf_iterations": info.iterations,
                "abf_method": info.method,
                "abf_angle_error_deg": round(metrics.angle_error(V, F, UV) * 180 / np.pi, 5),
                "lscm_angle_error_deg": round(metrics.angle_error(V, F, uv) * 180 / np.pi, 5),
                "abf_flipped": int(metrics.flipped(F, UV)),
            }
            out.update({f"{label}.{k}": v for k, v in figures.items()})
    ratios = [v for k, v in out.items() if k.endswith(".abf_over_lscm")]
    if ratios:
        out["max_abf_over_lscm"] = max(ratios)
        out["median_abf_over_lscm"] = float(np.median(ratios))
    return out


BENCHMARKS = {"flatten": bench_flatten, "flatten_set": bench_flatten_set}
