"""README's Table 1: every bundled example made with its authored iterations, through the
public API (``usdgarment.make_garment``), printed as the Markdown rows of the table.

    .venv/bin/python docs/develop/table1.py [NAME ...]
"""

import sys

import usdgarment as ug

NAMES = ["skirt", "shirt", "bra", "miniskirt", "pantleg", "skirt_nodarts"]
PAPER = {
    "skirt": "1.003 / 1.00035",
    "shirt": "1.005 / 1.0014",
    "bra": "1.0015 / 1.0005",
    "miniskirt": "1.0012 / 1.0002",
    "pantleg": "1.008 / 1.0001",
    "skirt_nodarts": "1.01 / 1.0005",
}


def rows(name: str) -> list[str]:
    garment = ug.make_garment(ug.load(ug.example(name)))
    out = []
    for i, r in enumerate(garment.table1):
        gain = (r["stretch_before"] - 1.0) / max(r["stretch_after"] - 1.0, 1e-12)
        out.append(
            f"| {name} | {r['name']} | {r['faces']} | {r['stretch_before']:.5f} | "
            f"{r['shear_before']:.1e} | {r['stretch_after']:.5f} | {r['shear_after']:.1e} | "
            f"{gain:.1f} | {PAPER[name] if i == 0 else ''} |"
        )
    return out


if __name__ == "__main__":
    for name in sys.argv[1:] or NAMES:
        print("\n".join(rows(name)), flush=True)
