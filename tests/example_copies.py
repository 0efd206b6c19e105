"""Bundled examples rewritten as other users' stages, for the tests that read them back."""

from pathlib import Path


def metres_z_up_copy(name: str, folder: Path, *, iterations: int) -> Path:
    """``examples/<name>`` rewritten in metres, Z up (body at rest and strokes, through the
    USD writers) as ``folder/<name>_m_zup.usda``, with ``iterations`` authored; its path."""
    from pxr import UsdGeom

    import usdgarment as ug
    from usdgarment.usd import read_body
    from usdgarment.usd.read_sketch import read_sketches
    from usdgarment.usd.write_body import write_body_stage
    from usdgarment.usd.write_sketch import write_sketch

    src = ug.example(name)
    body = read_body(src)
    (sk,) = read_sketches(src)
    copy = Path(folder) / f"{name}_m_zup.usda"
    stage = write_body_stage(
        copy, body, poses=(), root="/Mannequin", meters_per_unit=1.0, up_axis="Z"
    )
    UsdGeom.Scope.Define(stage, "/Sketches")
    write_sketch(
        stage,
        f"/Sketches/{name}",
        [(s.prim.rsplit("/", 1)[-1], s.kind, s.side, s.points, s.pin) for s in sk.strokes],
        body="/Mannequin",
        fabric=sk.fabric,
        iterations=iterations,
        wrap=sk.wrap,
        offset_cm=sk.offset,
        edge_length_cm=sk.edge_length,
    )
    stage.GetRootLayer().Save()
    return copy
