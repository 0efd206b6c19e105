"""Fabric library: named fabrics defined the paper's way, by a measurement (Sec. 5.1).

Each fabric is a measurement (R0, n0): a fabric tube of radius R0 (cm) slipped over a
slightly smaller rigid cylinder and compressed along its axis shows n0 diamonds around;
lambda follows from Eq. 7 (:func:`usdgarment.folds.fabric_lambda`). The thicker and
stiffer the cloth, the fewer the diamonds (the paper observes n from 2 to 8 for a few
centimetres of radius).

The bundled values are plausible measurements on a 4 cm tube, not the paper's data (the
paper lists none); register your own with :func:`register_fabric` or load a JSON file
with :func:`load_fabrics`::

    {"my_satin": {"R0": 4.0, "n0": 8, "description": "duchess satin"}}
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from usdgarment.errors import InputError
from usdgarment.folds.diamond import fabric_lambda

__all__ = [
    "DEFAULT_FABRIC",
    "Fabric",
    "fabric",
    "fabric_names",
    "load_fabrics",
    "register_fabric",
]

DEFAULT_FABRIC = "cotton"


@dataclass(frozen=True)
class Fabric:
    """One fabric: a diamond-buckling measurement and the lambda it gives (Eq. 7).

    Attributes
    ----------
    name : the library name (lower case).
    R0 : radius of the measured tube, cm.
    n0 : diamonds observed around it.
    description : free text.

    Examples
    --------
    Six diamonds around a 4 cm tube (Eq. 7):

    >>> f = Fabric("poplin", 4.0, 6)
    >>> round(f.lam, 4)
    0.2679
    """

    name: str
    R0: float
    n0: int
    description: str = ""

    @property
    def lam(self) -> float:
        """lambda = sqrt(R0) (1 - cos(pi/n0)), cm^0.5 (Eq. 7)."""
        return float(fabric_lambda(self.R0, self.n0))


_BUILTIN = (
    Fabric("silk", 4.0, 8, "silk crepe de chine, very thin and soft"),
    Fabric("cotton", 4.0, 6, "cotton shirting (poplin), the default"),
    Fabric("linen", 4.0, 5, "medium-weight linen"),
    Fabric("jersey", 4.0, 7, "cotton jersey knit"),
    Fabric("wool", 4.0, 4, "wool suiting / flannel"),
    Fabric("denim", 4.0, 3, "12 oz denim, thick and stiff"),
)

_LIBRARY: dict[str, Fabric] = {f.name: f for f in _BUILTIN}
_ALIASES = {"cotton_shirting": "cotton", "shirting": "cotton", "knit": "jersey"}


def fabric_names() -> list[str]:
    """Names of the known fabrics (built in and registered), sorted.

    Examples
    --------
    >>> {"cotton", "denim", "silk"} <= set(fabric_names())
    True
    """
    return sorted(_LIBRARY)


def fabric(name: str = DEFAULT_FABRIC) -> Fabric:
    """The fabric called ``name`` (case-insensitive; default ``"cotton"``).

    Raises
    ------
    InputError naming the unknown fabric and listing the known ones.

    Examples
    --------
    >>> fabric("Shirting").name, fabric("cotton").n0
    ('cotton', 6)
    >>> fabric("denim").lam > fabric("silk").lam  # thicker cloth, fewer diamonds
    True
    """
    key = str(name).strip().lower()
    key = _ALIASES.get(key, key)
    if key not in _LIBRARY:
        raise InputError(f"unknown fabric {name!r}; known fabrics: {', '.join(fabric_names())}")
    return _LIBRARY[key]


def register_fabric(name: str, R0: float, n0: int, description: str = "") -> Fabric:
    """Add (or replace) a fabric measured as n0 diamonds around a tube of radius R0 cm.

    Raises
    ------
    ValueError if the name is empty, R0 is not a positive finite number or n0 is not an
    integer >= 2.

    Examples
    --------
    >>> f = register_fabric("Doc_Satin", 4.0, 8, "duchess satin")
    >>> f.name, fabric("doc_satin") == f
    ('doc_satin', True)
    >>> register_fabric("doc_satin", 4.0, 1)
    Traceback (most recent call last):
    ...
    ValueError: n0 must be an integer >= 2 (diamonds around), got 1
    """
    key = str(name).strip().lower()
    if not key:
        raise ValueError("name must be a non-empty string")
    try:
        R0f = float(R0)
    except (TypeError, ValueError):
        raise ValueError(f"R0 must be a number (cm), got {R0!r}") from None
    if not math.isfinite(R0f) or R0f <= 0:
        raise ValueError(f"R0 must be finite and > 0 cm, got {R0!r}")
    if isinstance(n0, bool) or not float(n0).is_integer() or int(n0) < 2:
        raise ValueError(f"n0 must be an integer >= 2 (diamonds around), got {n0!r}")
    f = Fabric(key, R0f, int(n0), str(description))
    _LIBRARY[key] = f
    return f


def load_fabrics(path: str | Path) -> list[Fabric]:
    """Register every fabric of a JSON file ``{name: {"R0": cm, "n0": int, ...}}``.

    Returns the fabrics registered, in file order.

    Raises
    ------
    InputError (naming the file) if the file cannot be read or an entry is malformed.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp) / "fabrics.json"
    ...     _ = path.write_text('{"doc_tweed": {"R0": 4.0, "n0": 3}}')
    ...     [(f.name, f.n0) for f in load_fabrics(path)]
    [('doc_tweed', 3)]
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(f"cannot read fabric library: {exc}", file=str(path)) from None
    if not isinstance(data, dict):
        raise InputError("fabric library must be a JSON object {name: {R0, n0}}", file=path)
    out = []
    for name, entry in data.items():
        if not isinstance(entry, dict) or "R0" not in entry or "n0" not in entry:
            raise InputError(f"fabric {name!r} needs 'R0' (cm) and 'n0'", file=str(path))
        try:
            out.append(
                register_fabric(name, entry["R0"], entry["n0"], entry.get("description", ""))
            )
        except ValueError as exc:
            raise InputError(f"fabric {name!r}: {exc}", file=str(path)) from None
    return out
