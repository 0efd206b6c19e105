"""The examples in the public docstrings run and print what they say (doctest)."""

import doctest
import importlib

import pytest

MODULES = [
    "usdgarment.folds.diamond",
    "usdgarment.body.body",
    "usdgarment.sketch.strokes",
    "usdgarment.metrics",
    "usdgarment.geometry.polyline",
    "usdgarment.geometry.mesh",
    "usdgarment.body.field_cache",
    "usdgarment.develop.approximate",
    "usdgarment.develop.local_fit",
    "usdgarment.geometry.locate",
]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0, f"{name} has no example"
    assert result.failed == 0
