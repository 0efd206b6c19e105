"""What the pipeline computes for one garment before anything is written, and its report
as text: :class:`Result` (meshes, Table 1's flattenings, the body and its field) and
:class:`PanelResult`, written out by ``usdgarment.output``."""

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from usdgarment.body import Body, DistanceField
from usdgarment.sketch import GarmentMesh, Sketch


@dataclass
class PanelResult:
    """One panel after flattening: its pattern (``UV``, cm) and Table 1's distortion
    figures (L2 stretch and shear of its seam-true ABF++ unfolding)."""

    name: str
    UV: NDArray[np.float64]
    stretch: float
    shear: float


@dataclass
class Result:
    """What ``run`` computes before anything is written."""

    input: Path
    body: Body
    sketch: Sketch
    field: DistanceField
    rough: GarmentMesh
    garment: GarmentMesh
    history: list[dict]
    before: list[PanelResult]
    after: list[PanelResult]
    grains: list[NDArray[np.float64]]
    body_parts: list[str]
    parts: tuple = ()
    timings: dict[str, float] = field(default_factory=dict)
    graded_onto: str = ""  # the ``body`` stage the sketch was graded onto ("" for none)


def format_table(report: dict) -> str:
    """The panel rows of ``report`` as the paper's Table 1, one line per panel."""
    rows = [
        f"{'panel':24s} {'faces':>6s} {'stretch before':>15s} {'shear before':>13s} "
        f"{'stretch after':>14s} {'shear after':>12s}"
    ]
    for p in report["panels"]:
        rows.append(
            f"{p['name']:24s} {p['faces']:6d} {p['stretch_before']:15.6f} "
            f"{p['shear_before']:13.3e} {p['stretch_after']:14.6f} {p['shear_after']:12.3e}"
        )
    return "\n".join(rows)


def write_report(path: Path, report: dict) -> None:
    """report.json, sorted keys, fixed float formatting by json."""
    path.write_text(json.dumps(report, indent=1, sort_keys=True) + "\n")
