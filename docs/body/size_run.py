"""The skirt and the shirt graded onto the size run: docs/body/size_run.png and the figures
of docs/body/README.md (size_run.json).

Run from the repository root: ``.venv/bin/python docs/body/size_run.py`` (10 runs of
``usdgarment.pipeline.run``, the developable garment without folds; a few minutes).
"""

import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))

from usdgarment import resource_dir  # noqa: E402
from usdgarment.pipeline import run  # noqa: E402
from usdgarment.preview import render, save_png  # noqa: E402

RUNS = (
    ("skirt", ("base", "women_s", "women_m", "women_l", "women_xl"), (0.25, 0.45, 0.8)),
    ("shirt", ("base", "men_s", "men_m", "men_l", "men_xl"), (0.8, 0.35, 0.3)),
)
BOUNDS = ((-60, -2, -60), (60, 185, 60))


def _area(UV, F):
    T = UV[F]
    e1, e2 = T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]
    return 0.5 * float(np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]).sum())


def main() -> int:
    figures, rows = {}, []
    for example, sizes, colour in RUNS:
        inp = resource_dir("examples") / example / f"{example}.usda"
        row = []
        for size in sizes:
            body = None if size == "base" else resource_dir("rigs") / "sizes" / f"{size}.usdc"
            r = run(inp, body=body)
            d = r.field.sample(r.garment.V)
            area = sum(_area(p.UV, r.garment.split_panel(i).F) for i, p in enumerate(r.after))
            figures[f"{example}/{size}"] = {
                "min": round(float(d.min()), 3),
                "mean": round(float(d.mean()), 3),
                "stretch_after_max": round(max(p.stretch for p in r.after), 5),
                "stretch_before_max": round(max(p.stretch for p in r.before), 5),
                "pattern_area_cm2": round(area, 1),
            }
            print(example, size, figures[f"{example}/{size}"], flush=True)
            layers = [
                (r.body.points, r.body.faces, (0.85, 0.68, 0.58)),
                (r.garment.V, r.garment.F, colour),
            ]
            row.append(render(layers, view="front", size=(200, 300), bounds=BOUNDS))
        rows.append(np.concatenate(row, axis=1))
    save_png(HERE / "size_run.png", np.concatenate(rows, axis=0))
    (HERE / "size_run.json").write_text(json.dumps(figures, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
