#!/usr/bin/env python
"""Build ``rigs/sizes/``: a women's and a men's size run of made-to-measure mannequins.

Each size is ``usdgarment mannequin`` at the measurements of ``SIZES`` (cm; chest at the
armpits, natural waist, hips at the buttocks, ISO 8559-1), written as a small ``.usdc``
layer that references ``rigs/makehuman.usda`` and overrides only its points, joints and
poses. Run: ``.venv/bin/python rigs/build_sizes.py`` (about 2 s a size).
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from usdgarment.usd.write_body import make_mannequin_stage  # noqa: E402

# name: (sex, height, chest, waist, hips), 6 cm girth steps as in EN 13402-3 size runs
SIZES = {
    "women_s": ("female", 168.0, 86.0, 68.0, 94.0),
    "women_m": ("female", 168.0, 92.0, 74.0, 100.0),
    "women_l": ("female", 168.0, 98.0, 80.0, 106.0),
    "women_xl": ("female", 168.0, 104.0, 86.0, 112.0),
    "men_s": ("male", 180.0, 92.0, 80.0, 94.0),
    "men_m": ("male", 180.0, 100.0, 88.0, 100.0),
    "men_l": ("male", 180.0, 108.0, 96.0, 106.0),
    "men_xl": ("male", 180.0, 116.0, 104.0, 112.0),
}


def main() -> int:
    out = HERE / "sizes"
    out.mkdir(exist_ok=True)
    for name, (sex, height, chest, waist, hips) in SIZES.items():
        made = make_mannequin_stage(
            out / f"{name}.usdc",
            height=height,
            chest=chest,
            waist=waist,
            hips=hips,
            sex=sex,
            reference=True,
        )
        m = made.measurements
        print(f"{name}: {m.height:.2f} / {m.chest:.2f} / {m.waist:.2f} / {m.hips:.2f} cm")
    return 0


if __name__ == "__main__":
    sys.exit(main())
