"""Where the bundled data (schemas, rigs, examples) lives, in a checkout or a wheel."""

from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent


def resource_dir(name: str) -> Path:
    """The folder ``name`` (``schemas``, ``rigs`` or ``examples``).

    A checkout or editable install has it beside the package; a wheel carries a copy
    under ``usdgarment/_data``.

    Example
    -------
    >>> import usdgarment as ug
    >>> (ug.resource_dir("rigs") / "makehuman.usda").is_file()
    True
    """
    for candidate in (_PACKAGE.parent / name, _PACKAGE / "_data" / name):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"bundled folder {name!r} not found beside {_PACKAGE}")
