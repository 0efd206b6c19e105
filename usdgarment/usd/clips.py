"""Per-frame folds layers and their assembly into value clips (farm caches).

Sublayers do not merge time samples (the strongest layer with samples wins), so frames
baked by separate jobs are joined with USD value clips: template clips with ``####``
padding and a manifest, on ``/Garment/Folds`` (USD value clips).
"""

import re
from collections.abc import Sequence
from pathlib import Path

from pxr import Sdf, Usd, UsdGeom

from usdgarment.errors import InputError
from usdgarment.usd.write_garment import FOLDS_PATH

# Frames in the binary crate format, as farm caches are kept (smaller and faster to write
# than ASCII: docs/farm.md).
FRAME_FILE = "folds.{:04d}.usdc"
FRAME_TEMPLATE = "folds.####.usdc"
MANIFEST = "folds.manifest.usda"
_FRAME_RE = re.compile(r"^folds\.(\d{4,})\.usdc$")


def frame_files(folder: Path) -> dict[int, Path]:
    """The per-frame layers in ``folder`` by frame number."""
    out = {}
    for path in sorted(Path(folder).iterdir()):
        m = _FRAME_RE.match(path.name)
        if m:
            out[int(m.group(1))] = path
    return out


def assemble_clips(folder: Path, out_path: Path, *, frames: Sequence[int] | None = None) -> Path:
    """Write ``out_path``: /Garment/Folds reading its points from the per-frame layers of
    ``folder`` through template value clips (``folds.####.usdc``, stride 1) and a manifest
    (``folds.manifest.usda`` beside the frames).

    ``frames``: the frame numbers that must all be there (default: those found). A gap in
    the range is an InputError naming the missing frames.
    """
    folder = Path(folder)
    found = frame_files(folder)
    if not found:
        raise InputError(f"no per-frame folds layers ({FRAME_TEMPLATE}) in {folder}")
    wanted = sorted(found) if frames is None else sorted(frames)
    first, last = wanted[0], wanted[-1]
    missing = [f for f in range(first, last + 1) if f not in found]
    if missing:
        raise InputError(
            f"frames {', '.join(map(str, missing))} are missing from {folder} "
            f"(found {min(found)}-{max(found)})"
        )
    # Read from disk each time (not the layer registry's copy, stale once a frame is
    # baked again in this process).
    layers = [Sdf.Layer.OpenAsAnonymous(str(found[f])) for f in range(first, last + 1)]
    _check_same_settings(folder, list(range(first, last + 1)), layers)
    manifest = Usd.ClipsAPI.GenerateClipManifestFromLayers(layers, Sdf.Path(FOLDS_PATH))
    manifest.Export(str(folder / MANIFEST))

    out_path = Path(out_path)
    rel = Path(_relpath(folder, out_path.parent))
    stage = Usd.Stage.CreateInMemory(out_path.name)
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    stage.SetDefaultPrim(stage.OverridePrim("/Garment"))
    prim = stage.OverridePrim(FOLDS_PATH)
    clips = Usd.ClipsAPI(prim)
    clips.SetClipPrimPath(FOLDS_PATH)
    clips.SetClipTemplateAssetPath(f"./{(rel / FRAME_TEMPLATE).as_posix()}")
    clips.SetClipTemplateStartTime(float(first))
    clips.SetClipTemplateEndTime(float(last))
    clips.SetClipTemplateStride(1.0)
    clips.SetClipManifestAssetPath(Sdf.AssetPath(f"./{(rel / MANIFEST).as_posix()}"))
    stage.SetStartTimeCode(float(first))
    stage.SetEndTimeCode(float(last))
    stage.SetTimeCodesPerSecond(layers[0].timeCodesPerSecond)
    stage.GetRootLayer().Export(str(out_path))
    return out_path


def _check_same_settings(folder: Path, frames: list[int], layers: list[Sdf.Layer]) -> None:
    """InputError when some frames were baked with other settings (sketch, iterations,
    fabric, folds options: ``customLayerData["usdgarment"]``) than the first: their
    clips would not join into one shot."""
    settings = [dict(layer.customLayerData).get("usdgarment") for layer in layers]
    odd = [f for f, s in zip(frames, settings, strict=True) if s != settings[0]]
    if odd:
        first = _flat(settings[0] or {})
        other = _flat(settings[frames.index(odd[0])] or {})
        keys = sorted(k for k in set(first) | set(other) if first.get(k) != other.get(k))
        what = "; ".join(f"{k}: {first.get(k)!r} vs {other.get(k)!r}" for k in keys)
        raise InputError(
            f"frames {', '.join(map(str, odd))} were baked with other settings than frame "
            f"{frames[0]} ({what}); bake them again with the same options",
            file=str(folder),
        )


def _flat(d: dict, prefix: str = "") -> dict:
    """Nested settings as one level, keys joined by dots (``folds.bend_spread``)."""
    out = {}
    for key, value in dict(d).items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def _relpath(target: Path, start: Path) -> str:
    import os

    return os.path.relpath(Path(target).resolve(), Path(start).resolve())
