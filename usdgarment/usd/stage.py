"""Opening stages, with bad input reported as ``InputError`` naming the file."""

import logging
from pathlib import Path

from pxr import Sdf, Tf, Usd

from usdgarment.errors import InputError

log = logging.getLogger(__name__)


def open_stage(path: str | Path) -> Usd.Stage:
    """Open a USD stage (usda, usdc, usdz) for reading.

    Parameters
    ----------
    path : the layer to open.

    Returns
    -------
    Usd.Stage

    Raises
    ------
    InputError
        Naming the file, when it does not exist or USD cannot open it.

    Example
    -------
    >>> import usdgarment as ug
    >>> stage = open_stage(ug.example("skirt"))
    >>> stage.GetPrimAtPath("/Mannequin/Body").IsValid()
    True
    """
    p = Path(path)
    if not p.is_file():
        raise InputError("no such file", file=str(path))
    try:
        stage = Usd.Stage.Open(str(p))
    except Tf.ErrorException as exc:
        detail = " ".join(str(exc).split())
        raise InputError(f"USD cannot open this file: {detail}", file=str(path)) from None
    if stage is None:
        raise InputError("USD cannot open this file", file=str(path))
    return stage


def _as_stage(stage_or_path: "str | Path | Usd.Stage") -> Usd.Stage:
    if isinstance(stage_or_path, Usd.Stage):
        return stage_or_path
    return open_stage(stage_or_path)


def _stage_file(stage: Usd.Stage) -> str:
    """The file a stage came from, for messages (the identifier of an in-memory layer)."""
    layer: Sdf.Layer = stage.GetRootLayer()
    return layer.realPath or layer.identifier
