"""The approved garment's posing state as a USD layer: ``OUTDIR/dressing.usdc``.

``usdgarment process`` records here the :class:`usdgarment.dress.Dressing` it posed its
folds with (control meshes, rest lengths, skin weights, patterns, settings: the whole
object state, written generically by :func:`write_object_state`), so that ``bake`` poses
the very garment that was approved, on any machine, without running sketch, develop or
flatten again. The body and its distance field are not in the layer: the body is read
again from the input stage (its rest mesh is checked against the recorded fingerprint)
and the field is a pure function of it (distance-field cache, or rebuilt).

The layer is referenced by nothing: ``scene.usda`` does not compose it. Its root
``/Dressing`` is a Scope of purpose guide (not renderable), cm, Y up; the layer's
``customLayerData["usdgarment"]`` holds what made it (``settings``: input, sketch,
iterations, fabric, folds options; ``body``: file, prim and fingerprint of the body;
``voxel``: the distance field's voxel, cm; ``code``: a hash of the source of each
usdgarment module whose classes it holds, see :func:`changed_code`).
"""

from collections.abc import Mapping
from pathlib import Path

from pxr import Sdf, UsdGeom

from usdgarment.errors import InputError
from usdgarment.usd.object_state import StateError, read_object_state, write_object_state
from usdgarment.usd.write_garment import _new_layer

DRESSING_FILE = "dressing.usdc"
DRESSING_PATH = "/Dressing"


def write_dressing(path: Path, dressing, *, custom: Mapping[str, object]) -> None:
    """Write ``dressing`` (a :class:`usdgarment.dress.Dressing`, before any pose) to
    ``path``, its ``body`` and ``field`` left out; ``custom``: the layer's
    ``customLayerData["usdgarment"]`` (see the module docstring)."""
    layer = _new_layer(Path(path).suffix or ".usdc")
    classes = write_object_state(
        layer, DRESSING_PATH, dressing, externals={"body": dressing.body, "field": dressing.field}
    )
    layer.customLayerData = {"usdgarment": {**dict(custom), "code": code_fingerprint(classes)}}
    root = layer.GetPrimAtPath(DRESSING_PATH)
    purpose = Sdf.AttributeSpec(
        root, UsdGeom.Tokens.purpose, Sdf.ValueTypeNames.Token, Sdf.VariabilityUniform
    )
    purpose.default = UsdGeom.Tokens.guide
    layer.defaultPrim = DRESSING_PATH.lstrip("/")
    layer.Export(str(path))


# The packages whose every module poses a recorded dressing (most of them hold functions
# only, which the recorded state does not name).
POSING_PACKAGES = ("usdgarment.dress", "usdgarment.folds", "usdgarment.geometry")


def posing_modules() -> list[str]:
    """The module names of :data:`POSING_PACKAGES` (their packages' ``__init__`` too)."""
    import importlib
    import pkgutil

    out = []
    for name in POSING_PACKAGES:
        package = importlib.import_module(name)
        out.append(name)
        out += [f"{name}.{m.name}" for m in pkgutil.iter_modules(package.__path__)]
    return out


def code_fingerprint(classes) -> dict[str, str]:
    """{module: SHA-256 of its source, 16 hex digits} of the usdgarment modules whose
    classes a recorded object holds (``module:qualname`` names) and of every module of
    :data:`POSING_PACKAGES`: what says that a layer was written by other code than the
    one reading it.

    Example: ``"usdgarment.dress.collisions" in code_fingerprint([])`` is True.
    """
    import hashlib
    import importlib.util

    out = {}
    names = {c.partition(":")[0] for c in classes} | set(posing_modules())
    for module in sorted(names):
        if module.split(".")[0] != "usdgarment":
            continue
        spec = importlib.util.find_spec(module)  # the file, without running the module
        if spec is None or spec.origin is None:
            raise ImportError(f"no module {module}")
        source = Path(spec.origin).read_bytes()
        out[module] = hashlib.sha256(source).hexdigest()[:16]
    return out


def changed_code(info: Mapping[str, object]) -> list[str]:
    """The modules of a dressing layer's ``code`` fingerprint (:func:`read_dressing_info`)
    whose source differs here (or that are gone): empty when it was written by this code."""
    recorded = dict(info.get("code", {}))
    try:
        now = code_fingerprint(f"{m}:" for m in recorded)
    except ImportError:
        return sorted(recorded)
    return sorted(m for m, h in recorded.items() if now.get(m) != h)


def read_dressing_info(path: Path) -> dict:
    """The ``customLayerData["usdgarment"]`` of a dressing layer, as plain dicts.

    Raises
    ------
    InputError
        When ``path`` is missing or is not a dressing layer.
    """
    layer = _open(path)
    data = dict(layer.customLayerData).get("usdgarment")
    if not data or layer.GetPrimAtPath(DRESSING_PATH) is None:
        raise InputError(
            "not a dressing layer written by usdgarment process (no /Dressing); "
            "run usdgarment process again",
            file=str(path),
        )
    return _plain(data)


def read_dressing(path: Path, *, body, field):
    """The :class:`usdgarment.dress.Dressing` recorded at ``path``, rebuilt without its
    ``__init__``, with ``body`` and ``field`` (the same body's distance field) put back.

    Raises
    ------
    InputError
        When the layer is missing, unreadable, or records something this usdgarment
        cannot rebuild (written by another version: process again).
    """
    from usdgarment.dress import Dressing

    layer = _open(path)
    try:
        dressing = read_object_state(
            layer, DRESSING_PATH, externals={"body": body, "field": field}
        )
    except (StateError, ValueError, KeyError) as error:
        raise InputError(
            f"the recorded garment cannot be rebuilt ({error}); run usdgarment process again",
            file=str(path),
            prim=DRESSING_PATH,
        ) from None
    if not isinstance(dressing, Dressing):
        raise InputError(
            f"{DRESSING_PATH} records a {type(dressing).__name__}, not a Dressing",
            file=str(path),
            prim=DRESSING_PATH,
        )
    return dressing


def _open(path: Path) -> Sdf.Layer:
    path = Path(path)
    if not path.is_file():
        raise InputError(
            f"the approved garment's {DRESSING_FILE} is missing beside it; run usdgarment "
            "process again (an OUTDIR written before garments were recorded)",
            file=str(path),
        )
    # Read from disk each time, not the registry's copy (stale after a new process run).
    layer = Sdf.Layer.OpenAsAnonymous(str(path))
    if layer is None:
        raise InputError("cannot be read as a USD layer", file=str(path))
    return layer


def _plain(value):
    if hasattr(value, "items"):
        return {str(k): _plain(v) for k, v in value.items()}
    return value
