"""A Python object's pickle state as USD scene description, and the object rebuilt from it.

What ``pickle`` would save of an object (``__reduce_ex__(2)``: its class and its
``__getstate__``, recursively) is written as a tree of ``Scope`` prims in an Sdf layer,
so a precompute object such as :class:`usdgarment.dress.Dressing` is recorded in USD
generically, whatever arrays and nested objects it holds now or gains later:

- an object, list, tuple, dict or set is a prim; its customData ``usdgarment`` holds
  ``kind`` (``object``, ``list``, ``tuple``, ``dict``, ``set``, ``frozenset``), ``type``
  (``module:qualname`` of an object's class), ``order`` (its slots in order: attribute
  names of an object, ``i0``, ``i1``... of a container), the plain values (bool, int,
  float, str) in ``values``, the slots holding None in ``none``, a dict's keys in
  ``keys``, shared references in ``refs`` and the caller's external objects in
  ``externals``;
- every numpy array (and numpy scalar) is an attribute ``state:<slot>`` of the matching
  USD type (float64 -> double, int64 -> int64, ...; (n,2|3|4) float64 / float32 / int32
  as the vector types, (n,4,4) float64 as matrix4d), with its exact dtype, shape and
  memory order in the attribute's customData, so the values come back bit for bit;
- an object met a second time (two names for one array, a tuple shared by two objects)
  is written once and referenced by its path, so the rebuilt objects share it too;
- objects the caller names in ``externals`` (a body, a distance field: things rebuilt
  from elsewhere) are written as their name and supplied again when reading.

Rebuilding makes each object with ``cls.__new__(cls)`` and gives it its state
(``__setstate__`` where the class has one, else its ``__dict__`` and slots), as
``pickle`` does: the class's ``__init__`` is never called. Classes are only looked up in
the modules of ``allowed`` (usdgarment, numpy, scipy by default): a layer cannot make
Python import or call anything else.
"""

from __future__ import annotations

import copyreg
import importlib
import types
from collections.abc import Mapping, Sequence

import numpy as np
from pxr import Sdf, Vt

STATE_KEY = "usdgarment"
ATTR_PREFIX = "state:"
DEFAULT_ALLOWED = ("usdgarment", "numpy", "scipy")

_NOT_RECORDED = (
    types.FunctionType,
    types.BuiltinFunctionType,
    types.MethodType,
    types.ModuleType,
    type,
)
_CONTAINERS = {list: "list", tuple: "tuple", dict: "dict", set: "set", frozenset: "frozenset"}

# dtype -> (scalar array type, {last dim: vector array type}) of USD.
_ARRAY_TYPES = {
    np.dtype(np.float64): (
        (Sdf.ValueTypeNames.DoubleArray, Vt.DoubleArray),
        {
            2: (Sdf.ValueTypeNames.Double2Array, Vt.Vec2dArray),
            3: (Sdf.ValueTypeNames.Double3Array, Vt.Vec3dArray),
            4: (Sdf.ValueTypeNames.Double4Array, Vt.Vec4dArray),
        },
    ),
    np.dtype(np.float32): (
        (Sdf.ValueTypeNames.FloatArray, Vt.FloatArray),
        {
            2: (Sdf.ValueTypeNames.Float2Array, Vt.Vec2fArray),
            3: (Sdf.ValueTypeNames.Float3Array, Vt.Vec3fArray),
            4: (Sdf.ValueTypeNames.Float4Array, Vt.Vec4fArray),
        },
    ),
    np.dtype(np.int32): (
        (Sdf.ValueTypeNames.IntArray, Vt.IntArray),
        {
            2: (Sdf.ValueTypeNames.Int2Array, Vt.Vec2iArray),
            3: (Sdf.ValueTypeNames.Int3Array, Vt.Vec3iArray),
            4: (Sdf.ValueTypeNames.Int4Array, Vt.Vec4iArray),
        },
    ),
    np.dtype(np.int64): ((Sdf.ValueTypeNames.Int64Array, Vt.Int64Array), {}),
    np.dtype(np.uint32): ((Sdf.ValueTypeNames.UIntArray, Vt.UIntArray), {}),
    np.dtype(np.uint64): ((Sdf.ValueTypeNames.UInt64Array, Vt.UInt64Array), {}),
    np.dtype(np.uint8): ((Sdf.ValueTypeNames.UCharArray, Vt.UCharArray), {}),
    np.dtype(np.bool_): ((Sdf.ValueTypeNames.BoolArray, Vt.BoolArray), {}),
}
_MATRIX = (Sdf.ValueTypeNames.Matrix4dArray, Vt.Matrix4dArray)


class StateError(TypeError):
    """An object (or a layer) that cannot be written (read) as object state; the message
    names the slot path."""


def write_object_state(
    layer: Sdf.Layer,
    path: str,
    obj: object,
    *,
    externals: Mapping[str, object] | None = None,
) -> list[str]:
    """Write ``obj``'s state as the prim ``path`` (a Scope) and prims below it in ``layer``;
    return the classes written (``module:qualname``, sorted).

    Parameters
    ----------
    layer : the layer to author in (its other content is left alone).
    path : absolute prim path of the root, e.g. ``"/Dressing"``; must not exist yet.
    obj : an object that pickles with the default protocol (``__getstate__`` /
        ``__dict__`` / ``__slots__``), holding plain values, numpy arrays, lists, tuples,
        dicts, sets and such objects.
    externals : name -> object; wherever one of these objects is met (by identity) only
        its name is written (the reader supplies it).

    Raises
    ------
    StateError
        For a value that cannot be recorded (a lambda, an object array, an open file...).
    """
    writer = _Writer(layer, dict(externals or {}))
    writer.node(Sdf.Path(path), obj, path)
    return sorted(writer.classes)


def read_object_state(
    layer: Sdf.Layer,
    path: str,
    *,
    externals: Mapping[str, object] | None = None,
    allowed: Sequence[str] = DEFAULT_ALLOWED,
) -> object:
    """The object written at ``path`` by :func:`write_object_state`, rebuilt.

    ``externals``: the objects for the names written in their place (every name the layer
    uses must be given). ``allowed``: top-level modules whose classes may be rebuilt.

    Raises
    ------
    StateError
        For a prim that is not such a record, an unknown external name, or a class
        outside ``allowed``.
    """
    reader = _Reader(layer, dict(externals or {}), tuple(allowed))
    spec = layer.GetPrimAtPath(path)
    if spec is None or STATE_KEY not in spec.customData:
        raise StateError(f"{path}: no recorded object state in {layer.identifier}")
    return reader.node(spec)


class _Writer:
    def __init__(self, layer: Sdf.Layer, externals: dict):
        self.layer = layer
        self.externals = {id(v): k for k, v in externals.items()}
        self.memo: dict[int, str] = {}
        self.alive: list[object] = []  # keeps memoised temporaries alive (ids stay unique)
        self.classes: set[str] = set()

    def remember(self, obj, where: str) -> None:
        self.memo[id(obj)] = where
        self.alive.append(obj)

    def node(self, prim_path: Sdf.Path, obj, where: str) -> None:
        kind, type_name, slots, setstate_slots = self.describe(obj, where)
        spec = Sdf.CreatePrimInLayer(self.layer, prim_path)
        spec.specifier = Sdf.SpecifierDef
        spec.typeName = "Scope"
        self.remember(obj, str(prim_path))
        info: dict = {"kind": kind}
        if type_name:
            info["type"] = type_name
            self.classes.add(type_name)
        order, values, none, keys, refs, ext = [], {}, [], {}, {}, {}
        for slot, key, value in slots:
            if not Sdf.Path.IsValidIdentifier(slot):
                raise StateError(f"{where}: attribute name {slot!r} is not a USD identifier")
            order.append(slot)
            if key is not _NO_KEY:
                keys[slot] = _plain(key, f"{where}: dict key")
            if kind == "object":
                here = f"{where}.{slot}"
            else:
                here = f"{where}[{slot[1:] if key is _NO_KEY else repr(key)}]"
            if id(value) in self.externals:
                ext[slot] = self.externals[id(value)]
            elif value is None:
                none.append(slot)
            elif type(value) in (bool, int, float, str):  # not numpy's float64 (a float)
                values[slot] = _plain(value, here)
            elif id(value) in self.memo:
                refs[slot] = self.memo[id(value)]
            elif isinstance(value, np.ndarray | np.generic):
                self.array(spec, slot, value, here)
            else:
                self.node(prim_path.AppendChild(slot), value, here)
        info["order"] = Vt.StringArray(order)
        for name, d in (("values", values), ("keys", keys), ("refs", refs), ("externals", ext)):
            if d:
                info[name] = d
        if none:
            info["none"] = Vt.StringArray(none)
        if setstate_slots:
            info["slots"] = Vt.StringArray(setstate_slots)
        spec.customData = {STATE_KEY: info}

    def describe(self, obj, where: str):
        """(kind, type, [(slot, key, value)], names set as __slots__) of a non-plain value."""
        kind = _CONTAINERS.get(type(obj))
        if kind in ("list", "tuple"):
            return kind, "", [(f"i{i}", _NO_KEY, v) for i, v in enumerate(obj)], []
        if kind == "dict":
            return kind, "", [(f"i{i}", k, v) for i, (k, v) in enumerate(obj.items())], []
        if kind in ("set", "frozenset"):
            try:
                items = sorted(obj)  # iteration order of strings varies between runs
            except TypeError:
                raise StateError(f"{where}: a {kind} of unorderable items") from None
            return kind, "", [(f"i{i}", _NO_KEY, v) for i, v in enumerate(items)], []
        if isinstance(obj, _NOT_RECORDED):
            raise StateError(f"{where}: cannot record {obj!r} (a function or class)")
        try:
            reduced = obj.__reduce_ex__(2)
        except Exception as error:  # what pickle would refuse
            name = type(obj).__name__
            raise StateError(f"{where}: {name} cannot be recorded: {error}") from None
        if (
            not isinstance(reduced, tuple)
            or reduced[0] is not copyreg.__newobj__
            or len(reduced[1]) != 1
            or any(x is not None for x in reduced[3:5])
        ):
            raise StateError(
                f"{where}: {type(obj).__module__}.{type(obj).__qualname__} pickles "
                "through its own __reduce__, which is not recorded"
            )
        cls = reduced[1][0]
        state = reduced[2] if len(reduced) > 2 else None
        slot_state: dict = {}
        if isinstance(state, tuple) and len(state) == 2:
            state, slot_state = state
            slot_state = dict(slot_state or {})
        state = dict(state or {})
        if not isinstance(state, dict):
            raise StateError(f"{where}: the state of {cls.__qualname__} is not a dict")
        overlap = set(state) & set(slot_state)
        if overlap:
            raise StateError(f"{where}: {sorted(overlap)} both in __dict__ and __slots__")
        slots = [(k, _NO_KEY, v) for k, v in state.items()]
        slots += [(k, _NO_KEY, v) for k, v in slot_state.items()]
        return "object", f"{cls.__module__}:{cls.__qualname__}", slots, list(slot_state)

    def array(self, spec: Sdf.PrimSpec, slot: str, value, where: str) -> None:
        scalar = isinstance(value, np.generic)
        a = np.asarray(value)
        if not scalar:  # a numpy scalar is a value, not shared by identity
            self.remember(value, f"{spec.path}.{ATTR_PREFIX}{slot}")
        if a.dtype.byteorder not in ("=", "|") and a.dtype.itemsize > 1:
            a = a.astype(a.dtype.newbyteorder("="))
        if a.dtype not in _ARRAY_TYPES:
            raise StateError(f"{where}: arrays of dtype {a.dtype} are not recorded")
        order = "F" if a.ndim > 1 and a.flags.f_contiguous and not a.flags.c_contiguous else "C"
        (flat_type, flat_vt), vectors = _ARRAY_TYPES[a.dtype]
        if order == "C" and a.ndim == 3 and a.shape[1:] == (4, 4) and a.dtype == np.float64:
            type_name, vt, data = *_MATRIX, np.ascontiguousarray(a)
        elif order == "C" and a.ndim == 2 and a.shape[1] in vectors:
            type_name, vt = vectors[a.shape[1]]
            data = np.ascontiguousarray(a)
        else:
            type_name, vt = flat_type, flat_vt
            data = np.ascontiguousarray(a.ravel(order=order))
        attr = Sdf.AttributeSpec(spec, ATTR_PREFIX + slot, type_name, Sdf.VariabilityUniform, True)
        attr.default = vt.FromNumpy(data)
        attr.customData = {
            STATE_KEY: {
                "dtype": a.dtype.str,
                "shape": Vt.Int64Array([int(n) for n in a.shape]),
                "order": order,
                "scalar": scalar,
            }
        }


_NO_KEY = object()


def _plain(value, where: str):
    if type(value) is int and not -(2**63) <= value < 2**63:
        raise StateError(f"{where}: the integer {value} does not fit in 64 bits")
    if type(value) not in (bool, int, float, str):
        raise StateError(f"{where}: {value!r} is not a plain value (bool, int, float, str)")
    return value


class _Reader:
    def __init__(self, layer: Sdf.Layer, externals: dict, allowed: tuple[str, ...]):
        self.layer = layer
        self.externals = externals
        self.allowed = allowed
        self.memo: dict[str, object] = {}

    def node(self, spec: Sdf.PrimSpec):
        info = spec.customData.get(STATE_KEY)
        where = str(spec.path)
        if info is None:
            raise StateError(f"{where}: not a recorded object (no customData {STATE_KEY!r})")
        kind = info.get("kind")
        order = list(info.get("order", ()))
        values = dict(info.get("values", {}))
        keys = dict(info.get("keys", {}))
        refs = dict(info.get("refs", {}))
        ext = dict(info.get("externals", {}))
        none = set(info.get("none", ()))
        # Mutable results exist before their contents: a child may refer back to them.
        obj = {"list": list, "dict": dict, "set": set}.get(kind, lambda: None)()
        if kind == "object":
            cls = self.lookup(info.get("type", ""), where)
            obj = cls.__new__(cls)
        if obj is not None:
            self.memo[where] = obj
        items = []
        for slot in order:
            if slot in values:
                v = values[slot]
            elif slot in none:
                v = None
            elif slot in refs:
                if refs[slot] not in self.memo:
                    raise StateError(f"{where}.{slot}: reference to unknown {refs[slot]}")
                v = self.memo[refs[slot]]
            elif slot in ext:
                if ext[slot] not in self.externals:
                    raise StateError(
                        f"{where}.{slot}: the external object {ext[slot]!r} was not given"
                    )
                v = self.externals[ext[slot]]
            elif (ATTR_PREFIX + slot) in spec.attributes:
                v = self.array(spec.attributes[ATTR_PREFIX + slot])
            elif slot in spec.nameChildren:
                v = self.node(spec.nameChildren[slot])
            else:
                raise StateError(f"{where}: slot {slot!r} is missing")
            items.append((slot, v))
        if kind == "object":
            slot_names = set(info.get("slots", ()))
            state = {k: v for k, v in items if k not in slot_names}
            slot_state = {k: v for k, v in items if k in slot_names}
            setstate = getattr(obj, "__setstate__", None)
            if setstate is not None:
                setstate((state or None, slot_state) if slot_names else state)
            else:
                if state:
                    obj.__dict__.update(state)
                for k, v in slot_state.items():
                    object.__setattr__(obj, k, v)
            return obj
        if kind == "list":
            obj.extend(v for _, v in items)
            return obj
        if kind == "dict":
            obj.update((keys[k], v) for k, v in items)
            return obj
        if kind == "set":
            obj.update(v for _, v in items)
            return obj
        if kind == "tuple":
            obj = tuple(v for _, v in items)
        elif kind == "frozenset":
            obj = frozenset(v for _, v in items)
        else:
            raise StateError(f"{where}: unknown kind {kind!r}")
        self.memo[where] = obj
        return obj

    def array(self, attr: Sdf.AttributeSpec):
        info = attr.customData.get(STATE_KEY)
        where = str(attr.path)
        if info is None:
            raise StateError(f"{where}: not a recorded array (no customData {STATE_KEY!r})")
        dtype = np.dtype(info["dtype"])
        shape = tuple(int(n) for n in info["shape"])
        data = np.array(attr.default, dtype=dtype)
        a = data.reshape(shape, order=info.get("order", "C"))
        if info.get("order") == "F":
            a = np.asfortranarray(a)
        if info.get("scalar"):
            return a[()]
        self.memo[where] = a
        return a

    def lookup(self, name: str, where: str):
        module, _, qualname = name.partition(":")
        if module.split(".")[0] not in self.allowed or not qualname:
            raise StateError(f"{where}: class {name!r} is not among the allowed {self.allowed}")
        try:
            obj = importlib.import_module(module)
            for part in qualname.split("."):
                obj = getattr(obj, part)
        except (ImportError, AttributeError):
            raise StateError(f"{where}: no class {name!r} in this usdgarment") from None
        if not isinstance(obj, type):
            raise StateError(f"{where}: {name!r} is not a class")
        return obj
