"""Build the six example sketch stages of Table 1 (and ``longsleeve``) and their previews.

    .venv/bin/python examples/build_examples.py            # all seven
    .venv/bin/python examples/build_examples.py skirt bra  # some

Each ``examples/<name>/<name>.usda`` references the bundled mannequin by a relative path
(``@../../rigs/makehuman.usda@`` on ``/Mannequin``) and holds one ``GarmentSketch`` at
``/Sketches/<name>`` whose ``garment:body`` targets ``/Mannequin``. The strokes are placed
from the mannequin's real front-view outline (sampled from its rest mesh through the
distance field), so they follow its silhouette with a few centimetres of ease. Next to
each stage: ``<name>_strokes.png`` (the strokes over the body, front view) and
``<name>_garment.png`` (the rough garment of ``usdgarment.sketch.sketch_garment``, front
and side). See ``examples/README.md`` for the conventions.
"""

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pxr import Usd, UsdGeom  # noqa: E402

from usdgarment.body import DistanceField  # noqa: E402
from usdgarment.drawing import PANEL_RGB  # noqa: E402
from usdgarment.preview import render, save_png  # noqa: E402
from usdgarment.sketch import (  # noqa: E402
    body_view,
    chain_contour,
    classify_contour,
    sketch_garment,
)
from usdgarment.usd.read_body import read_body  # noqa: E402
from usdgarment.usd.read_sketch import read_sketches  # noqa: E402
from usdgarment.usd.write_sketch import write_sketch  # noqa: E402

RIG = ROOT / "rigs" / "makehuman.usda"
EXAMPLES = ROOT / "examples"
# (name, wrap, edgeLength cm) -- edgeLength chosen so the face counts match Table 1
SETTINGS = {
    "skirt": ("both", 1.995),
    "shirt": ("both", 1.894),
    "bra": ("front", 0.994),
    "miniskirt": ("both", 2.06),
    "pantleg": ("both", 3.607),
    "skirt_nodarts": ("both", 1.99),
    "longsleeve": ("both", 1.894),  # the shirt's edge length (not in Table 1)
    "trouserleg": ("both", 3.0),  # the pant leg to the ankle (not in Table 1)
}
STROKE_RGB = {"contour": (0.0, 0.0, 0.0), "seam": (0.85, 0.1, 0.1), "dart": (0.1, 0.3, 0.9)}
SILHOUETTE_RGB = (0.1, 0.6, 0.2)


class Outline:
    """The mannequin's front-view outline on a 1 cm grid (from its rest mesh)."""

    def __init__(self, view):
        self.v = view

    def _runs(self, mask, start, step):
        idx = np.flatnonzero(mask)
        if len(idx) == 0:
            return []
        cut = np.flatnonzero(np.diff(idx) > 1) + 1
        return [(start + step * r[0], start + step * r[-1]) for r in np.split(idx, cut)]

    def row(self, y):
        """Covered x runs at height y."""
        j = int(round((y - self.v.y0) / self.v.h))
        return self._runs(self.v.over[j], self.v.x0, self.v.h)

    def col(self, x, ymin=-1e9):
        """Covered y runs at abscissa x, above ymin."""
        i = int(round((x - self.v.x0) / self.v.h))
        ys = self.v.y0 + self.v.h * np.arange(self.v.over.shape[0])
        return self._runs(self.v.over[:, i] & (ys > ymin), self.v.y0, self.v.h)

    def torso_half(self, y):
        """Half width of the torso run (the run holding x = 0) at height y."""
        for a, b in self.row(y):
            if a <= 0 <= b:
                return max(-a, b)
        return None

    def hip_leg_outer(self, y):
        """Outer x of the right-hand (+x) leg or hip at height y (arms and hands left out)."""
        runs = [(a, b) for a, b in self.row(y) if b > 0 and a < 28]
        return max(min(b, 28.0) for a, b in runs)

    def leg_inner(self, y):
        """Inner x of the +x leg at height y (below the crotch)."""
        runs = [(a, b) for a, b in self.row(y) if a > 0 and a < 28]
        return min(a for a, b in runs)


# Developable-approximation iterations authored on each example (garment:iterations), with
# margin over the developability targets (L2 stretch <= 1.0015 and (L2 - 1) at least 3x smaller;
# docs/develop/): every panel of the Table 1 examples reaches 3.3x (tests with margin for
# another CPU). Gains of the nearly developable panels depend strongly on the mesh (the
# mini skirt's front went from x1.4 to x7.6 across equivalent contour spacings), so they
# are measured on the garments as sketched now (Triangle's input on a 1e-4 cm grid, the
# same on every machine): skirt front/back x3.5/x9.1 at 15 (x3.1/x7.6 at 20), dartless
# skirt x10.3/x3.8 at 15, mini skirt x4.4/x11.4 at 20 (x1.8/x15.6 at 25), shirt x5.5 or
# more at 40, pant leg x3.7 at 15 with 5 cm of ease (4 cm: at most x2.7 whatever the
# iterations, held back by the body). The long sleeve (not in Table 1) at 20: at 15 its
# sleeves' (L2 - 1) moved by 1.6 % under 1e-6 cm of jitter, at 20 by 0.4 %.
ITERATIONS = {"shirt": 40, "skirt": 15, "miniskirt": 20, "longsleeve": 20}
DEFAULT_ITERATIONS = 15


def smooth(P, n=3):
    """A few passes of a [1 2 1] mask along a polyline, ends fixed."""
    P = np.array(P, float)
    for _ in range(n):
        P[1:-1] = 0.25 * P[:-2] + 0.5 * P[1:-1] + 0.25 * P[2:]
    return P


def mirror(P):
    P = np.array(P, float)
    return np.column_stack([-P[:, 0], P[:, 1]])


def skirt_strokes(o: Outline, *, waist, hem, flare, darts):
    """A skirt from the waist (y) to the hem (y): front and back panels, side seams."""
    ys = np.linspace(waist, hem, 24)
    xw = o.torso_half(waist) + 1.5
    side = []
    for k, y in enumerate(ys):
        t = k / (len(ys) - 1)
        x = max(o.hip_leg_outer(y) + 2.0, xw)
        side.append((x + flare * t**1.5, y))
    side = smooth(side)
    side[0] = (xw, waist)
    widest = np.maximum.accumulate(side[:, 0])  # never narrower below the hips
    side[:, 0] = widest
    xs = np.linspace(-side[0, 0], side[0, 0], 9)
    waist_line = np.column_stack([xs, waist + 0.5 * (1 - (xs / xs[-1]) ** 2)])
    xh = np.linspace(side[-1, 0], -side[-1, 0], 13)
    hem_line = np.column_stack([xh, np.full_like(xh, hem)])
    strokes = [
        ("waist", "contour", "front", waist_line, True),
        ("side_left", "contour", "front", side, False),
        ("hem", "contour", "front", hem_line, False),
        ("side_right", "contour", "front", mirror(side)[::-1], False),
        ("side_seam_left", "seam", "front", side, False),
        ("side_seam_right", "seam", "front", mirror(side), False),
    ]
    if darts:
        for sx, tag in ((1, "left"), (-1, "right")):
            x = sx * 0.45 * side[0, 0]
            y0 = waist + 0.5 * (1 - (x / side[0, 0]) ** 2)
            strokes.append(
                (
                    f"dart_front_{tag}",
                    "dart",
                    "front",
                    [(x, y0), (x + sx * 0.4, waist - 10)],
                    False,
                )
            )
            strokes.append(
                (f"dart_back_{tag}", "dart", "back", [(x, y0), (x + sx * 0.4, waist - 13)], False)
            )
    return strokes


def _armpit(o: Outline):
    """The armpit (2,): walking in from the arm, the last column where the arm (the run
    through y = 130) has not yet merged with the torso below it."""
    arm_pit, prev = None, None
    for x in np.arange(20.0, 8.0, -0.5):
        a = next(a for a, b in o.col(x, 100) if a <= 130 <= b)
        if a < 115 and prev is not None:
            arm_pit = np.array([prev[0] + 1.0, prev[1] - 2.0])
            break
        prev = (x, a)
    return arm_pit


def _shirt_loop_strokes(
    o,
    ease,
    neck_x,
    neck_y,
    hem_x,
    hem_y,
    shoulder,
    arm_pit,
    neck_to_sh,
    arm_top,
    under,
    cuff_top,
    cuff_bot,
):
    """A shirt's strokes from its sleeve lines: the side down to the hem, the neckline,
    cuff, hem and armholes, the left half's contour mirrored to the right, and the seams."""
    ys = np.linspace(arm_pit[1], hem_y, 14)
    side = np.array(
        [(max(o.torso_half(y) + ease, arm_pit[0] if y > arm_pit[1] - 4 else 0), y) for y in ys]
    )
    side[0] = arm_pit
    side[-1] = (hem_x, hem_y)
    side = smooth(side)
    neck_line = np.column_stack(
        [np.linspace(-neck_x, neck_x, 9), neck_y - 4.0 * (1 - np.linspace(-1, 1, 9) ** 2)]
    )
    cuff = np.vstack([cuff_top, cuff_bot])
    hem_line = np.column_stack([np.linspace(hem_x, -hem_x, 11), np.full(11, hem_y)])
    armhole = smooth(
        np.array([shoulder, shoulder + (arm_pit - shoulder) * 0.5 + np.array([0.8, 0]), arm_pit])
    )
    loop_left = [
        ("shoulder_left", neck_to_sh),
        ("sleeve_top_left", arm_top),
        ("cuff_left", cuff),
        ("underarm_left", under),
        ("side_left", side),
    ]
    strokes = [("neckline", "contour", "front", neck_line, False)]
    for name, P in loop_left:
        strokes.append((name, "contour", "front", P, False))
    strokes.append(("hem", "contour", "front", hem_line, False))
    for name, P in loop_left[::-1]:
        strokes.append((name.replace("left", "right"), "contour", "front", mirror(P), False))
    for name, P in loop_left:
        if name.startswith("cuff"):
            continue
        tag = name.replace("_left", "")
        strokes.append((f"{tag}_seam_left", "seam", "front", P, False))
        strokes.append((f"{tag}_seam_right", "seam", "front", mirror(P), False))
    for side_name in ("front", "back"):
        strokes.append((f"armhole_{side_name}_left", "seam", side_name, armhole, False))
        strokes.append((f"armhole_{side_name}_right", "seam", side_name, mirror(armhole), False))
    return strokes


def shirt_strokes(o: Outline, ease: float = 4.0):
    """A shirt with half sleeves: front, back and two sleeves, each split front/back.

    ``ease`` (cm) is the room left outside the body's outline at the shoulders, the sleeves
    and the sides. A loose shirt is less doubly curved where it would hug the shoulder
    blades and the armpits: with 2.5 cm (2 cm at the sides) the back and the front sleeves
    stay at L2 stretch 1.005-1.007 after developing out of the body (ABF++); with 4 cm and
    6 cm at the hem (a slight A-line) at 1.0012-1.0016 with the seam-true flattening
    (docs/develop/README.md).
    """
    neck_y = 142.0
    neck_x = o.torso_half(neck_y) + 1.5
    hem_y = 90.0
    hem_x = o.torso_half(hem_y) + 6.0  # a slight A-line: the front then hangs from the bust
    # arm edges from the columns (y > 100 keeps the hips out)
    xs = np.arange(16.0, 37.0, 1.0)
    top = np.array([max(b for a, b in o.col(x, 100)) for x in xs])
    bot = np.array([min(a for a, b in o.col(x, 100)) for x in xs])
    axis_pts = np.column_stack([xs, 0.5 * (top + bot)])
    u = axis_pts[-1] - axis_pts[6]
    u /= np.linalg.norm(u)
    n = np.array([-u[1], u[0]])  # up and out of the arm
    if n[1] < 0:
        n = -n
    cuff_c = axis_pts[-4]
    half = 0.5 * (top[-4] - bot[-4]) * abs(u[0]) + ease
    cuff_top, cuff_bot = cuff_c + half * n, cuff_c - half * n
    shoulder = np.array([xs[2], top[2] + ease])
    # top line: neck to shoulder point, then along the arm's upper edge to the cuff
    neck_to_sh = np.array(
        [[neck_x, neck_y], [0.5 * (neck_x + shoulder[0]), neck_y - 0.8], shoulder]
    )
    k = np.flatnonzero(xs < cuff_top[0] - 1.0)
    arm_top = np.vstack([shoulder, np.column_stack([xs[k[3:]], top[k[3:]] + ease]), cuff_top])
    arm_top = smooth(arm_top)
    # under-arm: from the cuff's lower end back to the armpit
    arm_pit = _armpit(o)
    k = np.flatnonzero((xs > arm_pit[0] + 1.5) & (xs < cuff_bot[0] - 0.5))
    under = np.vstack([cuff_bot, np.column_stack([xs[k], bot[k] - ease])[::-1], arm_pit])
    under = smooth(under)
    return _shirt_loop_strokes(
        o,
        ease,
        neck_x,
        neck_y,
        hem_x,
        hem_y,
        shoulder,
        arm_pit,
        neck_to_sh,
        arm_top,
        under,
        cuff_top,
        cuff_bot,
    )


def longsleeve_strokes(
    o: Outline, ease: float = 4.0, cuff_ease: float = 2.0, cuff_x: float = 42.0
):
    """A shirt with long sleeves to the wrist: the shirt's six panels, the sleeves longer.

    The torso, the armholes and the upper sleeve are drawn as in :func:`shirt_strokes`;
    the sleeve's top and under-arm lines follow the arm's front-view outline on down the
    forearm (in the A pose it points forwards and down, so in the front view it runs a
    little flatter than the upper arm) to a cuff at ``cuff_x`` (cm, the cuff's centre, just
    short of the wrist; the thumb starts at x = 39 below the forearm, so beyond x = 38 the
    forearm's edges are extrapolated from the last 5 cm of its outline). The ease tapers
    from ``ease`` above the elbow to ``cuff_ease`` at the cuff, which stands
    perpendicular to the forearm.
    """
    neck_y = 142.0
    neck_x = o.torso_half(neck_y) + 1.5
    hem_y = 90.0
    hem_x = o.torso_half(hem_y) + 6.0
    xs = np.arange(16.0, 39.0, 1.0)
    top = np.array([max(b for a, b in o.col(x, 100)) for x in xs])
    bot = np.array([min(a for a, b in o.col(x, 100)) for x in xs])
    # the forearm beyond x = 38 (hand and thumb there): straight lines through its outline
    fit = xs >= 33.0
    xe = np.arange(39.0, cuff_x + 3.0, 1.0)
    top = np.concatenate([top, np.polyval(np.polyfit(xs[fit], top[fit], 1), xe)])
    bot = np.concatenate([bot, np.polyval(np.polyfit(xs[fit], bot[fit], 1), xe)])
    xs = np.concatenate([xs, xe])
    elbow_x = 31.0
    t = np.clip((xs - elbow_x) / (cuff_x - elbow_x), 0.0, 1.0)
    ease_x = ease + (cuff_ease - ease) * t
    axis_pts = np.column_stack([xs, 0.5 * (top + bot)])
    fore = axis_pts[xs >= elbow_x]
    u = fore[-1] - fore[0]
    u /= np.linalg.norm(u)
    n = np.array([-u[1], u[0]])  # up and out of the forearm
    if n[1] < 0:
        n = -n
    c = int(np.argmin(np.abs(xs - cuff_x)))
    cuff_c = axis_pts[c]
    half = 0.5 * (top[c] - bot[c]) * abs(u[0]) + cuff_ease
    cuff_top, cuff_bot = cuff_c + half * n, cuff_c - half * n
    shoulder = np.array([xs[2], top[2] + ease])
    neck_to_sh = np.array(
        [[neck_x, neck_y], [0.5 * (neck_x + shoulder[0]), neck_y - 0.8], shoulder]
    )
    k = np.flatnonzero(xs < cuff_top[0] - 1.0)
    arm_top = np.vstack(
        [shoulder, np.column_stack([xs[k[3:]], top[k[3:]] + ease_x[k[3:]]]), cuff_top]
    )
    arm_top = smooth(arm_top)
    arm_pit = _armpit(o)
    k = np.flatnonzero((xs > arm_pit[0] + 1.5) & (xs < cuff_bot[0] - 0.5))
    under = np.vstack([cuff_bot, np.column_stack([xs[k], bot[k] - ease_x[k]])[::-1], arm_pit])
    under = smooth(under)
    return _shirt_loop_strokes(
        o,
        ease,
        neck_x,
        neck_y,
        hem_x,
        hem_y,
        shoulder,
        arm_pit,
        neck_to_sh,
        arm_top,
        under,
        cuff_top,
        cuff_bot,
    )


def bra_strokes(o: Outline):
    """A front-only bra: two cups joined by a centre-front seam."""
    top_y, band_y = 125.0, 111.0
    xb = o.torso_half(band_y) - 1.0
    xt = o.torso_half(top_y) - 1.5
    t = np.linspace(-1, 1, 15)
    top = np.column_stack([xt * t, top_y + 1.5 * np.abs(t) - 1.5 * (1 - np.abs(t)) ** 2])
    band = np.column_stack([xb * t[::-1], np.full(15, band_y)])
    return [
        ("top", "contour", "front", top, False),
        ("side_left", "contour", "front", [top[-1], (xb, band_y)], False),
        ("band", "contour", "front", band, True),
        ("side_right", "contour", "front", [(-xb, band_y), top[0]], False),
        ("centre_seam", "seam", "front", [(0, top[7, 1]), (0, band_y)], False),
    ]


def pantleg_strokes(o: Outline, ease: float = 4.0, hem_y: float = 40.0):
    """One (left, +x) trouser leg: a tube with an inner-leg seam, the outer side folded.

    ``ease`` (cm) outside the hip and leg outline (``ease - 1`` on the inner leg); 2.5 cm
    left the leg at L2 stretch 1.0029 after developing out of the body, 4 cm at 1.0011.
    ``hem_y`` (cm): 40 is just below the knee (``pantleg``), 12 above the ankle
    (``trouserleg``).
    """
    waist_y = 100.0
    xw = o.torso_half(waist_y) + 1.5
    ys = np.linspace(waist_y, hem_y, 20)
    outer = np.array([(max(o.hip_leg_outer(y) + ease, xw), y) for y in ys])
    # straight from the widest hip point down: a trouser leg hangs from the hip
    k = int(np.argmax(outer[:, 0]))
    outer[k:, 0] = np.maximum(outer[k:, 0], np.linspace(outer[k, 0], outer[-1, 0], len(ys) - k))
    outer = smooth(outer, 4)
    outer[0] = (xw, waist_y)
    crotch_y = None
    for y in np.arange(70.0, 95.0, 0.5):
        if any(a <= 0 <= b for a, b in o.row(y)):
            crotch_y = y
            break
    yi = np.linspace(hem_y, crotch_y - 2.0, 16)
    inner = smooth([(max(o.leg_inner(y) - (ease - 1.0), 1.0), y) for y in yi])
    rise = np.array([inner[-1], (0.6, 0.5 * (crotch_y + waist_y)), (0.5, waist_y)])
    waist = np.column_stack([np.linspace(0.5, xw, 7), np.full(7, waist_y)])
    hem = np.array([outer[-1], inner[0]])
    return [
        ("waist", "contour", "front", waist, True),
        ("outer", "contour", "front", outer, False),
        ("hem", "contour", "front", hem, False),
        ("inner", "contour", "front", inner, False),
        ("rise", "contour", "front", rise, False),
        ("inseam", "seam", "front", inner, False),
    ]


def build_strokes(name, o):
    if name == "skirt":
        return skirt_strokes(o, waist=106.0, hem=45.0, flare=6.0, darts=True)
    if name == "skirt_nodarts":
        return skirt_strokes(o, waist=106.0, hem=45.0, flare=6.0, darts=False)
    if name == "miniskirt":
        return skirt_strokes(o, waist=99.0, hem=70.0, flare=2.5, darts=False)
    if name == "shirt":
        return shirt_strokes(o)
    if name == "bra":
        return bra_strokes(o)
    if name == "pantleg":
        return pantleg_strokes(o, ease=5.0)
    if name == "longsleeve":
        return longsleeve_strokes(o)
    if name == "trouserleg":
        return pantleg_strokes(o, hem_y=12.0)
    raise KeyError(name)


def write_stage(name, strokes, wrap, edge):
    folder = EXAMPLES / name
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.usda"
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    body = stage.DefinePrim("/Mannequin")
    body.GetReferences().AddReference("../../rigs/makehuman.usda")
    stage.SetDefaultPrim(body)
    UsdGeom.Scope.Define(stage, "/Sketches")
    write_sketch(
        stage,
        f"/Sketches/{name}",
        # on a 1e-3 cm grid: float noise (float32, metres) rounds back to the same points
        [(n, k, s, np.round(np.asarray(P, float), 3), pin) for n, k, s, P, pin in strokes],
        body="/Mannequin",
        wrap=wrap,
        edge_length_cm=edge,
        iterations=ITERATIONS.get(name, DEFAULT_ITERATIONS),
    )
    stage.GetRootLayer().Save()
    return path


def previews(name, path, field, body):
    stage = Usd.Stage.Open(str(path))
    (sketch,) = read_sketches(stage)
    import time

    t0 = time.perf_counter()
    g = sketch_garment(sketch, field, body.points)
    print(f"{name}: sketch_garment {time.perf_counter() - t0:.2f} s")
    # contour strokes coloured by their class (boundary or silhouette line, Sec. 3)
    pieces = chain_contour(sketch)
    lo2 = np.min([p.points.min(axis=0) for p in pieces], axis=0) - 8
    hi2 = np.max([p.points.max(axis=0) for p in pieces], axis=0) + 8
    view = body_view(field, lo2, hi2, spacing=1.0)
    classes = classify_contour(pieces, view)
    silhouette = {p.stroke for p, sil in zip(pieces, classes, strict=True) if sil}
    lines = []
    for i, s in enumerate(sketch.strokes):
        P = np.column_stack([s.points, np.full(len(s.points), 60.0)])
        rgb = SILHOUETTE_RGB if i in silhouette else STROKE_RGB[s.kind]
        lines.append((P, rgb))
    # seams along silhouettes are drawn over them: draw them last
    lines.sort(key=lambda item: item[1] == STROKE_RGB["seam"])
    lo = g.V.min(axis=0) - 12
    hi = g.V.max(axis=0) + 12
    bounds = (lo, hi)
    grey = (0.78, 0.78, 0.78)
    img = render([(body.points, body.faces, grey)], view="front", lines=lines, bounds=bounds)
    save_png(path.parent / f"{name}_strokes.png", img)
    cols = PANEL_RGB[g.panel % len(PANEL_RGB)]
    mesh = [(body.points, body.faces, grey), (g.V, g.F, cols)]
    views = [render(mesh, view=v, bounds=bounds, size=(384, 576)) for v in ("front", "side")]
    save_png(path.parent / f"{name}_garment.png", np.concatenate(views, axis=1))
    return g


def main(names):
    body = read_body(str(RIG))
    field = DistanceField.from_mesh(body.points, body.faces, voxel=1.0)
    b = field.bounds
    view = body_view(field, b[0, :2], b[1, :2], spacing=1.0)
    outline = Outline(view)
    for name in names:
        wrap, edge = SETTINGS[name]
        strokes = build_strokes(name, outline)
        path = write_stage(name, strokes, wrap, edge)
        g = previews(name, path, field, body)
        print(f"{name}: {len(g.F)} faces, panels {', '.join(g.panel_names)}")


if __name__ == "__main__":
    main(sys.argv[1:] or list(SETTINGS))
