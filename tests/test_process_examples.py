"""All six bundled garments through ``usdgarment process`` on the MakeHuman mannequin
(Table 1): panel counts, developability gained, folds out of the body in every pose,
every written stage valid."""

import json

import numpy as np
import pytest

from usdgarment._resources import resource_dir
from usdgarment.pipeline import process
from usdgarment.usd import validate_stage

PANELS = {
    "skirt": 2,
    "shirt": 6,
    "bra": 2,
    "miniskirt": 2,
    "pantleg": 1,
    "skirt_nodarts": 2,
    "longsleeve": 6,  # not in Table 1: the shirt with sleeves to the wrist
    "trouserleg": 1,  # not in Table 1: the pant leg to the ankle
}
TABLE_1 = set(PANELS) - {"longsleeve", "trouserleg"}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(PANELS))
def test_example_end_to_end(name, tmp_path, request):
    if name == "pantleg":  # the suite's one process of the pant leg (conftest), shared
        out = request.getfixturevalue("pantleg_outdir")
        report = json.loads((out / "report.json").read_text())
    else:
        out = tmp_path / name
        report = process(resource_dir("examples") / name / f"{name}.usda", out, quiet=True)
    assert len(report["panels"]) == PANELS[name]
    for panel in report["panels"]:
        # the developable approximation always helps, and never by flipping the pattern
        assert 1.0 <= panel["stretch_after"] < panel["stretch_before"], panel
        assert panel["shear_after"] < panel["shear_before"], panel
        if name in TABLE_1:
            # the developability targets after the authored iterations: L2 stretch <= 1.0015 and
            # (L2 - 1) at least 3x smaller than on the rough sketch surface
            assert panel["stretch_after"] <= 1.0015, panel
            gain = (panel["stretch_before"] - 1.0) / (panel["stretch_after"] - 1.0)
            assert gain >= 3.0, (panel["name"], gain)
        # true size: the pattern's area within 0.5 % of the 3D panel's
        assert abs(panel["area_ratio"] - 1.0) <= 0.005, panel
    for seam in report["seams"]:
        # both sides of every seam (both legs of every dart) within 0.2 % of each other
        a, b = seam["length_cm"]
        assert abs(a - b) <= 0.002 * max(a, b), seam
    for row in report["poses"]:
        assert row["penetrating_vertices"] == 0, row
        assert row["min_distance_cm"] > -0.3, row
    times = np.array([row["time"] for row in report["poses"]])
    assert np.all(np.diff(times) > 0)
    for layer in ("garment.usda", "folds.usda", "scene.usda"):
        assert validate_stage(out / layer) == [], layer
    assert json.loads((out / "report.json").read_text())["panels"] == report["panels"]
