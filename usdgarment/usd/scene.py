"""Reading a whole input stage: the body and the garment sketches drawn over it."""

import logging
from pathlib import Path

from usdgarment.scene import Scene
from usdgarment.usd.read_body import read_body
from usdgarment.usd.read_sketch import read_sketches
from usdgarment.usd.stage import _stage_file, open_stage

log = logging.getLogger(__name__)


def read_scene(path: str | Path) -> Scene:
    """Read the body and every sketch of an input stage.

    The body is the prim the first sketch's ``garment:body`` targets (a SkelRoot or a
    skinned Mesh), else the stage's first SkelRoot (``read_body``).

    Raises
    ------
    InputError
        From ``open_stage``, ``read_sketches`` or ``read_body``, naming file and prim.

    Example
    -------
    >>> import usdgarment as ug
    >>> scene = read_scene(ug.example("skirt"))
    >>> scene.body.points.shape, [s.prim for s in scene.sketches]
    ((13380, 3), ['/Sketches/skirt'])
    """
    stage = open_stage(path)
    sketches = read_sketches(stage)
    targets = [s.body for s in sketches if s.body]
    if len(set(targets)) > 1:
        log.warning(
            "sketches target several bodies %s; using %s", sorted(set(targets)), targets[0]
        )
    body = read_body(stage, body_prim=targets[0] if targets else None)
    return Scene(body=body, sketches=tuple(sketches), file=_stage_file(stage))


def read_garment_settings(path: str | Path) -> dict | None:
    """What made a garment written by ``usdgarment process`` (its ``scene.usda`` or
    ``garment.usda``): the default prim's ``customData["usdgarment"]`` (input stage,
    sketch prim, iterations, fabric, folds options) as a plain dict; None for a stage
    holding garment sketches (an input) or no such data.

    Example
    -------
    >>> import usdgarment as ug
    >>> read_garment_settings(ug.example("skirt")) is None  # an input stage, not an output
    True
    """
    stage = open_stage(path)
    return None if read_sketches(stage) else garment_settings_of(stage)


def garment_settings_of(stage) -> dict | None:
    """The ``customData["usdgarment"]`` of an open stage's garment prim (the default prim,
    else /Garment) as a plain dict, or None."""
    prim = stage.GetDefaultPrim()
    if not prim or not prim.IsValid():
        prim = stage.GetPrimAtPath("/Garment")
    if not prim or not prim.IsValid():
        return None
    data = prim.GetCustomDataByKey("usdgarment")
    return _plain(data) if data else None


def _plain(value):
    """A VtDictionary (nested) as Python dicts."""
    if hasattr(value, "items"):
        return {str(k): _plain(v) for k, v in value.items()}
    return value
