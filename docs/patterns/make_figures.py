"""Sheet counts of every bundled example and the shirt's plotter-roll page (docs/patterns).

Runs the pipeline (sketch, develop, ABF++, patterns) on each example, makes its pieces the
way ``usdgarment process`` does and prints one Markdown row per example: pieces and A4 /
Letter sheets with mirror pairs (the default), the same with ``--pieces fold`` and the
length of the 150 cm plotter roll (fold). Writes ``shirt_roll.png`` (the roll page,
``pdftoppm`` at 12 dpi). About two minutes.

    .venv/bin/python docs/patterns/make_figures.py
"""

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from usdgarment import resource_dir
from usdgarment.patterns import make_pieces, write_pdf
from usdgarment.patterns.pdf import MARGIN, nested_layout
from usdgarment.pipeline import run
from usdgarment.products import patterns_of
from usdgarment.progress import Progress

HERE = Path(__file__).resolve().parent
EXAMPLES = (
    "shirt",
    "longsleeve",
    "skirt",
    "skirt_nodarts",
    "miniskirt",
    "bra",
    "pantleg",
    "trouserleg",
)


def main() -> int:
    print(
        "| example | pieces | A4 | Letter | A4, `--pieces fold` | Letter, fold |"
        " roll 150 cm, fold (cm) |"
    )
    print("|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        pdf = Path(tmp) / "x.pdf"
        for name in EXAMPLES:
            stage = resource_dir("examples") / name / f"{name}.usda"
            res = run(stage, progress=Progress(quiet=True))
            patterns, _ = patterns_of(res)
            row = [name]
            for mode in ("pairs", "fold"):
                pieces = make_pieces(patterns, pieces=mode, garment=res.sketch.name)
                if mode == "pairs":
                    row.append(str(len(pieces)))
                row += [str(write_pdf(pieces, pdf)), str(write_pdf(pieces, pdf, paper="letter"))]
            _, marker = nested_layout(pieces, 1500.0 - 2 * MARGIN)
            row.append(f"{(marker.length + 2 * MARGIN) / 10:.1f}")
            if name == "shirt" and shutil.which("pdftoppm"):
                roll = Path(tmp) / "roll.pdf"
                write_pdf(pieces, roll, roll_cm=150)
                png = str(HERE / "shirt_roll")
                subprocess.run(
                    ["pdftoppm", "-r", "12", "-png", "-singlefile", str(roll), png], check=True
                )
            print("| " + " | ".join(row) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
