"""usdgarment.usd.dressing: the Dressing that process posed with, recorded in USD and
rebuilt without its constructor, poses bit for bit the same."""

import numpy as np
import pytest
from conftest import copy_example
from pxr import Sdf

from usdgarment.approved import garment_of_input
from usdgarment.dress import Dressing
from usdgarment.errors import InputError
from usdgarment.usd import validate_stage
from usdgarment.usd.dressing import (
    DRESSING_PATH,
    read_dressing,
    read_dressing_info,
    write_dressing,
)


@pytest.fixture(scope="module")
def garment(tmp_path_factory):
    return garment_of_input(copy_example("pantleg", tmp_path_factory.mktemp("input")))


def test_round_trip_poses_bit_for_bit(garment, tmp_path, monkeypatch):
    d = garment.dressing
    path = tmp_path / "dressing.usdc"
    write_dressing(path, d, custom={"settings": garment.settings})

    def refuse(*args, **kwargs):
        raise AssertionError("Dressing.__init__ called")

    monkeypatch.setattr(Dressing, "__init__", refuse)
    back = read_dressing(path, body=d.body, field=d.field)
    assert type(back) is Dressing and back is not d
    assert list(vars(back)) == list(vars(d))
    assert back.body is d.body and back.field is d.field
    for k in range(d.n_poses):
        a, b = d.pose(k), back.pose(k)
        assert a.tobytes() == b.tobytes(), f"pose {k}"
    np.testing.assert_array_equal(back.faces, d.faces)


def test_layer_validates_holds_no_body_and_is_deterministic(garment, tmp_path):
    d = garment.dressing
    paths = [tmp_path / "a.usdc", tmp_path / "b.usdc"]
    for p in paths:
        write_dressing(p, d, custom={"settings": garment.settings, "voxel": 1.0})
    assert paths[0].read_bytes() == paths[1].read_bytes()
    assert validate_stage(paths[0]) == []
    layer = Sdf.Layer.FindOrOpen(str(paths[0]))
    root = layer.GetPrimAtPath(DRESSING_PATH)
    assert root.typeName == "Scope" and root.attributes["purpose"].default == "guide"
    assert "body" not in root.nameChildren and "field" not in root.nameChildren
    externals = dict(root.customData["usdgarment"]["externals"])
    assert externals == {"body": "body", "field": "field"}
    # The body's and the field's arrays are not in the layer: a fraction of the pickle.
    assert paths[0].stat().st_size < 0.25 * len(__import__("pickle").dumps(d))
    assert read_dressing_info(paths[0])["settings"]["sketch"] == garment.settings["sketch"]


def test_a_missing_or_foreign_layer_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="dressing.usdc is missing"):
        read_dressing_info(tmp_path / "dressing.usdc")
    other = tmp_path / "other.usda"
    Sdf.Layer.CreateNew(str(other)).Save()
    with pytest.raises(InputError, match="not a dressing layer"):
        read_dressing_info(other)
    with pytest.raises(InputError, match="cannot be rebuilt"):
        read_dressing(other, body=None, field=None)


def test_two_runs_record_the_same_bytes(pantleg_outdir, tmp_path):
    """A Dressing made afresh and the one process recorded for another copy of the same
    input (read back), written with the same custom data: the same layer, byte for byte
    (both before any pose: posing fills the posed-body caches, which are state too)."""
    from usdgarment.approved import load_garment

    fresh = garment_of_input(copy_example("pantleg", tmp_path / "input")).dressing
    recorded = load_garment(pantleg_outdir).dressing
    a, b = tmp_path / "a.usdc", tmp_path / "b.usdc"
    write_dressing(a, fresh, custom={"voxel": 1.0})
    write_dressing(b, recorded, custom={"voxel": 1.0})
    assert a.read_bytes() == b.read_bytes()


def test_the_fingerprint_covers_the_posing_functions():
    from usdgarment.usd.dressing import changed_code, code_fingerprint

    code = code_fingerprint([])
    # Modules of functions only, which no recorded class names.
    for module in ("usdgarment.dress.collisions", "usdgarment.dress.strain"):
        assert module in code
    assert changed_code({"code": code}) == []
    other = {**code, "usdgarment.dress.collisions": "0" * 16}
    assert changed_code({"code": other}) == ["usdgarment.dress.collisions"]
