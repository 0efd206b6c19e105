"""The codeless garment schema in schemas/: registration, fallbacks, API application."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from pxr import Sdf, Usd, UsdGeom

import usdgarment  # noqa: F401  (registers the schema)
from usdgarment._resources import resource_dir

SCHEMAS = resource_dir("schemas")


def test_generated_files_are_complete():
    text = (SCHEMAS / "plugInfo.json").read_text()
    plug = json.loads("\n".join(x for x in text.splitlines() if not x.lstrip().startswith("#")))
    assert "@PLUG_INFO" not in text
    info = plug["Plugins"][0]
    assert info["LibraryPath"] == "" and info["Type"] == "resource"
    types = info["Info"]["Types"]
    assert types["UsdGarmentGarmentSketch"]["bases"] == ["UsdGeomXform"]
    assert types["UsdGarmentGarmentStrokeAPI"]["schemaKind"] == "singleApplyAPI"
    assert types["UsdGarmentGarmentPanelAPI"]["schemaKind"] == "singleApplyAPI"
    assert (SCHEMAS / "generatedSchema.usda").is_file()


def test_garment_sketch_is_a_concrete_xformable_type():
    reg = Usd.SchemaRegistry()
    definition = reg.FindConcretePrimDefinition("GarmentSketch")
    assert definition is not None
    names = set(definition.GetPropertyNames())
    assert {"garment:fabric", "garment:body", "garment:iterations", "garment:wrap"} <= names
    assert {"garment:offset", "garment:edgeLength", "xformOpOrder"} <= names
    stage = Usd.Stage.CreateInMemory()
    prim = stage.DefinePrim("/Skirt", "GarmentSketch")
    assert prim.IsA(UsdGeom.Xformable)
    assert prim.GetAttribute("garment:fabric").Get() == "cotton"
    assert prim.GetAttribute("garment:iterations").Get() == 3
    assert prim.GetAttribute("garment:wrap").Get() == "both"
    assert abs(prim.GetAttribute("garment:offset").Get() - 0.5) < 1e-7
    assert abs(prim.GetAttribute("garment:edgeLength").Get() - 2.0) < 1e-7
    assert prim.GetAttribute("garment:wrap").GetMetadata("allowedTokens") == ["both", "front"]
    assert prim.GetAttribute("garment:fabric").GetVariability() == Sdf.VariabilityUniform


def test_every_property_is_documented():
    layer = Sdf.Layer.FindOrOpen(str(SCHEMAS / "schema.usda"))
    for cls in ("GarmentSketch", "GarmentStrokeAPI", "GarmentPanelAPI"):
        spec = layer.GetPrimAtPath(f"/{cls}")
        assert spec.documentation
        for prop in spec.properties:
            assert len(prop.documentation) > 20, prop.path
    # lengths say their units
    sketch = layer.GetPrimAtPath("/GarmentSketch")
    for name in ("garment:offset", "garment:edgeLength"):
        assert "stage units" in sketch.properties[name].documentation
    assert (
        "cm^2"
        in layer.GetPrimAtPath("/GarmentPanelAPI").properties["garment:panel:area"].documentation
    )


def test_stroke_and_panel_apis_apply_where_allowed():
    stage = Usd.Stage.CreateInMemory()
    curve = UsdGeom.BasisCurves.Define(stage, "/Skirt/waist").GetPrim()
    assert curve.CanApplyAPI("GarmentStrokeAPI")
    assert curve.ApplyAPI("GarmentStrokeAPI")
    assert curve.HasAPI("GarmentStrokeAPI")
    assert curve.GetAttribute("garment:stroke:kind").Get() == "contour"
    assert curve.GetAttribute("garment:stroke:side").Get() == "front"
    assert curve.GetAttribute("garment:stroke:pin").Get() is False
    xform = UsdGeom.Xform.Define(stage, "/X").GetPrim()
    assert not xform.CanApplyAPI("GarmentStrokeAPI")
    mesh = UsdGeom.Mesh.Define(stage, "/G")
    subset = UsdGeom.Subset.Define(stage, "/G/front").GetPrim()
    assert subset.ApplyAPI("GarmentPanelAPI")
    assert tuple(subset.GetAttribute("garment:panel:grain").Get()) == (0.0, 1.0, 0.0)
    assert subset.GetAttribute("garment:panel:area").Get() == 0.0
    assert mesh


def test_registration_without_importing_usdgarment(tmp_path: Path):
    script = (
        "from pxr import Usd\n"
        "import sys\n"
        "assert 'usdgarment' not in sys.modules\n"
        "d = Usd.SchemaRegistry().FindConcretePrimDefinition('GarmentSketch')\n"
        "assert d is not None, 'GarmentSketch not registered'\n"
        "s = Usd.Stage.CreateInMemory()\n"
        "c = s.DefinePrim('/S/c', 'BasisCurves')\n"
        "assert c.ApplyAPI('GarmentStrokeAPI')\n"
        "print(c.GetAttribute('garment:stroke:kind').Get())\n"
    )
    env = dict(os.environ, PXR_PLUGINPATH_NAME=str(SCHEMAS))
    out = subprocess.run(
        [sys.executable, "-c", script], env=env, cwd=tmp_path, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "contour"


def test_regenerating_gives_the_committed_files(tmp_path: Path):
    """schema.usda and the generated files agree (usdGenSchema's own --validate)."""
    pytest.importorskip("jinja2", reason="usdGenSchema needs jinja2 (the dev extra)")
    env = dict(os.environ)
    env.pop("PXR_PLUGINPATH_NAME", None)
    out = subprocess.run(
        [sys.executable, "-m", "pxr.Usd.usdGenSchema", "--validate", "schema.usda", "."],
        cwd=SCHEMAS,
        env=env,
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stdout + out.stderr
