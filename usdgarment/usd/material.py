"""A UsdPreviewSurface checker material reading the pattern UVs ``st`` (paper Sec. 4.4,
Fig. 4: texture mapping through the sewing patterns)."""

from collections.abc import Sequence

from pxr import Sdf, Usd, UsdShade

LOOKS = "/Garment/Looks"
MATERIAL = "/Garment/Looks/Checker"
DEFAULT_PRIMS = ("/Garment/Surface", "/Garment/Folds")


def bind_checker_material(
    stage: Usd.Stage,
    prim_paths: Sequence[str] = DEFAULT_PRIMS,
    texture_relpath: str = "textures/checker.png",
) -> UsdShade.Material:
    """Create ``/Garment/Looks/Checker`` and bind it to the prims of ``prim_paths`` that exist.

    The network is UsdPreviewSurface <- UsdUVTexture (``inputs:file`` =
    ``texture_relpath``, relative to the layer being edited, repeat wrap, sRGB) <-
    UsdPrimvarReader_float2 (``varname`` = "st"). ``MaterialBindingAPI`` is applied to
    every bound prim. Paths in ``prim_paths`` that do not exist on the stage are skipped.

    Parameters
    ----------
    stage : stage with a ``/Garment`` prim, edited at its current edit target.
    prim_paths : prims to bind (default ``/Garment/Surface`` and ``/Garment/Folds``).
    texture_relpath : asset path of the checker image (see
        ``usdgarment.patterns.write_checker``).

    Returns
    -------
    The material.

    Example
    -------
    >>> from pxr import Usd, UsdGeom, UsdShade
    >>> stage = Usd.Stage.CreateInMemory()
    >>> _ = UsdGeom.Mesh.Define(stage, "/Garment/Surface")
    >>> str(bind_checker_material(stage).GetPath())
    '/Garment/Looks/Checker'
    >>> api = UsdShade.MaterialBindingAPI(stage.GetPrimAtPath("/Garment/Surface"))
    >>> str(api.ComputeBoundMaterial()[0].GetPath())
    '/Garment/Looks/Checker'
    """
    if not stage.GetPrimAtPath("/Garment"):
        raise ValueError("stage: no /Garment prim to put the material under")
    if not isinstance(texture_relpath, str) or not texture_relpath:
        raise ValueError(f"texture_relpath must be a non-empty string, got {texture_relpath!r}")
    stage.DefinePrim(LOOKS, "Scope")
    material = UsdShade.Material.Define(stage, MATERIAL)
    surface = UsdShade.Shader.Define(stage, f"{MATERIAL}/PreviewSurface")
    surface.CreateIdAttr("UsdPreviewSurface")
    surface.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(0.8)
    surface.CreateInput("metallic", Sdf.ValueTypeNames.Float).Set(0.0)
    reader = UsdShade.Shader.Define(stage, f"{MATERIAL}/stReader")
    reader.CreateIdAttr("UsdPrimvarReader_float2")
    reader.CreateInput("varname", Sdf.ValueTypeNames.String).Set("st")
    texture = UsdShade.Shader.Define(stage, f"{MATERIAL}/CheckerTexture")
    texture.CreateIdAttr("UsdUVTexture")
    texture.CreateInput("file", Sdf.ValueTypeNames.Asset).Set(Sdf.AssetPath(texture_relpath))
    texture.CreateInput("sourceColorSpace", Sdf.ValueTypeNames.Token).Set("sRGB")
    texture.CreateInput("wrapS", Sdf.ValueTypeNames.Token).Set("repeat")
    texture.CreateInput("wrapT", Sdf.ValueTypeNames.Token).Set("repeat")
    texture.CreateInput("st", Sdf.ValueTypeNames.Float2).ConnectToSource(
        reader.ConnectableAPI(),
        "result",
        UsdShade.AttributeType.Output,
        Sdf.ValueTypeNames.Float2,
    )
    texture.CreateOutput("rgb", Sdf.ValueTypeNames.Float3)
    surface.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).ConnectToSource(
        texture.ConnectableAPI(),
        "rgb",
        UsdShade.AttributeType.Output,
        Sdf.ValueTypeNames.Float3,
    )
    surface.CreateOutput("surface", Sdf.ValueTypeNames.Token)
    material.CreateSurfaceOutput().ConnectToSource(surface.ConnectableAPI(), "surface")
    for path in prim_paths:
        prim = stage.GetPrimAtPath(path)
        if not prim:
            continue
        UsdShade.MaterialBindingAPI.Apply(prim).Bind(material)
    return material
