"""Table 1 of the bundled examples: L2 stretch before/after the developable approximation.

Runs ``usdgarment.pipeline.run`` (read, sketch, flatten, approximate with the default
neighbourhood, flatten) on every ``examples/<name>/<name>.usda`` with ITERATIONS
iterations and prints per panel: L2 stretch before and after (ABF++, Sec. 4.4), the
reduction factor of (L2 - 1), whether it meets the target (<= 1.0015 and >= 3x),
the deviation from the sketch (max / RMS, cm), the smallest signed distance of the
garment to the body (cm; the sketch keeps >= 0.5) and the time of the approximation.
With ``--body`` the approximation is re-run on the sketch with ``body=`` the distance
field and ``clearance=`` the sketch's offset (the pipeline does not pass them).

    .venv/bin/python docs/develop/examples_table.py [ITERATIONS] [--body] [NAME ...]
"""

import sys
import time

from usdgarment import resource_dir
from usdgarment.develop import approximate_with_history
from usdgarment.pipeline import flatten_panels, run

NAMES = ["skirt", "shirt", "bra", "miniskirt", "pantleg", "skirt_nodarts"]


def _with_body(r, iterations):
    """Re-run the approximation of a pipeline result with the body kept out."""
    g = r.rough
    V2, history = approximate_with_history(
        g.V,
        g.F,
        g.panel,
        iterations=iterations,
        pinned=g.pinned,
        cut_edges=g.cut_edges(),
        body=r.field,
        clearance=r.sketch.offset,
    )
    r.garment = g.with_points(V2)
    r.history = history
    r.after = flatten_panels(r.garment, r.grains, true_size=True)
    return r


def main(iterations: int, names: list[str], keep_out: bool = False) -> None:
    print(
        f"{'example':14s} {'panel':20s} {'before':>9s} {'after':>9s} {'x':>6s} {'ok':>3s}"
        f" {'dev max':>7s} {'dev rms':>7s} {'body':>6s} {'dev s':>6s}"
    )
    for name in names:
        t0 = time.perf_counter()
        path = resource_dir("examples") / name / f"{name}.usda"
        r = run(path, iterations=0) if keep_out else run(path, iterations=iterations)
        if keep_out:
            r = _with_body(r, iterations)
        wall = time.perf_counter() - t0
        h = r.history[-1]
        body = float(r.field.sample(r.garment.V).min())
        secs = sum(e.get("seconds", 0.0) for e in r.history)
        for b, a in zip(r.before, r.after, strict=True):
            factor = (b.stretch - 1.0) / max(a.stretch - 1.0, 1e-12)
            ok = a.stretch <= 1.0015 and factor >= 3.0
            print(
                f"{name:14s} {b.name:20s} {b.stretch:9.6f} {a.stretch:9.6f} {factor:6.1f}"
                f" {'yes' if ok else 'NO':>3s} {h['deviation_max']:7.2f} {h['deviation_rms']:7.2f}"
                f" {body:6.2f} {secs:6.2f}"
            )
        print(f"{'':14s} ({len(r.rough.F)} faces, whole run {wall:.1f} s)", flush=True)


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--body"]
    it = int(args[0]) if args else 15
    main(it, args[1:] or NAMES, "--body" in sys.argv[1:])
