"""Registration of the codeless garment schema (``schemas/``) with USD's plugin system."""

import logging

from pxr import Plug, Usd

from usdgarment._resources import resource_dir

log = logging.getLogger(__name__)

PLUGIN_NAME = "usdGarment"
_registered = False


def register_schema() -> None:
    """Register ``schemas/plugInfo.json`` once, unless a ``usdGarment`` plugin is known.

    A plugin of that name is already known when ``PXR_PLUGINPATH_NAME`` names a schemas
    folder (this one or an installed copy); registering a second copy is skipped.

    USD builds its schema registry once, on first use: this must run before the first
    stage is opened or the first schema query (importing ``usdgarment.usd`` calls it;
    importing ``usdgarment`` alone sets ``PXR_PLUGINPATH_NAME`` instead). If the
    registry was built earlier, the schema is not known to it; a warning says so. The
    readers in ``usdgarment.usd`` still work then (they fall back to the schema's
    defaults), but ``GarmentSketch`` prims get no fallback values from USD.

    Example
    -------
    >>> from pxr import Usd
    >>> register_schema()  # idempotent
    >>> Usd.SchemaRegistry().FindConcretePrimDefinition("GarmentSketch") is not None
    True
    """
    global _registered
    if _registered:
        return
    _registered = True
    registry = Plug.Registry()
    if registry.GetPluginWithName(PLUGIN_NAME) is None:
        try:
            folder = resource_dir("schemas")
        except FileNotFoundError:
            log.warning("bundled schemas/ folder not found; GarmentSketch is not registered")
            return
        if not (folder / "plugInfo.json").is_file():
            log.warning("%s has no plugInfo.json; GarmentSketch is not registered", folder)
            return
        registry.RegisterPlugins(str(folder))
    if Usd.SchemaRegistry().FindConcretePrimDefinition("GarmentSketch") is None:
        log.warning(
            "USD's schema registry was built before usdgarment registered its schema: import "
            "usdgarment before opening stages, or set PXR_PLUGINPATH_NAME to %s",
            resource_dir("schemas"),
        )
