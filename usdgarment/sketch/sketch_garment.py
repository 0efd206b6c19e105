"""From the strokes of one garment sketch to the rough 3D garment mesh (Sec. 3, [TCH04]).

Steps (Turquin, Cani and Hughes 2004, "Sketching garments for virtual characters", as
reviewed in Sec. 3 of the paper, plus the seams and darts of Sec. 3):

1. Chain the contour strokes into one closed loop (``chain_contour``) and sample the body's
   front view and its medial surface P (``body_view``).
2. Classify each contour stroke (``classify_contour``): *boundary* lines cross the body in
   the view, *silhouette* lines do not; a contour stroke with a seam stroke along it is
   a silhouette (a side seam) even when it lies a little inside the body's outline (a
   skirt drawn off centre, a tight one). Silhouette lines lie in P (height 0); their
   distance to the body is measured in P. Boundary lines keep a distance to the body that
   interpolates (linearly in arc length) the distances at their two end points measured
   in P (at least the garment offset).
3. Triangulate the region inside the loop with Triangle (``triangulate_region``), once
   for the front and once for the back, each side's seam and dart strokes inserted as
   constrained segments; both share the contour vertices exactly. Each contour piece gets
   one vertex per target edge length of its 3D curve, spaced along it as on a round
   section (``_spacing``: finer where a boundary line wraps round to a silhouette), and
   a second refinement pass shrinks the 2D triangles by their 3D/2D area ratio, so 3D
   triangles come out near the target edge length (the surface is steep near the
   silhouettes) and the face count follows the garment's 3D area (Table 1). Triangle's
   input points are functions of the strokes alone, rounded to ``QUANTUM`` (1e-4 cm):
   float noise in the body or the strokes (another CPU, a unit conversion) leaves them bit
   for bit the same, and so the triangulation.
4. Propagate the distance to the body from the contour over the region (the fixed point of
   the smoothing mask, solved as a harmonic function with cotangent weights), place the
   front and back surfaces at that distance along the view ray (``height_field``), fill
   the points whose ray never comes that close (gaps between the legs) by the same
   propagation, let the surface bridge the creases of the body's offset surface (the gap
   between the thighs, the cleavage: the smoothest surface that stays above it, an obstacle
   problem solved by projected Jacobi iterations of the smoothing mask) and smooth with the
   mask a few times -- all on ``h^2`` rather than on the height ``h``: across a silhouette
   the section is round, ``h ~ sqrt(distance to the silhouette)``, and ``h^2`` is smooth
   there. Boundary lines are smoothed along themselves, silhouettes stay in P. Join the
   front and back surfaces along the silhouettes (shared, welded vertices in P), then
   relax the joined surface in 3D (Taubin smoothing, seams and borders smoothed along
   themselves only) while pushing every vertex out of the body to at least
   ``sketch.offset`` (``DistanceField.push_out``).
5. Cut into panels along the seams (``find_panels``) and check each is a topological disk
   once cut along its darts.
6. A sketch whose strokes are their own mirror image (x -> -x) gets a mirror-symmetric
   garment: its x >= 0 half mirrored onto the other side (``usdgarment.sketch.mirror``).

Conventions (see also ``examples/README.md``):

- ``wrap = "both"``: the same 2D region gives a front and a back surface joined along the
  silhouette lines; ``wrap = "front"``: only the front surface (a bra).
- *A silhouette is not a seam* unless a seam stroke is drawn along it: front and back are
  one piece of fabric folding around the body there. To cut front from back (a skirt's side
  seams), draw a seam stroke along the silhouette (every point within ``2 x join_tolerance``
  of it); it marks the whole silhouette stroke as a seam. A pant leg is one tube-shaped
  panel: a seam stroke along the inner-leg silhouette only, the outer silhouette is a fold.
- Other seam strokes (side front or back) are drawn on that side's surface and must cross
  the region from border to border: both ends within ``join_tolerance`` of the contour
  (they snap to the nearest contour vertex). Dart strokes start on the contour (that end
  snaps) and end at their apex inside the region, on their side's surface.
- Pinned vertices: all garment vertices on strokes with ``pin = true``.

Limitations: one closed contour per sketch (no holes), its strokes all on one side
(front and back share the outline, so a back neckline cannot differ from the front
one); darts must open from the contour (an interior, diamond dart would leave a hole in
its panel once cut); seams run from contour to contour (no T-junctions on other seams).
"""

import logging
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from usdgarment.errors import InputError
from usdgarment.geometry import arc_length as _arc_length
from usdgarment.geometry import nearest_on_polyline as _nearest_on_polyline
from usdgarment.geometry.mesh import edge_keys, face_edges
from usdgarment.sketch._geometry import (
    _cotan_laplacian,
    _harmonic_fill,
    _inside_polygon,
    _resample,
    _resample_at,
    _segments_cross,
    _self_crossings,
    _signed_area,
    quantise,
)
from usdgarment.sketch.body_view import BodyView, body_view
from usdgarment.sketch.classify import classify_contour, inside_depth
from usdgarment.sketch.contour import _stroke_points, chain_contour
from usdgarment.sketch.garment_mesh import GarmentMesh, Seam, disk_report
from usdgarment.sketch.height_field import height_field
from usdgarment.sketch.mirror import mirror_symmetric, sketch_is_mirror_symmetric
from usdgarment.sketch.panels import find_panels
from usdgarment.sketch.strokes import Sketch
from usdgarment.sketch.triangulate import Region2D, triangulate_region

if TYPE_CHECKING:
    from usdgarment.body import DistanceField

logger = logging.getLogger(__name__)

_MARK = 2  # Triangle reserves segment markers 0 and 1
_MAX_FACES = 2e6  # guard against an edge length far too small for the garment
_MIRROR_SNAP = 0.3  # vertices this many edge lengths from x = 0 go onto it (mirror.py)
_BRIDGE = 100  # projected Jacobi iterations of the bridging step
_TANGENTIAL = 10  # tangential relaxation iterations after the Taubin steps
_TAUBIN = (0.5, -0.53)  # Taubin 1995 lambda|mu pair: smooths without shrinking


def sketch_garment(
    sketch: Sketch,
    field: "DistanceField",
    body_points: ArrayLike | None = None,
    *,
    join_tolerance: float = 1.0,
    grid: float = 1.0,
    smoothing: int = 8,
    relax: int = 20,
) -> GarmentMesh:
    """The rough 3D garment of a sketch: a welded triangle mesh cut into panels (Sec. 3).

    Parameters
    ----------
    sketch : the garment sketch (strokes in the view plane, cm; ``wrap``, ``offset`` and
        ``edge_length`` in cm are read from it).
    field : the body's signed distance field, cm, negative inside
        (``usdgarment.body.DistanceField``: ``sample``, ``push_out``, ``bounds``).
    body_points : (n,3) rest points of the body, cm; if given they bound the depth range
        searched along the view ray (else the field's box).
    join_tolerance : largest gap in cm between consecutive contour strokes, and between a
        seam or dart end and the contour.
    grid : spacing in cm of the front-view grid sampling the body's outline, depth and
        medial surface, and the step along the view ray.
    smoothing : iterations of the smoothing mask applied to the heights.
    relax : iterations of 3D smoothing + push-out applied to the joined surface.

    Returns
    -------
    GarmentMesh: V (n,3) cm, F (m,3) with normals away from the body, a panel id per face,
    panel names, seams (between panels, and seams closing a tube onto itself) and darts with
    their welded edges in order along the stroke (darts from the border to the apex), and
    the pinned vertices. Every vertex is at least ``sketch.offset`` from the body (to the
    field's accuracy).

    Raises
    ------
    InputError : named by the stroke's prim path: a stroke with fewer than two points, a
        stroke crossing itself or another stroke, an open contour, a seam that does not cross
        its region from border to border, a dart outside any panel (or not opening from a
        panel border), a sketch drawn entirely off the body, a panel that is not a
        topological disk.

    Example
    -------
    >>> import usdgarment as ug
    >>> from usdgarment.body import cached_distance_field
    >>> scene = ug.load(ug.example("skirt"))
    >>> body = scene.body
    >>> field = cached_distance_field(body.points, body.faces, 1.0, cache_dir=None)
    >>> garment = sketch_garment(scene.sketches[0], field, body.points)
    >>> garment.panel_names, [s.kind for s in garment.seams].count("dart")
    (('front', 'back'), 4)
    >>> bool(field.sample(garment.V).min() >= scene.sketches[0].offset - 0.05)  # kept off the body
    True
    """
    L, offset, both = _settings(sketch)
    pieces = chain_contour(sketch, join_tolerance)
    lines = _seam_and_dart_lines(sketch)
    view = _front_view(sketch, field, pieces, lines, grid, body_points)
    _check_size(sketch, view, pieces, grid, L)
    sil = classify_contour(pieces, view)
    if both:
        sil = _side_seams_make_silhouettes(sketch, pieces, sil, lines, view, 2.0 * join_tolerance)
    logger.debug(
        "%s: silhouette strokes %s",
        sketch.prim,
        [sketch.strokes[p.stroke].prim for p, s in zip(pieces, sil, strict=False) if s],
    )
    loop, loop_d, loop_piece = _resample_contour(pieces, sil, view, field, offset, L, both)
    nl = len(loop)
    sil_seam, interior = _place_lines(sketch, lines, pieces, sil, loop, both, join_tolerance, L)
    # per loop vertex: on a silhouette piece (its own piece or the previous one's end)
    on_sil = sil[loop_piece] | sil[loop_piece[(np.arange(nl) - 1) % nl]]
    regions, heights = {}, {}
    for side in ("front", "back") if both else ("front",):
        mine = [t for t in interior if sketch.strokes[t[0]].side == side]
        regions[side], heights[side] = _side_surface(
            side, loop, loop_piece, pieces, mine, loop_d, on_sil, view, field, smoothing, L
        )
    gm = _assemble(
        sketch, regions, heights, nl, on_sil, pieces, sil_seam, view, field, offset, relax
    )
    if sketch_is_mirror_symmetric(sketch):
        sym = mirror_symmetric(gm, snap=_MIRROR_SNAP * L)
        if sym is not None and all(disk_report(sym, p)[0] for p in range(len(sym.panel_names))):
            logger.info("%s: mirror-symmetric sketch, garment mirrored from x >= 0", sketch.prim)
            return sym
        logger.warning("%s: symmetric sketch, but its garment could not be mirrored", sketch.prim)
    return gm


def _settings(sketch: Sketch) -> tuple[float, float, bool]:
    """``(edge length cm, offset cm, wrap == "both")`` of the sketch, checked (step 0)."""
    if sketch.wrap not in ("both", "front"):
        raise InputError(
            f"garment:wrap must be 'both' or 'front', got {sketch.wrap!r}",
            file=sketch.file,
            prim=sketch.prim,
        )
    L = float(sketch.edge_length)
    offset = float(sketch.offset)
    if not (np.isfinite(L) and L > 0):
        raise InputError(
            f"garment:edgeLength must be positive, got {L}", file=sketch.file, prim=sketch.prim
        )
    if not (np.isfinite(offset) and offset >= 0):
        raise InputError(
            f"garment:offset must be >= 0, got {offset}", file=sketch.file, prim=sketch.prim
        )
    return L, offset, sketch.wrap == "both"


def _seam_and_dart_lines(sketch: Sketch) -> dict[int, NDArray[np.float64]]:
    """Stroke index -> (k,2) points of every seam and dart stroke, none crossing itself."""
    lines = {}
    for i, s in enumerate(sketch.strokes):
        if s.kind in ("seam", "dart"):
            P = _stroke_points(sketch, s)
            if len(_self_crossings(P)):
                raise InputError("the stroke crosses itself", file=sketch.file, prim=s.prim)
            lines[i] = P
        elif s.kind != "contour":
            raise InputError(f"unknown stroke kind {s.kind!r}", file=sketch.file, prim=s.prim)
    return lines


def _front_view(sketch, field, pieces, lines, grid, body_points) -> BodyView:
    """The body's front view over the strokes' box plus a margin (step 1), its depth range
    bounded by the body points when given."""
    allp = np.concatenate([p.points for p in pieces] + list(lines.values()))
    margin = 6.0 + 2 * grid
    lo = np.minimum(allp.min(axis=0), [0.0, np.inf]) - margin
    hi = np.maximum(allp.max(axis=0), [0.0, -np.inf]) + margin
    z_range = None
    if body_points is not None:
        B = np.asarray(body_points, dtype=np.float64).reshape(-1, 3)
        z_range = (float(B[:, 2].min()) - 2 * grid, float(B[:, 2].max()) + 2 * grid)
    return body_view(field, lo, hi, spacing=grid, z_range=z_range)


def _check_size(sketch: Sketch, view: BodyView, pieces, grid: float, L: float) -> None:
    """InputError for a contour that covers no part of the body in the view, or one that
    would make more than ``_MAX_FACES`` triangles at the edge length ``L``."""
    loop_dense = np.concatenate([p.points[:-1] for p in pieces])
    ny, nx = view.over.shape
    gx, gy = np.meshgrid(view.x0 + grid * np.arange(nx), view.y0 + grid * np.arange(ny))
    cells = np.column_stack([gx.ravel(), gy.ravel()])[view.over.ravel()]
    if len(cells) == 0 or not _inside_polygon(cells, loop_dense).any():
        raise InputError(
            "the sketch is drawn entirely off the body: its outline covers no part of the "
            "mannequin in the front view",
            file=sketch.file,
            prim=sketch.prim,
        )
    est = 2 * abs(_signed_area(loop_dense)) / (np.sqrt(3.0) / 4.0 * L * L)
    if est > _MAX_FACES:
        raise InputError(
            f"garment:edgeLength = {L:g} cm is too small for this garment: it would make "
            f"more than {est:.3g} faces (at most {_MAX_FACES:.0e})",
            file=sketch.file,
            prim=sketch.prim,
        )


def _place_lines(sketch, lines, pieces, sil, loop, both, join_tolerance, L):
    """Seams along silhouettes (``{contour piece: seam stroke}``) and the interior seams and
    darts placed on the loop (``[(stroke, points, start vertex, end vertex | -1)]``)."""
    sil_seam = {}  # piece index -> seam stroke index
    interior = []  # (stroke index, polyline points, start loop vertex, end loop vertex | -1)
    for i, P in lines.items():
        s = sketch.strokes[i]
        if not both and s.side == "back":
            raise InputError(
                f"this {s.kind} is drawn on the back but the garment has no back "
                "(garment:wrap = front): it lies outside any panel",
                file=sketch.file,
                prim=s.prim,
            )
        if s.kind == "seam":
            k = _along_silhouette(P, pieces, sil, 2.0 * join_tolerance)
            if k is not None:
                if not both:
                    raise InputError(
                        "a seam along a silhouette needs garment:wrap = both (a front-only "
                        "garment ends at its silhouettes)",
                        file=sketch.file,
                        prim=s.prim,
                    )
                sil_seam[k] = i
                continue
        interior.append(_place_line(sketch, i, P, loop, join_tolerance, L))
    _check_line_crossings(sketch, interior, loop)
    return sil_seam, interior


def _side_surface(
    side, loop, loop_piece, pieces, interior, loop_d, on_sil, view, field, smoothing, L
):
    """One side's triangulated region and heights (steps 3-4): triangulated once at the
    target edge length, then refined by the 3D/2D area ratio of its first surface. Both
    sides share the contour vertices exactly (no Steiner points on the boundary); each
    holds its own side's seams and darts (``interior``)."""
    nl = len(loop)
    target = np.sqrt(3.0) / 4.0 * L * L
    V0, S0, M0 = _pslg(loop, loop_piece, pieces, interior)
    region = triangulate_region(V0, S0, M0, target)
    h = _surface(region, nl, loop_d, on_sil, view, field, smoothing, side)
    ratio = _area_ratio(region, h, view, side)
    region = triangulate_region(
        None, None, None, target / np.clip(ratio, 1.0, 12.0), refine=region
    )
    return region, _surface(region, nl, loop_d, on_sil, view, field, smoothing, side)


def _pslg(loop, loop_piece, pieces, interior):
    """The planar straight-line graph: the loop, then the interior polylines."""
    nl = len(loop)
    verts = [loop]
    segs = [np.column_stack([np.arange(nl), (np.arange(nl) + 1) % nl])]
    marks = [_MARK + np.array([pieces[k].stroke for k in loop_piece])]
    base = nl
    for i, Q, a, b in interior:
        ids = np.r_[a, base + np.arange(len(Q))]
        if b >= 0:
            ids = np.r_[ids, b]
        verts.append(Q)
        base += len(Q)
        segs.append(np.column_stack([ids[:-1], ids[1:]]))
        marks.append(np.full(len(ids) - 1, _MARK + i))
    return quantise(np.concatenate(verts)), np.concatenate(segs), np.concatenate(marks)


# ----------------------------------------------------------------------------- contour


def _resample_contour(pieces, sil, view: BodyView, field, offset, L, both):
    """Loop vertices (n,2), their target distance d (n,) and piece index (n,).

    Each piece gets about one vertex per L of its 3D curve (front and back, the longer of
    the two; L/2 along silhouettes, where the surface is steep). Only that count depends
    on the body; where the vertices go along the piece is a function of the strokes alone
    (``_spacing``), so that float noise in the body's distance field (another CPU, a unit
    conversion) leaves Triangle's input bit for bit the same: the 3D curve of a boundary
    line that grazes the body (a hem over the gap between the legs) moves by a large
    fraction of a centimetre for a change of the field in its sixth decimal.
    """
    out_p, out_d, out_k = [], [], []
    for k, piece in enumerate(pieces):
        Q = _resample(piece.points, 0.25)
        s2 = _arc_length(Q)
        d = _contour_distance(Q, bool(sil[k]), view, field, offset)
        zm = view.medial(Q)
        if sil[k]:
            Z = [zm]
        else:
            Z = []
            for side in ("front", "back") if both else ("front",):
                h = height_field(field, view, Q, d, side=side)
                h = _fill_1d(h)
                Z.append(zm + (h if side == "front" else -h))
        inc = np.zeros(len(Q) - 1)
        for z in Z:
            P3 = np.column_stack([Q, _median3(z)])
            inc = np.maximum(inc, np.linalg.norm(np.diff(P3, axis=0), axis=1))
        s3 = float(np.sum(inc))
        step = L * (0.5 if sil[k] else 1.0)  # finer along silhouettes, where the surface is steep
        n = max(1, int(np.ceil(s3 / step - 0.3)))
        ends = (bool(sil[k - 1]), bool(sil[(k + 1) % len(pieces)]))
        u = _spacing(n, ends if not sil[k] else (False, False))
        t = quantise(s2[-1] * u)
        out_p.append(quantise(_resample_at(Q, s2, t)))
        out_d.append(np.interp(t, s2, d))
        out_k.append(np.full(len(t), k))
    return np.concatenate(out_p), np.concatenate(out_d), np.concatenate(out_k)


def _median3(z):
    """z with every inner value replaced by the median of it and its two neighbours (a
    single grazing sample does not lengthen the curve)."""
    if len(z) < 3:
        return z
    out = z.copy()
    out[1:-1] = np.median(np.stack([z[:-2], z[1:-1], z[2:]]), axis=0)
    return out


#: Smallest step of ``_spacing``, in uniform steps.
_MIN_STEP = 0.3


def _spacing(n: int, ends: tuple[bool, bool]) -> NDArray[np.float64]:
    """Parameters (n,) in [0, 1) of n vertices along a contour piece (the last one, 1, is
    the next piece's first vertex).

    A boundary line that meets a silhouette wraps round the body there: its 3D curve is
    steep near that end, like a circle's near the end of its diameter. Its vertices are
    spaced uniformly in the angle of a circle whose diameter is the piece (``ends``: which
    ends meet a silhouette; a quarter circle when one end does), so that the 3D edges along
    a round section come out even, no step shorter than 0.3 of the uniform one;
    other pieces are spaced uniformly. A function of n and the classification alone,
    never of the body's distances.
    """
    x = np.arange(n + 1) / n
    if ends == (True, True):
        u = 0.5 * (1.0 - np.cos(np.pi * x))
    elif ends == (True, False):
        u = 1.0 - np.cos(0.5 * np.pi * x)
    elif ends == (False, True):
        u = np.sin(0.5 * np.pi * x)
    else:
        return x[:-1]
    # no step below 0.3 of the uniform one (slivers at the silhouette's end)
    step = np.maximum(np.diff(u), _MIN_STEP / n)
    return np.concatenate([[0.0], np.cumsum(step)[:-1]]) / step.sum()


def _contour_distance(Q, silhouette: bool, view: BodyView, field, offset) -> NDArray:
    """Target distance to the body along a contour piece (Sec. 3)."""
    dP = field.sample(np.column_stack([Q, view.medial(Q)]))
    if silhouette:
        return np.maximum(dP, offset)
    s = _arc_length(Q)
    d0, d1 = max(dP[0], offset), max(dP[-1], offset)
    return d0 + (d1 - d0) * s / max(s[-1], 1e-12)


def _fill_1d(h):
    bad = np.isnan(h)
    if bad.all():
        return np.zeros_like(h)
    if bad.any():
        x = np.arange(len(h))
        h = h.copy()
        h[bad] = np.interp(x[bad], x[~bad], h[~bad])
    return h


#: A contour stroke with a side seam along it is taken as a silhouette line as long as it
#: lies at most this far (cm) inside the body's outline in the front view.
_SIDE_INSIDE = 4.0


def _side_seams_make_silhouettes(sketch, pieces, sil, lines, view, tol):
    """Contour pieces that a seam stroke runs along are silhouette lines (a side seam).

    A contour stroke drawn over the edge of the body's outline (a skirt drawn a few cm off
    centre, a tight one whose side lines graze the hips) is classified as a boundary line
    crossing the body (``classify_contour``), and the side seam drawn along it would then
    leave the garment's region. A seam along a contour stroke only makes sense along a
    silhouette, so such a stroke is taken as one when it lies at most ``_SIDE_INSIDE`` cm
    inside the outline (the relaxation pushes the garment out of the body there); deeper,
    the sketch is refused naming the contour stroke, how deep it lies and that it must lie
    outside the body's silhouette.
    """
    sil = sil.copy()
    for i, P in lines.items():
        s = sketch.strokes[i]
        if s.kind != "seam":
            continue
        Q = _resample(P, 0.5)
        for k, piece in enumerate(pieces):
            if sil[k] or _nearest_on_polyline(Q, piece.points)[0].max() > tol:
                continue
            depth = float(inside_depth(_resample(piece.points, 0.25), view).max())
            stroke = sketch.strokes[piece.stroke]
            if depth > _SIDE_INSIDE:
                raise InputError(
                    f"this contour stroke was taken as a boundary line crossing the body: it "
                    f"lies up to {depth:.1f} cm inside the body's silhouette in the front "
                    f"view, and the seam {s.prim} runs along it; a side seam needs a "
                    "silhouette line, which must lie outside the body's silhouette: move "
                    "the stroke out past the body's outline",
                    file=sketch.file,
                    prim=stroke.prim,
                )
            logger.warning(
                "%s: taken as a silhouette line (the seam %s runs along it) although it lies "
                "up to %.1f cm inside the body's silhouette",
                stroke.prim,
                s.prim,
                depth,
            )
            sil[k] = True
    return sil


def _along_silhouette(P, pieces, sil, tol):
    Q = _resample(P, 0.5)
    for k, piece in enumerate(pieces):
        if sil[k]:
            dist = _nearest_on_polyline(Q, piece.points)[0]
            if dist.max() <= tol:
                return k
    return None


def _place_line(sketch: Sketch, i, P, loop, tol, L):
    """Snap a seam's two ends (a dart's border end) to the contour; resample the rest."""
    s = sketch.strokes[i]
    ends = np.array([P[0], P[-1]])
    dist = _nearest_on_polyline(ends, np.vstack([loop, loop[:1]]))[0]
    near = dist <= tol
    inside = _inside_polygon(_resample(P, 0.5)[1:-1], loop) if len(P) else np.zeros(0, bool)
    if s.kind == "seam":
        if not near.all():
            which = "start" if not near[0] else "end"
            e = ends[0] if not near[0] else ends[1]
            raise InputError(
                f"the seam does not cross its region from border to border: its {which} at "
                f"({e[0]:.1f}, {e[1]:.1f}) cm is {dist[~near][0]:.1f} cm from the garment's "
                f"outline (tolerance {tol:g} cm)",
                file=sketch.file,
                prim=s.prim,
            )
        if len(inside) and not inside.all():
            raise InputError(
                "the seam leaves the garment's region: it must run inside the outline from "
                "border to border",
                file=sketch.file,
                prim=s.prim,
            )
    else:
        if len(inside) and not inside.any() or (len(inside) and inside.mean() < 0.5):
            raise InputError(
                "the dart lies outside any panel (outside the garment's outline)",
                file=sketch.file,
                prim=s.prim,
            )
        if len(inside) and not inside.all():
            raise InputError("the dart leaves the garment's region", file=sketch.file, prim=s.prim)
        if not near.any():
            raise InputError(
                f"the dart does not open from a panel border: neither end is within {tol:g} "
                "cm of the garment's outline (only darts cut from the border are supported)",
                file=sketch.file,
                prim=s.prim,
            )
        if near.all():
            raise InputError(
                "the dart runs from border to border: draw it from the border to its apex "
                "inside the panel (or make it a seam)",
                file=sketch.file,
                prim=s.prim,
            )
        if not near[0]:
            P = P[::-1]
    a = int(np.argmin(np.linalg.norm(loop - P[0], axis=1)))
    R = quantise(_resample(P, L))
    if s.kind == "seam":
        b = int(np.argmin(np.linalg.norm(loop - P[-1], axis=1)))
        if a == b:
            raise InputError(
                "the seam starts and ends at the same place of the outline",
                file=sketch.file,
                prim=s.prim,
            )
        return (i, R[1:-1], a, b)
    return (i, R[1:], a, -1)


def _check_line_crossings(sketch, interior, loop):
    loopc = np.vstack([loop, loop[:1]])
    for n1, (i, Q, a, b) in enumerate(interior):
        P = np.vstack([loop[a], Q] + ([loop[b]] if b >= 0 else []))
        if len(P) > 2 and _segments_cross(P[1:-2], P[2:-1], loopc[:-1], loopc[1:]).any():
            raise InputError(
                "the stroke crosses the garment's outline",
                file=sketch.file,
                prim=sketch.strokes[i].prim,
            )
        for j, Q2, a2, b2 in interior[n1 + 1 :]:
            if sketch.strokes[i].side != sketch.strokes[j].side:
                continue
            P2 = np.vstack([loop[a2], Q2] + ([loop[b2]] if b2 >= 0 else []))
            if _segments_cross(P[:-1], P[1:], P2[:-1], P2[1:]).any():
                raise InputError(
                    f"the stroke crosses {sketch.strokes[j].prim}",
                    file=sketch.file,
                    prim=sketch.strokes[i].prim,
                )


# ----------------------------------------------------------------------------- surface


def _surface(region: Region2D, nl, loop_d, on_sil, view, field, smoothing, side):
    """Height (n,) of one side over its triangulated region (Sec. 3)."""
    V2, F = region.V, region.F
    n = len(V2)
    Lc = _cotan_laplacian(V2, F)
    known = np.zeros(n, bool)
    known[:nl] = True
    d0 = np.zeros(n)
    d0[:nl] = loop_d
    d = _harmonic_fill(Lc, d0, known)
    W = sp.coo_matrix(
        (
            np.ones(6 * len(F)),
            (F[:, [0, 1, 2, 1, 2, 0]].ravel(), F[:, [1, 2, 0, 0, 1, 2]].ravel()),
        ),
        shape=(n, n),
    ).tocsr()
    W.data[:] = 1.0
    deg = np.asarray(W.sum(axis=1)).ravel()
    sil = np.zeros(n, bool)
    sil[:nl] = on_sil
    h = height_field(field, view, V2, d, side=side)
    h[sil] = 0.0
    ok = ~np.isnan(h)
    # Fill and smooth q = h^2 rather than h: across a silhouette the garment's section is
    # round, h ~ sqrt(distance to the silhouette), so h^2 is smooth there and the mask does
    # not flatten the rim into a crease between front and back.
    q = np.nan_to_num(h) ** 2
    q = _harmonic_fill(Lc, q, ok) if ok.any() else np.zeros(n)
    # Boundary lines are smoothed along themselves (their neighbours on the loop), the
    # interior over the mesh; the silhouettes stay in P.
    i = np.arange(nl)
    Wl = sp.coo_matrix(
        (np.ones(2 * nl), (np.r_[i, i], np.r_[(i + 1) % nl, (i - 1) % nl])), shape=(n, n)
    ).tocsr()
    on_loop = np.zeros(n, bool)
    on_loop[:nl] = True
    move = ~sil

    def mean(q):
        return np.where(on_loop, 0.5 * (Wl @ q), (W @ q) / np.maximum(deg, 1))

    # Bridge: the smoothest q above the body's offset surface q_body (an obstacle problem,
    # projected Jacobi): the garment spans the gaps between the legs instead of following
    # the crease that the offset surface of two legs has between them.
    q_body = q.copy()
    for _ in range(_BRIDGE):
        q = np.where(move, np.maximum(q_body, mean(q)), q)
    for _ in range(smoothing):
        q = np.where(move, 0.5 * q + 0.5 * mean(q), q)
    return np.sqrt(np.maximum(q, 0.0))


def _area_ratio(region: Region2D, h, view: BodyView, side) -> NDArray:
    """Per face, the 3D/2D area ratio of its surface copy."""
    V2, F = region.V, region.F
    zm = view.medial(V2)
    P = V2[F]
    e1, e2 = P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]
    a2 = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) + 1e-12
    X = np.column_stack([V2, zm + (h if side == "front" else -h)])[F]
    a3 = 0.5 * np.linalg.norm(np.cross(X[:, 1] - X[:, 0], X[:, 2] - X[:, 0]), axis=1)
    return a3 / a2


# ----------------------------------------------------------------------------- assembly


def _stroke_edges(region: Region2D, stroke: int) -> NDArray[np.int64]:
    return region.segments[region.markers == _MARK + stroke]


def _chain(E: NDArray, start_xy: NDArray, V2: NDArray) -> NDArray[np.int64]:
    """Order the edges E (k,2) of one open (or closed) path from the end nearest start_xy."""
    if len(E) == 0:
        return E.reshape(0, 2)
    adj = {}
    for a, b in E:
        adj.setdefault(int(a), []).append(int(b))
        adj.setdefault(int(b), []).append(int(a))
    ends = [v for v, nb in adj.items() if len(nb) == 1]
    pool = ends if ends else list(adj)
    v = min(pool, key=lambda u: float(np.linalg.norm(V2[u] - start_xy)))
    out, prev = [], -1
    seen = set()
    while True:
        nxt = [u for u in adj[v] if u != prev and (min(u, v), max(u, v)) not in seen]
        if not nxt:
            break
        u = nxt[0]
        seen.add((min(u, v), max(u, v)))
        out.append((v, u))
        prev, v = v, u
    return np.array(out, np.int64).reshape(-1, 2)


def _relax(V, F, feature, field, offset, iterations):
    """Smooth the welded surface in 3D and keep it out of the body (Sec. 3).

    Each iteration is one Taubin step (Taubin 1995: move every vertex halfway to the mean
    of its neighbours, the smoothing mask, then 0.53 of the way back, which removes noise
    without shrinking the surface onto the body; it also evens out the 3D edge lengths
    across the steep band near the silhouettes), then pushes every vertex out to
    ``offset``. Vertices on the garment's
    open border or on a seam or dart (``feature`` edges) only average their neighbours
    along those curves, so the curves stay smooth and in place; their ends and junctions
    stay fixed.
    """
    n = len(V)
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    key = np.sort(E, axis=1)
    k, cnt = np.unique(key[:, 0] * n + key[:, 1], return_counts=True)
    fk = np.sort(np.asarray(feature, np.int64).reshape(-1, 2), axis=1)
    fk = np.unique(np.r_[k[cnt == 1], fk[:, 0] * n + fk[:, 1]])
    on = np.zeros(n, bool)
    on[np.r_[fk // n, fk % n]] = True

    def adjacency(kk):
        W = sp.coo_matrix(
            (np.ones(2 * len(kk)), (np.r_[kk // n, kk % n], np.r_[kk % n, kk // n])), shape=(n, n)
        ).tocsr()
        return W, np.asarray(W.sum(axis=1)).ravel()

    W, deg = adjacency(k)
    Wf, degf = adjacency(fk)
    curve = on & (degf == 2)
    fixed = on & (degf != 2)
    V = field.push_out(V, offset)
    for _ in range(iterations):
        for step in _TAUBIN:
            avg = (W @ V) / np.maximum(deg, 1)[:, None]
            avgf = (Wf @ V) / np.maximum(degf, 1)[:, None]
            target = np.where(curve[:, None], avgf, avg)
            V = np.where(fixed[:, None], V, V + step * (target - V))
        V = field.push_out(V, offset)
    for _ in range(_TANGENTIAL):
        # slide the free vertices in their tangent plane towards the mean of their
        # neighbours: evens out the triangles (the band along the silhouettes is steep)
        N = np.zeros_like(V)
        fn = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
        for c in range(3):
            np.add.at(N, F[:, c], fn)
        N /= np.maximum(np.linalg.norm(N, axis=1, keepdims=True), 1e-12)
        delta = (W @ V) / np.maximum(deg, 1)[:, None] - V
        delta -= np.einsum("ij,ij->i", delta, N)[:, None] * N
        V = np.where(on[:, None], V, V + 0.5 * delta)
    if _TANGENTIAL:
        V = field.push_out(V, offset)
    return V


def _assemble(sketch, regions, heights, nl, on_sil, pieces, sil_seam, view, field, offset, relax):
    """The rough garment (step 4's join, then step 5): both sides welded along the
    silhouettes, relaxed out of the body, cut into panels along the seams, with its seams,
    darts and pinned vertices, every panel checked to be a disk once cut along its darts."""
    both = "back" in regions
    V, VV2, F, side, vertex_of = _join_sides(regions, heights, nl, on_sil, view)
    nv = len(V)

    def mapped(stroke, on_side):
        """Garment edges (k,2) of the stroke on that side's region."""
        return vertex_of[on_side][_stroke_edges(regions[on_side], stroke)]

    strokes = sketch.strokes
    seam_lines = []  # (stroke index, edges in 3D, start point)
    dart_lines = []
    for k, i in sil_seam.items():
        E = mapped(pieces[k].stroke, "front")
        seam_lines.append((i, E, strokes[i].points[0]))
    for i, s in enumerate(strokes):
        if s.kind == "seam" and i not in sil_seam.values():
            seam_lines.append((i, mapped(i, s.side), s.points[0]))
        elif s.kind == "dart":
            dart_lines.append((i, mapped(i, s.side), None))
    cut = np.concatenate([E for _, E, _ in seam_lines]) if seam_lines else np.zeros((0, 2))
    feature = [E for _, E, _ in seam_lines + dart_lines]
    V = _relax(
        V,
        F,
        np.concatenate(feature) if feature else np.zeros((0, 2), np.int64),
        field,
        offset,
        relax,
    )
    panels = find_panels(F, nv, cut, side, VV2, view.part)
    seams = _seams(sketch, seam_lines, dart_lines, F, panels.panel, VV2, regions["front"].V, nl)

    pinned = []
    for piece in pieces:
        if strokes[piece.stroke].pin:
            pinned.append(mapped(piece.stroke, "front").ravel())
            if both:
                pinned.append(mapped(piece.stroke, "back").ravel())
    for i, s in enumerate(strokes):
        if s.kind != "contour" and s.pin:
            pinned.append(mapped(i, s.side).ravel())
    pinned = np.unique(np.concatenate(pinned)) if pinned else np.zeros(0, np.int64)

    gm = GarmentMesh(V, F, panels.panel, panels.names, tuple(seams), pinned.astype(np.int64))
    _check_disks(sketch, gm)
    dmin = float(field.sample(V).min())
    if dmin < offset - 0.05:
        logger.warning("%s: garment comes within %.2f cm of the body", sketch.prim, dmin)
    logger.info(
        "%s: %d faces, %d vertices, panels %s", sketch.prim, len(F), len(V), gm.panel_names
    )
    return gm


def _join_sides(regions, heights, nl, on_sil, view):
    """The front and back surfaces as one welded mesh (step 4): ``(V (n,3), V2 (n,2) view
    positions, F (m,3), side (m,) 0 front / 1 back, {side: region vertex -> garment
    vertex})``. The back shares the front's vertices on the silhouettes (the loop vertices
    come first in both regions) and its faces are flipped so normals face away from the
    body."""
    rf = regions["front"]
    nf = len(rf.V)
    vertex_of = {"front": np.arange(nf)}
    Vs = [np.column_stack([rf.V, view.medial(rf.V) + heights["front"]])]
    V2s = [rf.V]
    Fs = [rf.F]
    sides = [np.zeros(len(rf.F), np.int64)]
    if "back" in regions:
        rb = regions["back"]
        nb = len(rb.V)
        back = np.empty(nb, np.int64)
        sil_b = np.zeros(nb, bool)
        sil_b[:nl] = on_sil
        back[sil_b] = np.flatnonzero(sil_b)  # loop vertices come first in both regions
        rest = np.flatnonzero(~sil_b)
        back[rest] = nf + np.arange(len(rest))
        vertex_of["back"] = back
        Vs.append(np.column_stack([rb.V, view.medial(rb.V) - heights["back"]])[rest])
        V2s.append(rb.V[rest])
        Fs.append(back[rb.F][:, ::-1])
        sides.append(np.ones(len(rb.F), np.int64))
    return np.vstack(Vs), np.vstack(V2s), np.vstack(Fs), np.concatenate(sides), vertex_of


def _seams(sketch, seam_lines, dart_lines, F, panel, VV2, V2, nl):
    """The garment's seams and darts (step 5): each stroke's welded edges chained in order
    (darts from the border to the apex) and the panels on either side."""
    nv = len(VV2)
    strokes = sketch.strokes
    # face on each side of every edge, to name the panels a seam joins
    keyv = edge_keys(face_edges(F), nv).reshape(-1)
    facep = np.repeat(panel, 3)

    def panels_of(E):
        return np.unique(facep[np.isin(keyv, edge_keys(E, nv))])

    seams = []
    for i, E, start in seam_lines:
        s = strokes[i]
        ps = panels_of(E)
        if len(ps) == 0:
            continue
        if len(ps) > 2:
            logger.warning("%s: seam touches %d panels", s.prim, len(ps))
        pa = (int(ps[0]), int(ps[-1])) if len(ps) > 1 else (int(ps[0]), int(ps[0]))
        E = _chain(E, np.asarray(start), VV2)
        seams.append(Seam(_prim_name(s.prim), "seam", pa, E))
    for i, E, _ in dart_lines:
        s = strokes[i]
        ps = panels_of(E)
        if len(ps) != 1:
            raise InputError(
                "the dart lies on a seam between panels, not inside one panel",
                file=sketch.file,
                prim=s.prim,
            )
        # the border end of the dart is the first polyline point after _place_line
        P = np.asarray(s.points, float)
        dend = _nearest_on_polyline(np.array([P[0], P[-1]]), np.vstack([V2[:nl], V2[:1]]))[0]
        start = P[0] if dend[0] <= dend[1] else P[-1]
        E = _chain(E, start, VV2)
        seams.append(Seam(_prim_name(s.prim), "dart", (int(ps[0]), int(ps[0])), E))
    return _unique_names(seams)


def _check_disks(sketch: Sketch, gm: GarmentMesh) -> None:
    """InputError naming the first panel that is not a topological disk once cut along its
    darts (step 5)."""
    for p, name in enumerate(gm.panel_names):
        ok, chi, loops = disk_report(gm, p)
        if not ok:
            raise InputError(
                f"panel '{name}' is not a topological disk once cut along its darts (Euler "
                f"characteristic {chi}, {loops} boundary loops; a disk has 1 and 1): add a "
                "seam stroke (e.g. along a silhouette) to cut the tube open, or check the "
                "darts reach the panel border",
                file=sketch.file,
                prim=sketch.prim,
            )


def _prim_name(path: str) -> str:
    return path.rstrip("/").rsplit("/", 1)[-1] or "seam"


def _unique_names(seams):
    seen = {}
    out = []
    for s in seams:
        seen[s.name] = seen.get(s.name, 0) + 1
        name = s.name if seen[s.name] == 1 else f"{s.name}_{seen[s.name]}"
        out.append(Seam(name, s.kind, s.panels, s.edges))
    return out
