"""Render ``docs/shot/shot_strip.png``: the baked shirt on the mannequin through the shot.

Frames 1, 24, 48, ..., 240 of ``examples/shot/shot.usda`` (a row of front views over a row
of side views, one framing for all), the body from ``read_body`` of the shot and the folds
from the ``folds.usda`` that ``usdgarment process`` wrote, drawn with ``usdgarment.preview``.

    usdgarment process examples/shot/shot.usda -o OUT
    python docs/shot/shot_strip.py OUT
"""

import argparse
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
FRAMES = (1, 24, 48, 72, 96, 120, 144, 168, 192, 216, 240)
BODY = (0.78, 0.74, 0.70)
CLOTH = (0.25, 0.45, 0.75)


def strip(outdir: Path, path: Path = HERE / "shot_strip.png", size=(150, 300)) -> Path:
    """Render the strip from a ``process`` OUTDIR of the shot; returns the PNG's path."""
    from pxr import Usd

    from usdgarment.preview import render, save_png
    from usdgarment.usd import read_body

    body = read_body(ROOT / "examples" / "shot" / "shot.usda")
    stage = Usd.Stage.Open(str(Path(outdir) / "garment.usda"))
    folds = stage.GetPrimAtPath("/Garment/Folds")
    F = np.asarray(folds.GetAttribute("faceVertexIndices").Get(), np.int64).reshape(-1, 3)
    layer = Usd.Stage.Open(str(Path(outdir) / "folds.usda"))
    points = layer.GetPrimAtPath("/Garment/Folds").GetAttribute("points")
    index = {float(t): k for k, t in enumerate(body.times)}
    everything = np.concatenate([body.posed_points[index[float(f)]] for f in FRAMES])
    bounds = np.stack([everything.min(axis=0) - 2.0, everything.max(axis=0) + 2.0])
    rows = []
    for view in ("front", "side"):
        row = []
        for f in FRAMES:
            B = body.posed_points[index[float(f)]]
            V = np.asarray(points.Get(float(f)), np.float64)
            meshes = [(B, body.faces, BODY), (V, F, CLOTH)]
            row.append(render(meshes, view=view, size=size, bounds=bounds))
        rows.append(np.concatenate(row, axis=1))
    save_png(path, np.concatenate(rows, axis=0))
    return path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("outdir", type=Path, help="usdgarment process output of the shot")
    args = parser.parse_args(argv)
    print(strip(args.outdir), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
