"""The whole ``usdgarment process`` per bundled example, stage by stage (the data
flow of README): the report's timings plus the total wall time, without the distance-field
cache folder (``<name>.total_s``, ``USDGARMENT_CACHE=off``) and with it warm
(``<name>.total_warm_s``). The bundled mannequin's field is shipped (``rigs/fields``), so
both read it and take about the same time; a body of one's own builds its field once
(``body.df_build_s``) and then reads it from the cache folder."""

import json
import os
import tempfile
import time
from pathlib import Path

EXAMPLES = ("skirt", "shirt", "bra", "miniskirt", "pantleg", "skirt_nodarts")


def _process_all() -> dict:
    from usdgarment import resource_dir
    from usdgarment.pipeline import process

    figures = {}
    saved = os.environ.get("USDGARMENT_CACHE")
    with tempfile.TemporaryDirectory() as tmp:
        for name in EXAMPLES:
            path = resource_dir("examples") / name / f"{name}.usda"
            out = Path(tmp) / name
            cache = Path(tmp) / "cache"
            os.environ["USDGARMENT_CACHE"] = str(cache)
            if not any(cache.glob("*.npz")):  # the examples share one mannequin
                process(path, Path(tmp) / f"{name}.fill", quiet=True)
            t0 = time.perf_counter()
            process(path, Path(tmp) / f"{name}.warm", quiet=True)
            figures[f"{name}.total_warm_s"] = round(time.perf_counter() - t0, 3)
            os.environ["USDGARMENT_CACHE"] = "off"
            t0 = time.perf_counter()
            report = process(path, out, quiet=True)
            figures[f"{name}.total_s"] = round(time.perf_counter() - t0, 3)
            for stage, seconds in report["timings_s"].items():
                figures[f"{name}.{stage.replace(' ', '_')}_s"] = seconds
            figures[f"{name}.faces"] = sum(p["faces"] for p in report["panels"])
            figures[f"{name}.max_stretch_after"] = max(
                p["stretch_after"] for p in report["panels"]
            )
            figures[f"{name}.penetrating_vertices_max"] = max(
                p["penetrating_vertices"] for p in report["poses"]
            )
            (Path(tmp) / f"{name}.json").write_text(json.dumps(report))
    if saved is None:
        os.environ.pop("USDGARMENT_CACHE", None)
    else:
        os.environ["USDGARMENT_CACHE"] = saved
    return figures


BENCHMARKS = {"process": _process_all}
