"""Table 1 and the seam lengths of the bundled examples, ABF++ alone and seam-true.

Runs ``usdgarment.pipeline.run`` (sketch, develop out of the body with the sketch's
iterations, as ``usdgarment process`` does) on every example, then flattens every panel
before and after the approximation twice: with ABF++ alone (``abf``) and with the
border-length refinement (``abf(..., border_lengths=True)``). Prints per panel the L2
stretch before -> after, the reduction factor of (L2 - 1) and whether the target
holds (after <= 1.0015 and >= 3x); per garment the worst seam or dart: the two sides'
pattern lengths (cm) and their relative difference.

    .venv/bin/python docs/develop/seams_table.py [NAME ...]
"""

import sys

from usdgarment import resource_dir
from usdgarment.flatten import abf
from usdgarment.geometry import polyline_length
from usdgarment.metrics import l2_stretch
from usdgarment.patterns.pattern import make_pattern
from usdgarment.pipeline import run

NAMES = ["skirt", "shirt", "bra", "miniskirt", "pantleg", "skirt_nodarts"]


def _length(pat, verts):
    return polyline_length(pat.UV[verts])


def seam_lengths(garment, patterns):
    """(name, length side 1, length side 2) per seam (both panels) and dart (both legs)."""
    out = []
    for seam in garment.seams:
        a, b = seam.panels
        if seam.kind == "dart":
            legs = [
                sum(
                    _length(patterns[a], s.vertices)
                    for s in patterns[a].segments
                    if s.kind == "dart" and s.name == seam.name and s.leg == leg
                )
                for leg in (1, 2)
            ]
        else:
            legs = [
                _length(patterns[p], s.vertices)
                for p in ((a, b) if a != b else (a,))
                for s in patterns[p].segments
                if s.kind == "seam" and s.name == seam.name
            ]
        if len(legs) >= 2:
            out.append((seam.name, legs[0], legs[1]))
    return out


def main(names):
    for name in names:
        r = run(resource_dir("examples") / name / f"{name}.usda")
        for border in (False, True):
            label = "seam-true" if border else "ABF++"
            stretch = {}
            for g in (r.rough, r.garment):
                pats = []
                for p, pname in enumerate(g.panel_names):
                    pm = g.split_panel(p)
                    UV = abf(pm.V, pm.F, direction=r.grains[p], border_lengths=border)
                    stretch.setdefault(pname, []).append(l2_stretch(pm.V, pm.F, UV))
                    pats.append(make_pattern(g, p, UV, grain=r.grains[p]))
            for pname, (b, a) in stretch.items():
                x = (b - 1) / max(a - 1, 1e-12)
                ok = "yes" if a <= 1.0015 and x >= 3 else "NO"
                print(f"{name:14s} {label:9s} {pname:20s} {b:.5f} -> {a:.5f} {x:6.1f}x {ok}")
            rows = seam_lengths(r.garment, pats)
            s, l1, l2 = max(rows, key=lambda t: abs(t[1] - t[2]) / max(t[1], t[2]))
            print(
                f"{'':14s} {label:9s} worst seam {s}: {l1:.2f} vs {l2:.2f} cm"
                f" ({100 * abs(l1 - l2) / max(l1, l2):.2f} %)",
                flush=True,
            )


if __name__ == "__main__":
    main(sys.argv[1:] or NAMES)
