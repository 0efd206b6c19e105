"""The USD layer: the only package that imports ``pxr``.

Reading bodies and sketches from any stage (converted to cm, Y up), writing the test body
and sketches, validating stages with ``pxr.UsdValidation``, describing a stage for
``usdgarment inspect``, and the registration of the codeless schema in ``schemas/``.
"""

from usdgarment.usd.convert import stage_conversion
from usdgarment.usd.inspect import describe_stage
from usdgarment.usd.material import bind_checker_material
from usdgarment.usd.read_body import read_body
from usdgarment.usd.read_sketch import read_sketches
from usdgarment.usd.scene import Scene, read_garment_settings, read_scene
from usdgarment.usd.schema import register_schema
from usdgarment.usd.stage import open_stage
from usdgarment.usd.validate import validate_stage
from usdgarment.usd.write_body import write_body_stage
from usdgarment.usd.write_sketch import write_sketch

register_schema()

__all__ = [
    "Scene",
    "bind_checker_material",
    "describe_stage",
    "open_stage",
    "read_body",
    "read_garment_settings",
    "read_scene",
    "read_sketches",
    "register_schema",
    "stage_conversion",
    "validate_stage",
    "write_body_stage",
    "write_sketch",
]
