"""The distance-field cache: exact round trip, content addressing, failures cost only time."""

import logging

import numpy as np
import pytest

from usdgarment.body import DistanceField, cached_distance_field
from usdgarment.body import field_cache as fc


@pytest.fixture()
def mesh(capsule_arrays):
    return capsule_arrays.points, capsule_arrays.faces


def test_cached_field_is_the_computed_field_bit_for_bit(mesh, tmp_path):
    V, F = mesh
    fresh = DistanceField.from_mesh(V, F, voxel=2.0)
    first = cached_distance_field(V, F, 2.0, cache_dir=tmp_path)
    (entry,) = tmp_path.glob("distance-field-*.npz")
    again = cached_distance_field(V, F, 2.0, cache_dir=tmp_path)
    for f in (first, again):
        assert f.grid.tobytes() == fresh.grid.tobytes()
        assert f.origin.tobytes() == fresh.origin.tobytes() and f.voxel == fresh.voxel
    P = V[::7] + 0.3
    np.testing.assert_array_equal(again.sample(P), fresh.sample(P))
    np.testing.assert_array_equal(
        again.closest_surface_point(P).points, fresh.closest_surface_point(P).points
    )
    assert entry.stat().st_size > fresh.grid.nbytes


def test_second_call_reads_the_entry(mesh, tmp_path, monkeypatch):
    V, F = mesh
    cached_distance_field(V, F, 2.0, cache_dir=tmp_path)

    def boom(*a, **k):
        raise AssertionError("recomputed")

    monkeypatch.setattr(fc.DistanceField, "from_mesh", boom)
    assert cached_distance_field(V, F, 2.0, cache_dir=tmp_path).voxel == 2.0


def test_key_follows_the_mesh_and_the_voxel(mesh, tmp_path):
    V, F = mesh
    cached_distance_field(V, F, 2.0, cache_dir=tmp_path)
    cached_distance_field(V, F, 2.5, cache_dir=tmp_path)
    moved = V.copy()
    moved[0, 0] += 1e-6
    cached_distance_field(moved, F, 2.0, cache_dir=tmp_path)
    assert len(list(tmp_path.glob("distance-field-*.npz"))) == 3


def test_broken_or_unwritable_cache_only_costs_time(mesh, tmp_path, caplog):
    V, F = mesh
    fresh = DistanceField.from_mesh(V, F, voxel=2.0)
    cached_distance_field(V, F, 2.0, cache_dir=tmp_path)
    (entry,) = tmp_path.glob("distance-field-*.npz")
    entry.write_bytes(b"not a field")
    with caplog.at_level(logging.WARNING):
        f = cached_distance_field(V, F, 2.0, cache_dir=tmp_path)
    assert f.grid.tobytes() == fresh.grid.tobytes()
    assert "unreadable" in caplog.text
    blocker = tmp_path / "file"
    blocker.write_text("a file where the cache folder should be")
    with caplog.at_level(logging.WARNING):
        f = cached_distance_field(V, F, 2.0, cache_dir=blocker / "cache")
    assert f.grid.tobytes() == fresh.grid.tobytes()
    assert "not written" in caplog.text
    assert cached_distance_field(V, F, 2.0, cache_dir=None).grid.tobytes() == fresh.grid.tobytes()


def test_entries_are_readable_by_other_users_of_a_shared_cache(mesh, tmp_path):
    """An entry written through mkstemp (0600) gets the mode of an ordinary file, so farm
    jobs running as other users can read a shared cache folder."""
    import os
    import stat

    previous = os.umask(0o022)
    try:
        V, F = mesh
        cached_distance_field(V, F, 2.0, cache_dir=tmp_path)
        (entry,) = tmp_path.glob("distance-field-*.npz")
        assert stat.S_IMODE(entry.stat().st_mode) == 0o644
    finally:
        os.umask(previous)


def test_shipped_entry_round_trip_is_within_one_quantum(mesh, tmp_path):
    V, F = mesh
    fresh = DistanceField.from_mesh(V, F, voxel=2.0)
    fc.save_shipped_field(fresh, V, F, tmp_path)
    loaded = fc.load_shipped_field(V, F, 2.0, folder=tmp_path)
    assert loaded is not None and loaded.origin.tobytes() == fresh.origin.tobytes()
    err = np.abs(loaded.grid - fresh.grid)
    assert err.max() <= 1.0 / fc.QUANTUM + 1e-12
    assert err[np.abs(fresh.grid) > 1.0 / fc.QUANTUM].max() <= 0.5 / fc.QUANTUM + 1e-12
    assert np.array_equal(np.sign(loaded.grid), np.sign(fresh.grid))
    P = V[::7] + 0.3
    np.testing.assert_allclose(loaded.sample(P), fresh.sample(P), atol=1.0 / fc.QUANTUM)
    # another body, another voxel or a missing folder: nothing shipped
    moved = V.copy()
    moved[0, 0] += 1e-6
    assert fc.load_shipped_field(moved, F, 2.0, folder=tmp_path) is None
    assert fc.load_shipped_field(V, F, 2.5, folder=tmp_path) is None
    assert fc.load_shipped_field(V, F, 2.0, folder=tmp_path / "none") is None


def test_broken_shipped_entry_builds_the_field(mesh, tmp_path, caplog):
    V, F = mesh
    fresh = DistanceField.from_mesh(V, F, voxel=2.0)
    path = fc.save_shipped_field(fresh, V, F, tmp_path)
    path.write_bytes(b"not a field")
    with caplog.at_level(logging.WARNING):
        assert fc.load_shipped_field(V, F, 2.0, folder=tmp_path) is None
    assert "unreadable" in caplog.text


@pytest.fixture(scope="module")
def mannequin():
    from usdgarment._resources import resource_dir
    from usdgarment.usd.read_body import read_body

    return read_body(resource_dir("rigs") / "makehuman.usda")


def test_the_bundled_mannequin_is_shipped_and_read_without_building(
    mannequin, tmp_path, monkeypatch
):
    def boom(*a, **k):
        raise AssertionError("built")

    monkeypatch.setattr(fc.DistanceField, "from_mesh", boom)
    field = cached_distance_field(mannequin.points, mannequin.faces, 1.0, cache_dir=tmp_path)
    assert field.voxel == 1.0 and field.grid.shape == (121, 188, 64)
    assert not list(tmp_path.iterdir())  # nothing cached: the shipped entry is the store
    with pytest.raises(AssertionError, match="built"):
        cached_distance_field(mannequin.points, mannequin.faces, 2.0, cache_dir=None)


@pytest.mark.slow
def test_the_shipped_mannequin_field_is_the_field_built_here(mannequin):
    """Fails when the field's algorithm or the mannequin changed without a new entry
    (``rigs/build_fields.py``)."""
    V, F = mannequin.points, mannequin.faces
    shipped = fc.load_shipped_field(V, F, 1.0)
    fresh = DistanceField.from_mesh(V, F, voxel=1.0)
    assert shipped is not None and shipped.grid.shape == fresh.grid.shape
    assert shipped.origin.tobytes() == fresh.origin.tobytes()
    assert np.abs(shipped.grid - fresh.grid).max() <= 1.0 / fc.QUANTUM + 1e-12
    assert np.array_equal(np.sign(shipped.grid), np.sign(fresh.grid))
