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
