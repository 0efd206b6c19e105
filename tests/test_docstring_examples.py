"""Docstrings as contracts: every example in usdgarment's docstrings runs and prints what
it says (doctest, every module), and every public function and class (the names in the
``__all__`` of usdgarment, of its packages and of its modules) shows one."""

import doctest
import importlib
import inspect
import pkgutil

import pytest

import usdgarment

MODULES = ["usdgarment"] + sorted(
    m.name for m in pkgutil.walk_packages(usdgarment.__path__, "usdgarment.")
)

# Modules whose examples build the mannequin's distance field, a whole garment or every
# folds demo, or bake frames of a processed garment (seconds each).
SLOW = {
    "usdgarment.api",
    "usdgarment.approved",
    "usdgarment.bake",
    "usdgarment.farm.dask_bake",
    "usdgarment.farm.opencue_job",
    "usdgarment.sketch.mirror",
    "usdgarment.sketch.sketch_garment",
    "usdgarment.usd.folds_demo",
}

# Public names that still have no example, by module (`python tests/test_docstring_examples.py`
# prints the table as it stands). A name that gains one must leave this list (the test
# says so); a new public name must come with its example.
MISSING = {}


def _has_example(obj) -> bool:
    """A function's docstring shows ``>>>``; a class's, or one of its own methods'."""
    docs = [inspect.getdoc(obj) or ""]
    if inspect.isclass(obj):
        docs += [inspect.getdoc(v) or "" for v in vars(obj).values() if callable(v)]
        docs += [
            inspect.getdoc(v.__func__) or ""
            for v in vars(obj).values()
            if isinstance(v, (classmethod, staticmethod))
        ]
    return any(">>>" in d for d in docs)


def public_without_example() -> dict[str, set[str]]:
    """Module -> names of the public functions and classes it defines without an example."""
    out: dict[str, set[str]] = {}
    for name in MODULES:
        module = importlib.import_module(name)
        for public in getattr(module, "__all__", ()):
            obj = getattr(module, public, None)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            home = getattr(obj, "__module__", "")
            if not home.startswith("usdgarment"):
                continue
            if not _has_example(obj):
                out.setdefault(home, set()).add(obj.__name__)
    return out


@pytest.mark.parametrize(
    "name", [pytest.param(m, marks=pytest.mark.slow) if m in SLOW else m for m in MODULES]
)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0


def test_every_public_name_shows_an_example():
    missing = public_without_example()
    new = {m: sorted(n - MISSING.get(m, set())) for m, n in missing.items()}
    new = {m: n for m, n in new.items() if n}
    assert not new, f"public names without an Examples section: {new}"
    done = {m: sorted(n - missing.get(m, set())) for m, n in MISSING.items()}
    done = {m: n for m, n in done.items() if n}
    assert not done, f"these have an example now: remove them from MISSING: {done}"


if __name__ == "__main__":
    # Print the MISSING table as it stands (paste it over the one above after adding
    # examples, or after a merge brings new modules).
    print("MISSING = {")
    for module, names in sorted(public_without_example().items()):
        listed = ", ".join(f'"{n}"' for n in sorted(names))
        print(f'    "{module}": {{{listed}}},')
    print("}")
