"""usdgarment: sketched garments on a skinned USD mannequin, made piecewise developable,
unfolded into sewing patterns and dressed with procedural buckling folds.

Implements Decaudin, Julius, Wither, Boissieux, Sheffer, Cani, "Virtual Garments: A Fully
Geometric Approach for Clothing Design", Computer Graphics Forum 2006.

The Python API (see README, "Python API")::

    import usdgarment as ug
    scene = ug.load("examples/skirt/skirt.usda")        # body + sketches, cm, Y up
    garment = ug.make_garment(scene, sketch="skirt")   # sketch, develop, flatten; no files
    garment.panels, garment.table1, garment.pattern("front")
    folds = garment.pose(time=3)                       # (k, 3) fold points at a time code
    garment.write("out")                               # the same OUTDIR as `process`

Importing the package registers the codeless ``GarmentSketch`` schema with USD without
loading ``pxr``: the schema folder is added to ``PXR_PLUGINPATH_NAME``, which USD reads when
it is first imported (if ``pxr`` is loaded already, the plugin is registered through
``Plug.Registry`` instead). ``pxr`` itself is only imported by ``usdgarment.usd``, so the
geometry packages (``usdgarment.flatten``, ``usdgarment.develop``, ...) import without it.
"""

import os
import sys

from usdgarment._resources import resource_dir
from usdgarment.errors import InputError

__version__ = "0.1.0"

_SCHEMA_PLUGIN_PATH = "PXR_PLUGINPATH_NAME"


def _register_schema_lazily() -> None:
    """Make the bundled schema known to USD before ``pxr`` is first imported."""
    try:
        folder = str(resource_dir("schemas"))
    except FileNotFoundError:
        return  # usdgarment.usd.schema warns when a stage is used
    if "pxr" in sys.modules:
        from usdgarment.usd.schema import register_schema

        register_schema()
        return
    paths = [p for p in os.environ.get(_SCHEMA_PLUGIN_PATH, "").split(os.pathsep) if p]
    if folder not in paths:
        os.environ[_SCHEMA_PLUGIN_PATH] = os.pathsep.join([folder, *paths])


_register_schema_lazily()

# The public API, imported on first use (PEP 562) so that ``import usdgarment`` stays
# light: name -> module that defines it.
_LAZY = {
    "Body": "usdgarment.body.body",
    "Sketch": "usdgarment.sketch.strokes",
    "Stroke": "usdgarment.sketch.strokes",
    "Scene": "usdgarment.api",
    "Garment": "usdgarment.api",
    "load": "usdgarment.api",
    "make_garment": "usdgarment.api",
    "example": "usdgarment.api",
    "process": "usdgarment.api",
}


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'usdgarment' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = ["InputError", "__version__", "resource_dir", *sorted(_LAZY)]
