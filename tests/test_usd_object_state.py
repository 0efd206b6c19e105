"""usdgarment.usd.object_state: any picklable state as USD and back, bit for bit."""

from dataclasses import dataclass

import numpy as np
import pytest
import scipy.sparse as sp
from pxr import Sdf

from usdgarment.usd.object_state import StateError, read_object_state, write_object_state


@dataclass(frozen=True, eq=False)
class Frozen:
    name: str
    values: np.ndarray
    shape: tuple


class Slotted:
    __slots__ = ("a", "b")

    def __init__(self, a, b):
        self.a, self.b = a, b


class WithState:
    """Drops a cache on pickling and counts how often its state was set."""

    def __init__(self):
        self.data = np.arange(5.0)
        self.cache = object()
        self.restored = 0

    def __getstate__(self):
        return {**self.__dict__, "cache": None}

    def __setstate__(self, state):
        self.__dict__.update(state)
        self.restored += 1


class Node:
    def __init__(self):
        self.parent = None
        self.children = []


# The classes above are in this test module: allowed besides the defaults.
ALLOWED = ("usdgarment", "numpy", "scipy", Node.__module__.split(".")[0])


def _round_trip(obj, tmp_path, externals=None, fmt=".usdc"):
    layer = Sdf.Layer.CreateAnonymous(fmt)
    write_object_state(layer, "/Root", obj, externals=externals)
    path = tmp_path / f"state{fmt}"
    layer.Export(str(path))
    layer = Sdf.Layer.OpenAsAnonymous(str(path))
    return read_object_state(layer, "/Root", externals=externals, allowed=ALLOWED)


def test_arrays_come_back_with_their_dtype_shape_order_and_bits(tmp_path):
    rng = np.random.default_rng(3)
    arrays = {
        "f8_n3": rng.normal(size=(7, 3)),
        "f8_n2": rng.normal(size=(4, 2)),
        "f8_4d": rng.normal(size=(2, 3, 5, 3)),
        "mat": rng.normal(size=(6, 4, 4)),
        "f4_n3": rng.normal(size=(5, 3)).astype(np.float32),
        "i4_n3": rng.integers(-9, 9, size=(5, 3)).astype(np.int32),
        "i8": rng.integers(-(2**62), 2**62, size=(3, 8)),
        "u1": rng.integers(0, 255, size=11).astype(np.uint8),
        "b": rng.random(9) > 0.5,
        "empty": np.zeros((0, 3)),
        "zero_d": np.array(2.5),
        "fortran": np.asfortranarray(rng.normal(size=(5, 4))),
        "tiny": np.array([np.nextafter(0.0, 1.0), -0.0, np.inf, np.nan]),
    }
    back = _round_trip(arrays, tmp_path)
    assert list(back) == list(arrays)
    for name, a in arrays.items():
        b = back[name]
        assert b.dtype == a.dtype and b.shape == a.shape, name
        assert b.tobytes(order="A") == a.tobytes(order="A"), name
        assert b.flags.f_contiguous == a.flags.f_contiguous, name


def test_plain_values_containers_and_numpy_scalars(tmp_path):
    obj = {
        "none": None,
        "flag": False,
        "big": 2**62,
        "x": 0.1,
        "s": "skirt",
        "t": (1, "a", None, (2.0,)),
        "l": [1, [2, [3]]],
        "by_int": {3: "three", -1: "minus"},
        "set": {"b", "a"},
        "frozen": frozenset({2, 1}),
        "f64": np.float64(1.0) / 3.0,
        "i64": np.int64(-7),
    }
    back = _round_trip(obj, tmp_path)
    assert back == obj
    assert type(back["f64"]) is np.float64 and type(back["i64"]) is np.int64
    assert type(back["t"]) is tuple and type(back["frozen"]) is frozenset


def test_objects_dataclasses_slots_setstate_and_sparse(tmp_path):
    W = sp.random(20, 7, density=0.3, random_state=1, format="csr")
    obj = [Frozen("a", np.arange(3.0), (2, 3)), Slotted(1, np.ones(2)), WithState(), W]
    frozen, slotted, state, W2 = _round_trip(obj, tmp_path)
    assert isinstance(frozen, Frozen) and frozen.name == "a" and frozen.shape == (2, 3)
    np.testing.assert_array_equal(frozen.values, [0.0, 1.0, 2.0])
    assert slotted.a == 1 and np.array_equal(slotted.b, np.ones(2))
    assert state.cache is None and state.restored == 1  # through __setstate__, no __init__
    assert isinstance(W2, sp.csr_matrix) and W2.shape == W.shape
    np.testing.assert_array_equal((W2 @ np.arange(7.0)), (W @ np.arange(7.0)))


def test_shared_objects_and_cycles_stay_shared(tmp_path):
    a = np.arange(4.0)
    t = (1, 2)
    root = Node()
    child = Node()
    child.parent = root
    root.children = [child, child]
    loop: list = []
    loop.append(loop)
    obj = {"x": a, "y": a, "t1": t, "t2": t, "tree": root, "loop": loop}
    back = _round_trip(obj, tmp_path)
    assert back["loop"][0] is back["loop"]
    assert back["x"] is back["y"]
    assert back["t1"] is back["t2"]
    tree = back["tree"]
    assert tree.children[0] is tree.children[1]
    assert tree.children[0].parent is tree


def test_externals_are_written_by_name_and_given_back(tmp_path):
    body = Frozen("body", np.arange(1000.0), ())
    obj = Node()
    obj.parent = body
    obj.children = [body]
    layer = Sdf.Layer.CreateAnonymous(".usda")
    write_object_state(layer, "/Root", obj, externals={"body": body})
    assert "1000" not in layer.ExportToString() and "999" not in layer.ExportToString()
    other = Frozen("other body", np.zeros(1), ())
    back = read_object_state(layer, "/Root", externals={"body": other}, allowed=ALLOWED)
    assert back.parent is other and back.children[0] is other
    with pytest.raises(StateError, match="external object 'body' was not given"):
        read_object_state(layer, "/Root", allowed=ALLOWED)


def test_the_same_object_gives_the_same_bytes(tmp_path):
    obj = {"a": np.arange(10.0), "b": [Frozen("x", np.ones((2, 3)), (1,))]}
    paths = []
    for name in ("a", "b"):
        layer = Sdf.Layer.CreateAnonymous(".usdc")
        write_object_state(layer, "/Root", obj)
        paths.append(tmp_path / f"{name}.usdc")
        layer.Export(str(paths[-1]))
    assert paths[0].read_bytes() == paths[1].read_bytes()


def test_what_cannot_be_recorded_is_named():
    layer = Sdf.Layer.CreateAnonymous(".usda")
    with pytest.raises(StateError, match=r"/Root\['f'\]: cannot record"):
        write_object_state(layer, "/Root", {"f": lambda: 0})
    layer = Sdf.Layer.CreateAnonymous(".usda")
    with pytest.raises(StateError, match=r"/Root\[0\]: arrays of dtype object"):
        write_object_state(layer, "/Root", [np.array([None, 1], dtype=object)])
    layer = Sdf.Layer.CreateAnonymous(".usda")
    with pytest.raises(StateError, match="does not fit in 64 bits"):
        write_object_state(layer, "/Root", [2**70])


def test_only_allowed_modules_are_imported(tmp_path):
    layer = Sdf.Layer.CreateAnonymous(".usda")
    write_object_state(layer, "/Root", Node())
    spec = layer.GetPrimAtPath("/Root")
    info = dict(spec.customData["usdgarment"])
    info["type"] = "os:system"
    spec.customData = {"usdgarment": info}
    with pytest.raises(StateError, match="not among the allowed"):
        read_object_state(layer, "/Root", allowed=("usdgarment",))
    with pytest.raises(StateError, match="no recorded object state"):
        read_object_state(layer, "/Elsewhere")
