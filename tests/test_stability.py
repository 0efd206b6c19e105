"""The same garment on every machine: float noise far below the sketch's grid (another
CPU, a unit conversion, float32 storage) changes no face count and Table 1 by less than
1 % (discrete decisions are taken on quantised values with tolerances).

The three perturbations of an input, applied to the body's points and every stroke point
as read (in cm, Y up):

- ``jitter``: a uniform random offset of at most 1e-6 cm per coordinate;
- ``float32``: the body's points rounded to float32;
- ``metres``: what a copy of the stage in metres and Z up reads back as: the points
  turned and scaled into that stage's frame, stored as float32 (USD's ``point3f``) and
  converted back with ``usdgarment.usd.convert.stage_conversion``.
"""

import dataclasses

import numpy as np
import pytest

from usdgarment._resources import resource_dir
from usdgarment.body import DistanceField
from usdgarment.sketch import sketch_garment
from usdgarment.sketch._geometry import QUANTUM, quantise
from usdgarment.usd import read_scene
from usdgarment.usd.convert import stage_conversion

EXAMPLES = [
    "skirt",
    "shirt",
    "bra",
    "miniskirt",
    "pantleg",
    "skirt_nodarts",
    "longsleeve",
    "trouserleg",
]
MODES = ("jitter", "float32", "metres")


def _metres_z_up(P: np.ndarray) -> np.ndarray:
    """P (k,2|3) cm, Y up, as read back from a metres, Z-up stage storing float32."""
    C, C_inv = stage_conversion(1.0, "Z")
    P3 = np.column_stack([P, np.zeros(len(P))]) if P.shape[1] == 2 else P
    stage = (np.column_stack([P3, np.ones(len(P3))]) @ C_inv)[:, :3].astype(np.float32)
    back = (np.column_stack([stage.astype(np.float64), np.ones(len(P3))]) @ C)[:, :3]
    return back[:, : P.shape[1]]


def perturbed(scene, mode: str, seed: int = 0):
    """(body points (n,3), sketch) of ``scene``'s first sketch under a perturbation."""
    rng = np.random.default_rng(seed)
    body, sketch = scene.body, scene.sketches[0]
    if mode == "jitter":

        def move(P):
            return P + rng.uniform(-1e-6, 1e-6, P.shape)

        points = move(body.points)
    elif mode == "float32":

        def move(P):
            return P

        points = body.points.astype(np.float32).astype(np.float64)
    elif mode == "metres":
        move = _metres_z_up
        points = _metres_z_up(body.points)
    else:
        raise ValueError(mode)
    strokes = tuple(
        dataclasses.replace(s, points=move(np.asarray(s.points, np.float64)))
        for s in sketch.strokes
    )
    return points, dataclasses.replace(sketch, strokes=strokes)


@pytest.fixture(scope="module")
def skirt():
    return read_scene(resource_dir("examples") / "skirt" / "skirt.usda")


def _faces_per_panel(points, sketch, faces):
    field = DistanceField.from_mesh(points, faces, voxel=1.0)
    g = sketch_garment(sketch, field, body_points=points)
    return dict(zip(g.panel_names, np.bincount(g.panel).tolist(), strict=True))


def test_quantise_rounds_noise_away():
    P = np.array([[12.345, -67.891], [0.0, 106.5]])
    noisy = P + np.array([[3e-6, -4e-6], [1e-7, -2e-6]])
    assert np.array_equal(quantise(noisy), quantise(P))
    assert np.abs(quantise(P) - P).max() <= 0.5 * QUANTUM + 1e-12


def test_bundled_strokes_lie_on_the_grid(skirt):
    """Authored on a 1e-3 cm grid, far from the rounding boundaries of the 1e-4 grid."""
    for s in skirt.sketches[0].strokes:
        P = np.asarray(s.points, np.float64)
        assert np.abs(P - np.round(P, 3)).max() < 1e-5, s.prim


@pytest.mark.slow
def test_skirt_jittered_keeps_its_faces(skirt):
    base = _faces_per_panel(skirt.body.points, skirt.sketches[0], skirt.body.faces)
    points, sketch = perturbed(skirt, "jitter", seed=1)
    assert _faces_per_panel(points, sketch, skirt.body.faces) == base


def _table(report_or_result):
    r = report_or_result
    faces = {}
    for p in range(len(r.garment.panel_names)):
        faces[r.garment.panel_names[p]] = int(np.count_nonzero(r.garment.panel == p))
    before = {b.name: b.stretch - 1.0 for b in r.before}
    after = {a.name: a.stretch - 1.0 for a in r.after}
    return faces, before, after


@pytest.mark.slow
@pytest.mark.parametrize("name", EXAMPLES)
def test_example_is_stable_under_float_noise(name, monkeypatch):
    """Same faces per panel, Table 1's (L2 - 1) before and after within 1 %."""
    import usdgarment.usd as usd_package
    from usdgarment.pipeline import run

    path = resource_dir("examples") / name / f"{name}.usda"
    scene = read_scene(path)
    base = _table(run(path))
    for mode in MODES:
        points, sketch = perturbed(scene, mode)
        if np.array_equal(points, scene.body.points) and all(
            np.array_equal(quantise(a.points), quantise(b.points))
            for a, b in zip(sketch.strokes, scene.sketches[0].strokes, strict=True)
        ):
            continue  # the same input as the pipeline sees it (float32 points stay put)
        noisy = dataclasses.replace(
            scene, body=dataclasses.replace(scene.body, points=points), sketches=(sketch,)
        )
        monkeypatch.setattr(usd_package, "read_scene", lambda _path, noisy=noisy: noisy)
        faces, before, after = _table(run(path))
        assert faces == base[0], (mode, faces, base[0])
        for got, want, what in ((before, base[1], "before"), (after, base[2], "after")):
            for panel, value in want.items():
                assert got[panel] == pytest.approx(value, rel=0.01), (mode, what, panel)


class _NoisyField:
    """A distance field off by a smooth function of up to ``eps`` cm (what float noise in
    the body's points does to its distances: they are 1-Lipschitz in the points)."""

    def __init__(self, field, eps, seed):
        rng = np.random.default_rng(seed)
        self._field, self._eps = field, eps
        self._k = rng.uniform(0.2, 0.6, 3)
        self._phase = rng.uniform(0.0, 2.0 * np.pi)
        self.bounds = field.bounds

    def sample(self, P):
        P = np.asarray(P, np.float64)
        return self._field.sample(P) + self._eps * np.sin(P @ self._k + self._phase)


def test_contour_vertices_do_not_follow_field_noise(capsule_arrays):
    """Triangle's loop vertices are a function of the strokes: noise on every distance
    the sketch samples (1e-6 cm) leaves them bit for bit the same."""
    import importlib

    sg = importlib.import_module("usdgarment.sketch.sketch_garment")
    from usdgarment.sketch import body_view, chain_contour, classify_contour
    from usdgarment.sketch.strokes import Sketch, Stroke

    c = capsule_arrays
    field = DistanceField.from_mesh(c.points, c.faces, voxel=1.5)
    side = np.array([(16.8, 104.0), (19.0, 96.0), (19.8, 88.0), (21.0, 74.0), (23.0, 60.0)])
    strokes = (
        Stroke("/S/waist", "contour", "front", np.array([(-16.8, 104.0), (16.8, 104.0)])),
        Stroke("/S/left", "contour", "front", side),
        Stroke("/S/hem", "contour", "front", np.array([(23.0, 60.0), (-23.0, 60.0)])),
        Stroke("/S/right", "contour", "front", side[::-1] * [-1.0, 1.0]),
    )
    sketch = Sketch("/S", "t.usda", "S", strokes)
    pieces = chain_contour(sketch)
    loops = []
    for f in (field, *(_NoisyField(field, 1e-6, seed) for seed in (1, 2, 3, 4))):
        view = body_view(f, [-40.0, 40.0], [40.0, 120.0], spacing=1.5)
        sil = classify_contour(pieces, view)
        loops.append(sg._resample_contour(pieces, sil, view, f, 0.5, 2.5, True))
    for other in loops[1:]:
        assert np.array_equal(other[0], loops[0][0])
        assert np.array_equal(other[2], loops[0][2])
        assert np.abs(other[1] - loops[0][1]).max() < 1e-3  # distances stay continuous
    assert np.array_equal(loops[0][0], quantise(loops[0][0]))


def test_spacing_is_round_towards_silhouettes():
    import importlib

    spacing = importlib.import_module("usdgarment.sketch.sketch_garment")._spacing
    u = spacing(10, (True, True))
    assert u[0] == 0.0 and np.all(np.diff(u) > 0) and u[-1] < 1.0
    steps = np.diff(np.r_[u, 1.0])
    assert steps[0] < 0.5 * steps[5] and steps[-1] < 0.5 * steps[5]  # fine at both ends
    assert np.allclose(steps, steps[::-1])  # symmetric
    one = np.diff(np.r_[spacing(10, (True, False)), 1.0])
    assert one[0] < one[-1]
    assert np.allclose(spacing(8, (False, False)), np.arange(8) / 8)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["skirt", "shirt"])
def test_a_metres_z_up_stage_gives_the_same_garment(tmp_path, name):
    """The example written as a real stage in metres, Z up (body and strokes through the
    USD writers, read back through the unit and axis conversion): the same faces per panel
    and Table 1's "before" (L2 - 1) within 1 %."""
    from example_copies import metres_z_up_copy

    import usdgarment as ug

    src = ug.example(name)
    copy = metres_z_up_copy(name, tmp_path, iterations=0)
    assert 'upAxis = "Z"' in copy.read_text()
    a = ug.make_garment(ug.load(src), iterations=0).table1
    b = ug.make_garment(ug.load(copy), iterations=0).table1
    assert [r["faces"] for r in a] == [r["faces"] for r in b]
    for x, y in zip(a, b, strict=True):
        assert (y["stretch_before"] - 1.0) == pytest.approx(x["stretch_before"] - 1.0, rel=0.01)
