"""Checking stages with ``pxr.UsdValidation`` (usd-core has no usdchecker)."""

from pathlib import Path

from pxr import Usd, UsdValidation

from usdgarment.usd.stage import _as_stage


def _site(site: UsdValidation.ValidationErrorSite) -> str:
    if site.IsProperty():
        return str(site.GetProperty().GetPath())
    if site.IsPrim():
        return str(site.GetPrim().GetPath())
    layer = site.GetLayer()
    return layer.identifier if layer else ""


def validate_stage(
    stage_or_path: "str | Path | Usd.Stage", *, include_warnings: bool = False
) -> list[str]:
    """Run every registered UsdValidation validator on a stage.

    Uses ``UsdValidation.ValidationContext(ValidationRegistry().GetOrLoadAllValidators())``
    and ``context.Validate(stage)`` (usd-core 26.11: UsdGeom, UsdSkel, UsdShade, UsdLux,
    UsdPhysics, UsdMedia, UsdUtils and core composition/metadata validators).

    Parameters
    ----------
    stage_or_path : an open stage or the path of one.
    include_warnings : also return the warnings (prefixed ``"warning: "``).

    Returns
    -------
    list[str]
        One line per error, ``"<validator name>: <prim or property path>: <message>"``;
        empty when the stage is clean. Sorted, so the result is deterministic.

    Example
    -------
    >>> import usdgarment as ug
    >>> validate_stage(ug.example("skirt"))  # no problem found
    []
    """
    stage = _as_stage(stage_or_path)
    validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
    context = UsdValidation.ValidationContext(validators)
    lines = []
    for error in context.Validate(stage):
        kind = error.GetType()
        if kind == UsdValidation.ValidationErrorType.Error:
            prefix = ""
        elif kind == UsdValidation.ValidationErrorType.Warn and include_warnings:
            prefix = "warning: "
        else:
            continue
        sites = ", ".join(s for s in (_site(x) for x in error.GetSites()) if s)
        name = error.GetIdentifier() or error.GetName()
        lines.append(f"{prefix}{name}: {sites}: {' '.join(error.GetMessage().split())}")
    return sorted(lines)
