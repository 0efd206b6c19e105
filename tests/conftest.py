"""Shared fixtures: the procedural capsule test body as a UsdSkel stage and read back.

``test_body_stage`` is a path to a ``.usda`` (cm, Y up) holding ``/Body`` (SkelRoot) with
``/Body/Skeleton``, ``/Body/Mesh`` and ``/Body/Skeleton/Anim`` (poses rest, elbows_bent,
knees_bent, torso_twist at time codes 0..3). ``test_body`` is the ``Body`` read from it.
Both are built once per test session; treat them as read-only.
"""

import atexit
import os
import shutil
import tempfile
from pathlib import Path

import pytest

import usdgarment.usd  # noqa: F401  (registers the schema before any stage opens)
from usdgarment.body.body import Body
from usdgarment.body.capsule import CapsuleBody, capsule_body
from usdgarment.usd.read_body import read_body
from usdgarment.usd.write_body import write_body_stage

# The suite's own distance-field cache (never the user's): fresh per run, shared by its
# tests, removed at exit.
if "USDGARMENT_CACHE" not in os.environ:
    _CACHE = tempfile.mkdtemp(prefix="usdgarment-test-cache-")
    os.environ["USDGARMENT_CACHE"] = _CACHE
    atexit.register(shutil.rmtree, _CACHE, True)


@pytest.fixture(scope="session")
def capsule_arrays() -> CapsuleBody:
    """The arrays of the procedural capsule body (cm, Y up, facing +Z)."""
    return capsule_body()


@pytest.fixture(scope="session")
def test_body_stage(tmp_path_factory: pytest.TempPathFactory, capsule_arrays) -> Path:
    """Path of a UsdSkel stage of the capsule body with four named poses."""
    path = tmp_path_factory.mktemp("test_body") / "test_body.usda"
    write_body_stage(path, capsule_arrays)
    return path


@pytest.fixture(scope="session")
def test_body(test_body_stage: Path) -> Body:
    """The capsule body read back from ``test_body_stage`` (what any stage reader gets)."""
    return read_body(test_body_stage)


def copy_example(name: str, folder: Path) -> Path:
    """A copy of the bundled example ``name`` in ``folder`` whose mannequin reference is
    absolute, so the copy can be edited (its strokes, an ``over`` of the body) and still
    open."""
    from usdgarment._resources import resource_dir

    src = resource_dir("examples") / name / f"{name}.usda"
    rig = (resource_dir("rigs") / "makehuman.usda").resolve()
    text = src.read_text().replace("@../../rigs/makehuman.usda@", f"@{rig.as_posix()}@")
    assert str(rig) in text, "the example no longer references the bundled mannequin"
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / src.name
    out.write_text(text)
    return out


@pytest.fixture(scope="session")
def pantleg_outdir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """OUTDIR of ``usdgarment process`` on a copy of the pant leg example (the smallest);
    read-only for the tests (the bake and farm tests pose its recorded garment)."""
    from usdgarment.pipeline import process

    base = tmp_path_factory.mktemp("pantleg")
    out = base / "out"
    process(copy_example("pantleg", base / "input"), out, quiet=True)
    return out
