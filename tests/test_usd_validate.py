"""Stage validation with pxr.UsdValidation: what we write validates with zero errors."""

from pxr import Usd, UsdGeom

from usdgarment.usd import validate_stage, write_body_stage, write_sketch


def test_test_body_stage_has_no_errors(test_body_stage):
    assert validate_stage(test_body_stage) == []


def test_metres_z_up_body_and_sketch_have_no_errors(tmp_path, capsule_arrays):
    path = tmp_path / "m.usda"
    stage = write_body_stage(path, capsule_arrays, meters_per_unit=1.0, up_axis="Z")
    UsdGeom.Xform.Define(stage, "/Sketches")
    write_sketch(
        stage,
        "/Sketches/pantleg",
        [
            ("top", "contour", "front", [[0, 90], [18, 90]], True),
            ("hem", "seam", "back", [[0, 50], [18, 50]]),
        ],
        body="/Body",
    )
    stage.Save()
    assert validate_stage(path) == []
    assert validate_stage(stage) == []


def test_errors_are_reported(tmp_path):
    stage = Usd.Stage.CreateInMemory()
    mesh = UsdGeom.Mesh.Define(stage, "/M")
    mesh.CreatePointsAttr([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    errors = validate_stage(stage)
    assert any("MissingUpAxisMetadata" in e for e in errors)
    assert any("MissingMetersPerUnitMetadata" in e for e in errors)
    assert any("MissingDefaultPrim" in e for e in errors)
    assert errors == sorted(errors)
    # a skinned-looking prim without SkelBindingAPI applied is an error of UsdSkel's
    stage2 = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage2, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage2, 0.01)
    prim = UsdGeom.Mesh.Define(stage2, "/M").GetPrim()
    stage2.SetDefaultPrim(prim)
    prim.CreateRelationship("skel:skeleton").SetTargets(["/Skel"])
    errors = validate_stage(stage2)
    assert any("SkelBindingApiAppliedValidator" in e and "/M" in e for e in errors), errors


def test_hand_written_fixture_has_no_errors():
    from pathlib import Path

    assert validate_stage(Path(__file__).parent / "fixtures" / "two_joint_bar_m_zup.usda") == []
