"""The final 3D garment: buckling meshes on the control mesh, posed by the skeleton (Sec. 6.2).

:class:`Dressing` is the precompute object (libigl's precompute / solve pair): built once
per garment, it fits the control mesh to the patterns (Sec. 6.1,
:func:`fit_control_mesh`), lifts it onto the developable panels (:func:`lift_control_grid`)
and makes one :class:`usdgarment.folds.BucklingMesh` per panel whose rest lengths are
measured there. :meth:`Dressing.pose` then gives the garment with folds for one skeleton
pose (Sec. 6.2):

1. *External forces, rest space.* Loose parts (control points farther than
   ``loose_gap`` from the body) are pulled across the part's axis towards it by
   ``gravity`` times their gap beyond the clearance: the rings shrink and the buckling
   mesh throws axis-aligned (curtain) folds, the paper's "compression perpendicular to the
   major axis" for a hanging skirt. ``sleeve_push`` (cm) slides the sleeve control rows
   along the arm axis towards the shoulder, the cuff row the most, which compresses the
   sleeve (diamond folds, Fig. 1). The control points are then pushed out of the rest body
   to ``clearance`` along the distance-field gradient.
2. *Skinning.* Each control point was bound, in the bind (rest) pose, to the skin weights
   of the nearest body surface point (:func:`usdgarment.body.transfer_weights`); it is
   moved by linear blend skinning with ``body.skinning_transforms[k]`` (what UsdSkel does
   to the body), so twists of the body twist the control mesh and the buckling mesh
   shows oblique folds. On the limbs (``bend_spread``, our addition) each control point's
   weights are first averaged along its control-grid column (Gaussian in the rest arc
   length): a loose sleeve or trouser leg does not fold at the skin's crease line but
   bends over a length of the order of its own width, so a bent elbow or knee shortens
   several patch rows on the inside of the bend and they buckle into diamonds. With the
   nearest body point's weights alone the sleeve turns almost rigidly about one row.
   *Across seams* (``seam_blend``, our addition): the control points' weights are then
   averaged a few rounds over the control graph (grid edges, seams, border nodes held by
   another panel), so an armhole's torso side and sleeve side move with one blended
   transform instead of tearing apart (blades) as the arm rises.
2b. *Strain limiting* (``stretch_limit``, ``limit_iterations``; Sec. 5.2, 6.2: cloth
   keeps its threads). Skinning stretches cloth where the body's skin stretches (over a
   raised shoulder). Every control-grid edge (a thread) is limited to ``stretch_limit``
   times its pattern length, seam columns are held together and border nodes held by an
   earlier panel stay as near it as at rest: a few local / global steps (projective
   dynamics: each stretched edge's vector shortened to its limit, compressed ones kept,
   then one sparse solve, factorised once, for the nearest points, lightly pulled towards
   the skinned ones), each followed by the push out of the body (rest space through each
   point's own transform, the smooth ramp below along the field gradient). Where
   skinning would stretch the cloth, it slides; compression stays and becomes folds.
3. *Folds.* Every panel's buckling mesh is evaluated on its posed control points, with
   the rest control normals carried by the skinning as reference normals (where the
   control mesh crumples its own normal flips); the refined vertices of two panels along
   a seam (and the two legs of a tube's own seam) are averaged so the garment stays
   closed.
4. *Collisions of the refined vertices.* The distance field is that of the rest body.
   Rather than building a field per pose (3 s each for the mannequin at 1 cm), each
   refined vertex has skin weights (from the nearest rest body point, bound at set-up;
   a welded or attached vertex takes those of the vertices it follows); per pose it is
   pulled back to rest space by the inverse of its blended skinning transform and pushed
   out there along the field gradient at its rest place by a smooth ramp of its distance
   d (``clearance - d`` below ``clearance - w``, 0 above ``clearance + w``, quadratic
   between: 1-Lipschitz in d, so the push never snaps), the amounts replaced by their
   smooth envelope over the panel grid (``smooth_push``), once more by the ramp of what
   is left, and mapped forward; the displacements go through the seams' weld so the
   garment stays closed. Its nearest body points move with nearly the same blended
   transform, so distances to the body are kept to first order; where the skinning bends
   strongly (elbow, knee creases) this is an approximation, which :func:`penetration`
   measures independently on the posed body.
5. *Posed pass* (``posed_pass``), against the posed body mesh itself (UsdSkel's points),
   for what the inverse skinning of step 4 misses in creases: a k-d tree of the posed
   body vertices (built per pose) screens the refined vertices (those less than the
   ramp's reach plus 0.5 mm above the tangent plane of their nearest body vertex); each
   of those gets its exact local signed distance (closest point on the one-rings of its
   two nearest body vertices, angle-weighted pseudonormal sign: :class:`_PosedSurface`)
   and moves out along the pseudonormal by the same smooth ramp, capped (up to four
   rounds, each on what the last moved); no vertex snaps to a closest point. (The
   pseudonormal still turns over where a vertex crosses the middle of a thin part, a
   swinging hand passing through the shirt's side: the cap bounds that jump.) A vertex caught in
   a crease narrower than twice the clearance (a skirt's hem between thigh and calf in a
   deep squat) cannot be the clearance away from both sides and may stay up to the
   clearance inside one of them.
6. *Exact pass* (``exact_pass``): the local sign of step 5 is exact on a closed manifold
   body that does not intersect itself. A posed body does intersect itself (the calf
   inside the thigh in a squat, the forearm in the upper arm at a bent elbow), and there
   the nearest sheet can be one inside another part; step 5 sees it when the two
   one-rings disagree where the vertices end up. Then (``"auto"``), or always
   (``"always"``), every vertex is signed by libigl's fast winding number and whatever
   is inside goes to its closest surface point (AABB tree) plus the clearance.

Every step is a fixed sequence of Lipschitz maps of the skinning transforms, so a
frame's folds are a continuous function of its own pose (no warm start from another
frame); ``docs/dress/shot_continuity.py`` measures it on a slerped animation with
:mod:`usdgarment.dress.shot_metrics`.

Set-up cost: skin-weight transfer for control points and refined vertices (exact closest
triangles, each part's garment from its own body triangles: ``BodyPart.skin_faces``).
Per-pose cost: ``benchmarks/bench_dress.py`` (figures in docs/dress/README.md). On the
caller's thread: step 2b (four sparse solves and field lookups on the control points),
the buckling-mesh evaluation (panels of one grid shape stacked), step 4 (one trilinear
field lookup per refined vertex, the ramp for those near the body), step 5's local
distances for the vertices near the body. On a worker thread: the refined vertices'
blended transforms and the posed body's k-d tree and normals beside the evaluation,
then step 5's nearest-vertex query (pykdtree, without the GIL) beside step 4. A pose where the body
intersects itself near the garment adds step 6's winding numbers (about 70 ms).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray
from scipy import ndimage
from scipy.sparse.linalg import splu

from usdgarment._threads import submit
from usdgarment.body.body import Body
from usdgarment.body.distance_field import DistanceField
from usdgarment.body.skinning import transfer_weights
from usdgarment.dress._posed_surface import _PosedSurface
from usdgarment.dress.body_parts import BodyPart, body_parts
from usdgarment.dress.control_mesh import ControlGrid, fit_control_mesh
from usdgarment.dress.to_3d import lift_control_grid
from usdgarment.folds.buckling_mesh import BucklingMesh
from usdgarment.folds.fabrics import fabric as _fabric
from usdgarment.geometry import point_segment_distance as _point_segment_distance
from usdgarment.patterns.pack import Packing
from usdgarment.patterns.pattern import Pattern
from usdgarment.sketch.garment_mesh import GarmentMesh

__all__ = ["Dressing"]

# The numeric options that Dressing.check_options checks for being finite numbers.
_NUMBER_OPTIONS = (
    "clearance",
    "loose_gap",
    "sleeve_push",
    "bend_spread",
    "weld_tol",
    "gravity",
    "stretch_limit",
    "limit_iterations",
    "seam_blend",
)
# Step 2b: weight of the pull towards the skinned control points against one constraint
# (small: where skinning would stretch the cloth, the cloth slides instead).
_ANCHOR = 0.002
# cm: the rest-space push-outs of steps 2b and 4 saturate smoothly at about this depth
# (deeper "inside" in rest space is mostly inverse skinning's error; step 5 checks the
# posed body itself).
_PUSH_CAP = 1.5
_POSED_ROUNDS = 4  # step 5's rounds, each on what the last one moved
_REQUERY_CM = 0.5  # step 4 moves beyond which step 5's screen asks the k-d tree again
_SEAM_REACH = 3.0  # times the attach tolerance, for border vertices sewn to that panel

log = logging.getLogger(__name__)


def _weight_matrix(idx: NDArray, w: NDArray, n_joints: int) -> sp.csr_matrix:
    """(n, J) sparse skin-weight matrix from k influences per point."""
    n, k = idx.shape
    rows = np.repeat(np.arange(n), k)
    return sp.csr_matrix((w.ravel(), (rows, idx.ravel())), shape=(n, n_joints))


def _blend(W: sp.csr_matrix, M: NDArray) -> NDArray[np.float64]:
    """(n,4,3) blended affine parts of the skinning matrices (row-vector convention)."""
    return (W @ M[:, :, :3].reshape(len(M), 12)).reshape(-1, 4, 3)


def _inv3_rows(T: NDArray) -> NDArray[np.float64]:
    """Inverses of n 3x3 matrices given as rows (9, n) (row-major entries), by the
    adjugate; (9, n) rows again (contiguous rows: faster than strided (n,3,3) slices)."""
    a, b, c, d, e, f, g, h, i = T[:9]
    A, B, C = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * A + b * B + c * C
    out = np.empty((9, T.shape[1]))
    out[0], out[3], out[6] = A, B, C
    out[1], out[4], out[7] = c * h - b * i, a * i - c * g, b * g - a * h
    out[2], out[5], out[8] = b * f - c * e, c * d - a * f, a * e - b * d
    out /= det
    return out


def _capped(x: NDArray) -> NDArray[np.float64]:
    """``_PUSH_CAP tanh(x / _PUSH_CAP)``: x for small pushes, at most the cap for deep
    ones (smooth, 1-Lipschitz)."""
    return _PUSH_CAP * np.tanh(x / _PUSH_CAP)


def _ramp(d: NDArray, clearance: float, width: float) -> NDArray[np.float64]:
    """Push-out amount (cm) for a signed distance d: ``clearance - d`` below
    ``clearance - width``, 0 above ``clearance + width``, a quadratic between (C1,
    1-Lipschitz in d, and d + ramp(d) >= clearance - width / 4 wherever it acts)."""
    x = clearance + width - d
    return np.where(x >= 2.0 * width, x - width, np.where(x > 0.0, x * x / (4.0 * width), 0.0))


class Dressing:
    """Garment with procedural folds for every pose of the mannequin (Sec. 6.1, 6.2).

    Parameters
    ----------
    garment : the developable garment (V cm, rest pose of ``body``).
    patterns : its sewing patterns (``make_pattern``), one per panel; their order is the
        order of the ``Packing`` given to :meth:`st`.
    body : the skinned mannequin.
    field : the rest body's distance field (``DistanceField.from_mesh``).
    fabric : a fabric name (``usdgarment.folds.fabric``) or lambda in cm^0.5 (Eq. 7).
    clearance : smallest distance to the body in cm (default 2 mm).
    subdiv : refined quads per control-grid cell side of the buckling mesh (3: a patch is
        6 x 6 quads; 4 looks the same on the examples and costs 1.8 times as much).
    gravity : in [0, 1], the fraction of its gap to the body by which a loose control point
        is pulled across the axis (0: off).
    loose_gap : cm; control points closer than this to the rest body are not loose.
    sleeve_push : cm, axial displacement of the cuff towards the shoulder on arm parts
        (decreasing linearly to 0 at the top row); 0: off.
    bend_spread : cm, standard deviation along the axis of the averaging of the control
        points' skin weights on arm and leg parts (step 2); 0: off.
    parts : body parts (default :func:`body_parts` of garment and body).
    weld_tol : cm; border columns of two panels closer than this at rest are one seam.
    smooth_push : in step 4, replace the per-vertex push-out displacements by their smooth
        envelope over the panel grid (then push the residual), so pushed regions stay
        smooth instead of faceted.
    posed_pass : run step 5 (needs one closed body surface: on a union of overlapping
        meshes, such as the capsule test body, hidden inner sheets would push points
        out wrongly).
    exact_pass : step 6: ``"auto"`` (default) when step 5 finds the posed body
        intersecting itself near the garment, or always when ``posed_pass`` is off;
        ``"always"``; ``"never"``. It costs about 60 ms per pose for the shirt (libigl's
        winding-number octree and AABB tree of the posed body, built per pose).
    stretch_limit : step 2b, the longest a control-grid edge may be, in times its
        pattern length (>= 1; 1.03 by default).
    limit_iterations : step 2b's local / global steps (0: no strain limiting).
    seam_blend : step 2's rounds of averaging the control points' skin weights over the
        control graph (0: off).

    Attributes
    ----------
    parts, grids : the body parts and the control grids (:class:`ControlGrid`).
    meshes : one ``BucklingMesh`` per pattern.
    rest_controls : list of (nr, nc, 3) control points on the developable surface.
    faces : (m,3) int64, triangles of the combined folds mesh.
    pattern_uv : (NV,2) float64, pattern coordinates (cm) per vertex.
    panel_of_face : (m,) int64, panel id per face.
    vertex_offsets : (P+1,) start of each pattern's vertices in the combined mesh.
    control_offsets : (P+1,) start of each pattern's control points in
        :meth:`control_points` (row-major (nr, nc) grids).
    n_vertices : NV.
    rest_points : (NV,3) float64, the folds mesh in the rest pose before collisions (cm).
    """

    def __init__(
        self,
        garment: GarmentMesh,
        patterns: Sequence[Pattern],
        body: Body,
        field: DistanceField,
        fabric: str | float = "cotton",
        *,
        clearance: float = 0.2,
        subdiv: int = 3,
        gravity: float = 0.0,
        loose_gap: float = 2.0,
        sleeve_push: float = 0.0,
        bend_spread: float = 6.0,
        parts: Sequence[BodyPart] | None = None,
        weld_tol: float = 1.0,
        posed_pass: bool = True,
        smooth_push: bool = True,
        exact_pass: str = "auto",
        stretch_limit: float = 1.03,
        limit_iterations: int = 4,
        seam_blend: int = 4,
    ):
        if len(patterns) == 0:
            raise ValueError("patterns is empty")
        self.check_options(
            clearance=clearance,
            gravity=gravity,
            loose_gap=loose_gap,
            sleeve_push=sleeve_push,
            bend_spread=bend_spread,
            weld_tol=weld_tol,
            exact_pass=exact_pass,
            stretch_limit=stretch_limit,
            limit_iterations=limit_iterations,
            seam_blend=seam_blend,
        )
        lam = _fabric(fabric).lam if isinstance(fabric, str) else float(fabric)
        self.body = body
        self.field = field
        self.clearance = float(clearance)
        self._posed_reach = 4.0
        self._ramp_width = 0.1  # cm, the fall-off of the smooth push-outs (_ramp)
        # Step 5 asks the vertices less than this above their nearest body vertex's tangent
        # plane (the ramp acts below clearance + width; the plane is not the surface).
        self._posed_screen = self.clearance + self._ramp_width + 0.05
        self.posed_pass = bool(posed_pass)
        self.smooth_push = bool(smooth_push)
        self.exact_pass = exact_pass
        self.patterns = tuple(patterns)
        self.parts = tuple(parts) if parts is not None else body_parts(garment, body)
        self.grids: tuple[ControlGrid, ...] = fit_control_mesh(self.patterns, self.parts, lam)
        rest = [
            lift_control_grid(pt, g.uv) for pt, g in zip(self.patterns, self.grids, strict=True)
        ]
        pairs = self._seam_pairs(rest, weld_tol)
        for (p, c), (q, d) in pairs:
            mean = 0.5 * (rest[p][:, c] + rest[q][:, d])
            rest[p][:, c] = mean
            rest[q][:, d] = mean
        self.rest_controls = rest
        self.meshes = [
            BucklingMesh(R, g.uv, subdiv=subdiv, keep_area=True)
            for R, g in zip(rest, self.grids, strict=True)
        ]
        self._stacks = BucklingMesh.stacks(self.meshes)
        self._c_normals = np.concatenate([m.rest_normals.reshape(-1, 3) for m in self.meshes])
        sizes = [m.n_vertices for m in self.meshes]
        self.vertex_offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        self.n_vertices = int(self.vertex_offsets[-1])
        self.faces = np.concatenate(
            [m.faces + o for m, o in zip(self.meshes, self.vertex_offsets[:-1], strict=True)]
        )
        self.pattern_uv = np.concatenate([m.uv for m in self.meshes])
        self.panel_of_face = np.concatenate(
            [
                np.full(len(m.faces), pt.panel, np.int64)
                for m, pt in zip(self.meshes, self.patterns, strict=True)
            ]
        )
        self._weld = self._weld_matrix(pairs)
        # Control points at rest after the external forces and the rest push-out.
        shapes = [R.shape[:2] for R in rest]
        self.control_offsets = np.concatenate([[0], np.cumsum([a * b for a, b in shapes])])
        C = np.concatenate([R.reshape(-1, 3) for R in rest])
        self._c_rest = C
        C_mod = C + self._forces(C, gravity, loose_gap, sleeve_push)
        self._c_posed_rest = field.push_out(C_mod, self.clearance)
        self._c_idx, self._c_w = self._transfer(C, self.control_offsets)
        if bend_spread > 0:
            self._c_idx, self._c_w = self._spread_along_limbs(bend_spread)
        self.stretch_limit = float(stretch_limit)
        self.limit_iterations = int(limit_iterations)
        self._set_constraints(pairs, weld_tol)
        if seam_blend > 0:
            self._c_idx, self._c_w = self._blend_across_seams(int(seam_blend))
        V0 = self._evaluate(self._c_rest)
        S = self._attach_matrix(V0, 2.0 * weld_tol)
        # The border vertices that follow another panel's border (not seam welds).
        self._attached = np.zeros(self.n_vertices, bool) if S is None else S.diagonal() != 1.0
        if S is not None:
            S = (S @ S @ S).tocsr()  # chains: a sleeve back on a sleeve front on the torso
            self._weld = S if self._weld is None else (S @ self._weld).tocsr()
        sq = self._weld.multiply(self._weld) if self._weld is not None else None
        self._attach_w2 = (
            np.ones(self.n_vertices) if sq is None else np.asarray(sq.sum(axis=1)).ravel()
        )
        # The rest spline through the control points strays from the developable surface
        # where the grid is coarse for its curvature or skewed (a sleeve cap: up to 5 cm,
        # the cloth 1.1-1.2 times its pattern area at rest). Each refined vertex keeps the
        # difference to its own pattern place on the surface as a detail, carried per pose
        # by its blended skinning transform (step 3).
        lifted = np.concatenate(
            [lift_control_grid(pt, m.uv) for pt, m in zip(self.patterns, self.meshes, strict=True)]
        )
        detail = lifted - self._evaluate(self._c_rest)
        self._detail = detail if self._weld is None else self._weld @ detail
        V0 = self._evaluate(self._c_posed_rest) + self._detail
        self.rest_points = V0
        self._v_grad = field.gradient(V0)
        self._v_idx, self._v_w = self._transfer(V0, self.vertex_offsets)
        J = len(body.joint_names)
        self._c_W = _weight_matrix(self._c_idx, self._c_w, J)
        W = _weight_matrix(self._v_idx, self._v_w, J)
        if self._weld is not None:
            # A welded or attached vertex moves with the vertices it follows: it takes their
            # skin weights too, so that step 4 maps it back to rest space with the
            # transform that moved it (with its own, an armhole vertex held by the torso
            # and skinned to the arm lands deep inside the rest body as the arm rises).
            W = (self._weld @ W).tocsr()
            W = (sp.diags(1.0 / np.maximum(np.asarray(W.sum(axis=1)).ravel(), 1e-12)) @ W).tocsr()
        self._v_W = W
        self._c_grad = field.gradient(self._c_posed_rest)
        # Steps 5-6: the body's topology once; its posed points, normals and k-d tree for
        # the last pose asked for (a shot of thousands of frames must not hold one each).
        self._surface = _PosedSurface(body.faces, len(body.points)) if posed_pass else None
        self._surface_pose = -1
        self._tree_pose = -1
        log.info(
            "dressing: %d panels, %d control points, %d fold vertices, %d faces",
            len(self.patterns),
            len(C),
            self.n_vertices,
            len(self.faces),
        )

    @staticmethod
    def check_options(**options) -> None:
        """Raise ValueError, naming the option, for a value the constructor refuses (what
        the command line checks before any work); the options not given are not checked."""
        for name, v in options.items():
            if name == "exact_pass":
                if v not in ("auto", "always", "never"):
                    raise ValueError(f"exact_pass must be 'auto', 'always' or 'never', got {v!r}")
                continue
            if name not in _NUMBER_OPTIONS:
                raise ValueError(f"unknown option {name!r}")
            if isinstance(v, bool) or not isinstance(v, int | float | np.floating | np.integer):
                raise ValueError(f"{name} must be a number, got {v!r}")
            if not np.isfinite(v):
                raise ValueError(f"{name} must be finite, got {v!r}")
        if options.get("bend_spread", 0.0) < 0:
            raise ValueError(f"bend_spread must be >= 0 cm, got {options['bend_spread']!r}")
        if options.get("stretch_limit", 1.0) < 1.0:
            raise ValueError(f"stretch_limit must be >= 1, got {options['stretch_limit']!r}")
        for name in ("limit_iterations", "seam_blend"):
            if options.get(name, 0) < 0:
                raise ValueError(f"{name} must be >= 0, got {options[name]!r}")
        if not 0.0 <= options.get("gravity", 0.0) <= 1.0:
            raise ValueError(f"gravity must be in [0, 1], got {options['gravity']!r}")

    # ------------------------------------------------------------------ set-up helpers
    def _transfer(self, P, offsets):
        """Skin weights of points P (pattern i owns rows offsets[i]:offsets[i+1]) from the
        body triangles of each pattern's part (``BodyPart.skin_faces``)."""
        b = self.body
        idx = np.zeros((len(P), 4), np.int64)
        w = np.zeros((len(P), 4))
        part_of = {p: part for part in self.parts for p in part.panels}
        groups: dict[int, list[int]] = {}
        for i, pt in enumerate(self.patterns):
            part = part_of.get(pt.panel)
            groups.setdefault(-1 if part is None else self.parts.index(part), []).append(i)
        for g, members in sorted(groups.items()):
            rows = np.concatenate([np.arange(offsets[i], offsets[i + 1]) for i in members])
            skin = None if g < 0 else self.parts[g].skin_faces
            F = b.faces if skin is None else b.faces[skin]
            idx[rows], w[rows] = transfer_weights(
                P[rows], b.points, F, b.joint_indices, b.joint_weights
            )
        return idx, w

    def _spread_along_limbs(self, sigma):
        """Step 2's ``bend_spread``: on arm and leg panels, every control point's skin
        weights become the Gaussian-weighted mean (sigma cm of rest arc length along its
        column) of its column's; the 8 largest are kept, renormalised."""
        J = len(self.body.joint_names)
        W = _weight_matrix(self._c_idx, self._c_w, J).toarray()
        for i, (R, g) in enumerate(zip(self.rest_controls, self.grids, strict=True)):
            if not g.part.startswith(("arm", "leg")):
                continue
            nr, nc = R.shape[:2]
            o = self.control_offsets[i]
            G = W[o : o + nr * nc].reshape(nr, nc, J)
            seg = np.linalg.norm(np.diff(R, axis=0), axis=2)
            s = np.concatenate([np.zeros((1, nc)), np.cumsum(seg, axis=0)])
            d = (s[:, None, :] - s[None, :, :]) / sigma  # (nr, nr, nc)
            K = np.exp(-0.5 * d * d)
            K /= K.sum(axis=1, keepdims=True)
            W[o : o + nr * nc] = np.einsum("ijc,jcq->icq", K, G).reshape(-1, J)
        k = min(8, J)
        idx = np.argsort(-W, axis=1, kind="stable")[:, :k]
        w = np.take_along_axis(W, idx, axis=1)
        w /= w.sum(axis=1, keepdims=True)
        return idx.astype(np.int64), w

    def _blend_across_seams(self, steps):
        """Step 2's skin weights made continuous across the seams: ``steps`` rounds of
        averaging every control point's weights with the mean of its neighbours in the
        constraint graph (grid edges, seams, border nodes held by another panel), so
        that an armhole's two sides (torso and sleeve) move with one blended transform
        and the cloth between does not tear into blades as the arm rises; the 8 largest
        weights kept, renormalised."""
        J = len(self.body.joint_names)
        W = _weight_matrix(self._c_idx, self._c_w, J).toarray()
        a, b = self._k_a, self._k_b
        n = len(W)
        A = sp.csr_matrix((np.ones(2 * len(a)), (np.r_[a, b], np.r_[b, a])), shape=(n, n))
        deg = np.maximum(np.asarray(A.sum(axis=1)).ravel(), 1.0)
        avg = (sp.diags(0.5 / deg) @ A).tocsr()
        for _ in range(steps):
            W = 0.5 * W + avg @ W
        k = min(8, J)
        idx = np.argsort(-W, axis=1, kind="stable")[:, :k]
        w = np.take_along_axis(W, idx, axis=1)
        w /= w.sum(axis=1, keepdims=True)
        return idx.astype(np.int64), w

    def _seam_pairs(self, rest, tol):
        cols = []
        for p, R in enumerate(rest):
            for c in (0, R.shape[1] - 1):
                cols.append((p, c))
        pairs, used = [], set()
        for i, (p, c) in enumerate(cols):
            if (p, c) in used:
                continue
            best, best_d = None, tol
            for q, d in cols[i + 1 :]:
                if (q, d) in used or (q == p and d == c) or rest[q].shape[0] != rest[p].shape[0]:
                    continue
                dist = float(np.max(np.linalg.norm(rest[p][:, c] - rest[q][:, d], axis=1)))
                if dist < best_d:
                    best, best_d = (q, d), dist
            if best is not None:
                pairs.append(((p, c), best))
                used.update({(p, c), best})
                log.debug(
                    "seam: %s col %d <-> %s col %d (%.2f cm)",
                    self.patterns[p].name,
                    c,
                    self.patterns[best[0]].name,
                    best[1],
                    best_d,
                )
        return pairs

    def _weld_matrix(self, pairs):
        n = self.n_vertices
        rows, cols = [], []
        for (p, c), (q, d) in pairs:
            NRp, NCp = self.meshes[p].grid_shape
            NRq, NCq = self.meshes[q].grid_shape
            I = np.arange(NRp)
            Jp = 0 if c == 0 else NCp - 1
            Jq = 0 if d == 0 else NCq - 1
            a = self.vertex_offsets[p] + I * NCp + Jp
            b = self.vertex_offsets[q] + I * NCq + Jq
            rows += [a, b]
            cols += [b, a]
        if not rows:
            return None
        a = np.concatenate(rows)
        b = np.concatenate(cols)
        A = sp.coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n)).tocsr()
        A = A + sp.identity(n, format="csr")
        ncomp, lab = sp.csgraph.connected_components(A, directed=False)
        G = sp.csr_matrix((np.ones(n), (lab, np.arange(n))), shape=(ncomp, n))
        cnt = np.asarray(G.sum(axis=1)).ravel()
        return (G.T @ sp.diags(1.0 / cnt) @ G).tocsr()

    def _set_constraints(self, pairs, weld_tol):
        """Step 2b's constraints on the control points: every grid edge (a thread of the
        weave; shear stays free, as in woven cloth) at most ``stretch_limit`` times its
        length on the pattern (or at rest, where the rest push-out already made it
        longer), the two columns of a seam together, and a border node held by an
        earlier panel's border (a sleeve's armhole on the torso, as ``_attach_matrix``
        does for the refined vertices) at most as far from that panel's nearest border
        node as at rest."""
        C0 = self._c_posed_rest
        a_list, b_list, lim = [], [], []
        grid_idx = []
        for i, g in enumerate(self.grids):
            nr, nc = g.shape
            ids = self.control_offsets[i] + np.arange(nr * nc).reshape(nr, nc)
            grid_idx.append(ids)
            uv = g.uv
            for sa, sb in (
                ((slice(None), slice(0, -1)), (slice(None), slice(1, None))),
                ((slice(0, -1), slice(None)), (slice(1, None), slice(None))),
            ):
                a, b = ids[sa].ravel(), ids[sb].ravel()
                l_uv = np.linalg.norm(uv[sa] - uv[sb], axis=-1).ravel()
                l_0 = np.linalg.norm(C0[a] - C0[b], axis=1)
                a_list.append(a)
                b_list.append(b)
                lim.append(self.stretch_limit * np.maximum(l_uv, l_0))
        held = set()
        for (p, c), (q, d) in pairs:
            a, b = grid_idx[p][:, c], grid_idx[q][:, d]
            a_list.append(a)
            b_list.append(b)
            lim.append(np.zeros(len(a)))
            held.update(a.tolist())
            held.update(b.tolist())
        order = sorted(range(len(self.grids)), key=lambda i: (self.grids[i].part != "torso", i))
        name_of = [pt.name for pt in self.patterns]

        def border(i):
            ids = grid_idx[i]
            return np.unique(np.concatenate([ids[0], ids[-1], ids[:, 0], ids[:, -1]]))

        for pos, i in enumerate(order[1:], start=1):
            q = np.array([v for v in border(i) if v not in held], np.int64)
            if len(q) == 0:
                continue
            o = self.control_offsets[i]
            uvq = self.grids[i].uv.reshape(-1, 2)[q - o]
            partner = self.patterns[i].border_partner(uvq)
            for j in order[:pos]:
                qq = q[partner == name_of[j]]
                if len(qq) == 0:
                    continue
                t = border(j)
                D = np.linalg.norm(C0[qq][:, None] - C0[t][None], axis=2)
                k = np.argmin(D, axis=1)
                dist = D[np.arange(len(qq)), k]
                near = dist < _SEAM_REACH * 2.0 * weld_tol
                a_list.append(qq[near])
                b_list.append(t[k[near]])
                lim.append(dist[near])
        a = np.concatenate(a_list).astype(np.int64)
        b = np.concatenate(b_list).astype(np.int64)
        n = len(C0)
        E = len(a)
        ends = np.concatenate([a, b])
        signs = np.concatenate([np.ones(E), -np.ones(E)])
        inc = sp.csr_matrix((signs, (ends, np.tile(np.arange(E), 2))), shape=(n, E))
        self._k_a, self._k_b, self._k_limit, self._k_inc = a, b, np.concatenate(lim), inc
        # The global step's matrix (constant: factorised once, on first use).
        self._k_matrix = (inc @ inc.T + _ANCHOR * sp.identity(n)).tocsc()
        self._k_lu = None

    def __getstate__(self) -> dict:
        # A SuperLU factorisation does not pickle: it is made again on first use.
        return {**self.__dict__, "_k_lu": None}

    def _forces(self, C, gravity, loose_gap, sleeve_push):
        D = np.zeros_like(C)
        for part in self.parts:
            members = [i for i, pt in enumerate(self.patterns) if pt.panel in part.panels]
            if not members:
                continue
            sl = np.concatenate(
                [np.arange(self.control_offsets[i], self.control_offsets[i + 1]) for i in members]
            )
            P = C[sl]
            a = part.axis
            if gravity > 0:
                gap = self.field.sample(P)
                amount = gravity * np.clip(gap - max(loose_gap, self.clearance), 0.0, None)
                ctr = P.mean(axis=0)
                r = (P - ctr) - np.outer((P - ctr) @ a, a)
                rn = np.linalg.norm(r, axis=1, keepdims=True)
                D[sl] -= amount[:, None] * np.divide(r, rn, out=np.zeros_like(r), where=rn > 0)
            if sleeve_push and part.name.startswith("arm"):
                for i in members:
                    nr, nc = self.rest_controls[i].shape[:2]
                    f = 1.0 - np.repeat(np.arange(nr) / (nr - 1), nc)
                    s = slice(self.control_offsets[i], self.control_offsets[i + 1])
                    D[s] += sleeve_push * f[:, None] * a
        return D

    def _evaluate(self, C, N=None):
        """Step 3: every panel's buckling mesh on its posed control points (panels of one
        control-grid shape, such as the four sleeve panels, in one stacked pass); N: the
        reference normals of the control points (``BucklingMesh.evaluate_many``)."""
        V = np.empty((self.n_vertices, 3))

        def grids(X, members):
            o = self.control_offsets
            return np.stack(
                [X[o[i] : o[i + 1]].reshape(*self.meshes[i].control_shape, 3) for i in members]
            )

        for members, stack in self._stacks:
            out = stack.evaluate_many(grids(C, members), None if N is None else grids(N, members))
            for b, i in enumerate(members):
                V[self.vertex_offsets[i] : self.vertex_offsets[i + 1]] = out[b]
        return V if self._weld is None else self._weld @ V

    def _border_polylines(self, i):
        """Vertex index sequences of the four border lines of mesh i's refined grid."""
        NR, NC = self.meshes[i].grid_shape
        g = self.vertex_offsets[i] + np.arange(NR * NC).reshape(NR, NC)
        return [g[0], g[-1], g[:, 0], g[:, -1]]

    def _attach_matrix(self, V0, tol):
        """Seams that are not two matching border columns (a sleeve's armhole on the torso,
        the shoulder seam between the top rows of front and back): every border vertex of
        a panel within ``tol`` (at rest) of the border lines of panels earlier in the order
        (torso first, then pattern order) follows the closest point of the nearest such
        line, so the garment stays closed there."""
        order = sorted(range(len(self.grids)), key=lambda i: (self.grids[i].part != "torso", i))
        name_of = [pt.name for pt in self.patterns]
        rows, cols, vals = [], [], []
        for pos, i in enumerate(order[1:], start=1):
            earlier = order[:pos]
            q = np.unique(np.concatenate(self._border_polylines(i)))
            partner = self.patterns[i].border_partner(self.pattern_uv[q])
            # A vertex on a seam to an earlier panel looks for that panel's border only,
            # and farther (the armhole's middle stands a few cm off the torso's at rest).
            groups = [(q[partner == name_of[j]], [j], _SEAM_REACH * tol) for j in earlier]
            # A vertex on no seam (a hem, a cuff, a seam's end) joins whichever earlier
            # border is that close; one sewn to a later panel does not (a sleeve's
            # underarm seam lies along the torso's side at rest but is not sewn to it).
            groups.append((q[partner == ""], earlier, tol))
            for qq, panels, reach in groups:
                if len(qq) == 0:
                    continue
                lines = [ln for j in panels for ln in self._border_polylines(j)]
                A = np.concatenate([ln[:-1] for ln in lines])
                B = np.concatenate([ln[1:] for ln in lines])
                d, t = _point_segment_distance(V0[qq], V0[A], V0[B])
                k = np.argmin(d, axis=1)
                near = d[np.arange(len(qq)), k] < reach
                qq, k = qq[near], k[near]
                tk = t[np.flatnonzero(near), k]
                rows += [qq, qq]
                cols += [A[k], B[k]]
                vals += [1.0 - tk, tk]
        if not rows:
            return None
        r = np.concatenate(rows)
        n = self.n_vertices
        keep = np.setdiff1d(np.arange(n), r)
        S = sp.csr_matrix(
            (
                np.concatenate(vals + [np.ones(len(keep))]),
                (np.concatenate([r, keep]), np.concatenate(cols + [keep])),
            ),
            shape=(n, n),
        )
        log.debug("attached %d border vertices to earlier panels", len(np.unique(r)))
        return S

    # ------------------------------------------------------------------ per pose
    @property
    def n_poses(self) -> int:
        return int(self.body.skinning_transforms.shape[0])

    def control_points(self, k: int) -> NDArray[np.float64]:
        """(Nc,3) posed control points of all panels for pose index k (steps 1-2b)."""
        return self._controls(k)[0]

    def _controls(self, k):
        """Steps 1-2b for pose k: the control points and their reference normals (the
        rest control mesh's normals carried by each point's blended transform)."""
        M = self._transforms(k)
        A = _blend(self._c_W, M)
        P = self._c_posed_rest
        L = A[:, :3]
        C = np.einsum("nj,nji->ni", P, L) + A[:, 3]
        N = np.einsum("nj,nji->ni", self._c_normals, L)
        N /= np.maximum(np.sqrt(np.einsum("ij,ij->i", N, N)), 1e-12)[:, None]
        if self.limit_iterations == 0:
            return C, N
        Linv = _inv3_rows(np.ascontiguousarray(A.reshape(-1, 12).T)).T.reshape(-1, 3, 3)
        return self._limit_strain(C, L, A[:, 3], Linv), N

    def _limit_strain(self, C, L, t, Linv):
        """Step 2b, strain limiting coupled with the collisions: ``limit_iterations``
        local / global steps (projective dynamics). Local: every constraint's current
        vector, shortened to its limit where it is longer (:meth:`_set_constraints`;
        compressed cloth keeps its vector, so it still buckles). Global: the points
        nearest to those vectors, pulled lightly (``_ANCHOR``) towards the skinned points
        C, one sparse solve with a matrix factorised once. Then the push out of the body
        (rest space through each point's own blended transform L, t; the smooth
        :func:`_ramp` along the field gradient). A fixed number of Lipschitz maps: the
        result is a Lipschitz function of the pose, with no threshold that switches."""
        if self._k_lu is None:
            self._k_lu = splu(self._k_matrix)
        a, b, lim, inc = self._k_a, self._k_b, self._k_limit, self._k_inc
        anchor = _ANCHOR * C
        X = C
        for _ in range(self.limit_iterations):
            d = X[a] - X[b]
            ln = np.sqrt(np.einsum("ij,ij->i", d, d))
            r = d * np.minimum(1.0, lim / np.maximum(ln, 1e-12))[:, None]
            X = self._k_lu.solve(inc @ r + anchor)
            q = np.einsum("nj,nji->ni", X - t, Linv)
            X = X + np.einsum("nj,nji->ni", self._field_push(q, self._c_grad), L)
        return X

    def _field_push(self, q, G):
        """(n,3) rest-space displacements of rest-space points q: the smooth ramp of their
        distance (at most about ``_PUSH_CAP``, :func:`_capped`) along the unit directions
        G (n,3) (the field gradient at each point's rest place: fixed, so the push turns
        continuously with the pose; the gradient at q switches across the medial axis of
        the body, where inverse skinning takes armpit cloth with the arm raised); 0
        outside the field's box, which reaches beyond the body by more than the ramp."""
        lo, hi = self.field.bounds
        out = np.zeros_like(q)
        inb = np.flatnonzero(np.all((q > lo) & (q < hi), axis=1))
        if len(inb) == 0:
            return out
        r = _capped(
            _ramp(self.field.sample(np.take(q, inb, axis=0)), self.clearance, self._ramp_width)
        )
        out[inb] = r[:, None] * np.take(G, inb, axis=0)
        return out

    def _transforms(self, k):
        T = self.body.skinning_transforms
        if not (isinstance(k, (int, np.integer)) and 0 <= k < len(T)):
            raise ValueError(f"k must be a pose index in [0, {len(T)}), got {k!r}")
        return T[int(k)]

    def pose(self, k: int) -> NDArray[np.float64]:
        """Folds mesh points for pose index k (time ``body.times[k]``), Sec. 6.2 steps 1-6.

        The posed body's k-d tree and geometry and the refined vertices' blended skinning
        transforms are computed on a worker thread while steps 1-3 run, step 5's
        nearest-vertex query there while step 4 runs (the k-d tree and numpy's large
        array operations do not hold the GIL). The result does not depend on the timing.
        Not thread-safe: one Dressing poses one frame at a time.

        Returns
        -------
        (NV,3) float64, cm; triangles in :attr:`faces`.
        """
        M = self._transforms(k)
        k = int(k)
        jobs = {"frames": submit(self._vertex_frames, M)}
        if self.posed_pass:
            jobs["tree"] = submit(self._posed_tree, k)
            jobs["geometry"] = submit(self._posed_surface, k)
        try:
            return self._pose(k, jobs)
        finally:  # no worker task outlives the call (it would write the next pose's state)
            for job in jobs.values():
                job.exception()

    def _pose(self, k, jobs):
        """Steps 1-6 for pose k, with :meth:`pose`'s worker jobs."""
        V = self._evaluate(*self._controls(k))
        if self.posed_pass:
            # Step 5's screen query on the worker while step 4 runs here (the k-d tree
            # query does not hold the GIL); step 4 works on a copy of V and the vertices
            # it moves are asked again in step 5.
            jobs["screen"] = submit(self._screen_query, jobs["tree"], V)
        L, t, Linv = jobs["frames"].result()
        V = V + np.einsum("nj,nji->ni", self._detail, L)
        V, moved = self._rest_push(V, L, t, Linv)
        overlaps = True
        if self.posed_pass:
            jobs["geometry"].result()
            dist, j = jobs["screen"].result()
            if len(moved):
                dist[moved], j[moved] = self._surface.nearest(
                    np.take(V, moved, axis=0), 1, self._posed_reach
                )
            V, overlaps = self._posed_pass(V, k, dist, j)
        if self.exact_pass == "always" or (self.exact_pass == "auto" and overlaps):
            V = self._exact_pass(V, k)
        return V

    def _rest_push(self, V, L, t, Linv):
        """Step 4: the refined vertices in rest space (each through its own blended
        transform), pushed out along the field gradient at their rest place by the smooth
        :func:`_ramp` of their distance (its envelope over the panel grid with
        ``smooth_push``), then once more by the ramp of what is left, and mapped forward.
        Returns the new V and the indices of the vertices it moved by more than
        ``_REQUERY_CM``."""
        c, w = self.clearance, self._ramp_width
        q = np.einsum("nj,nji->ni", V - t, Linv)
        lo, hi = self.field.bounds  # beyond the box (10 cm round the body) no push
        inb = np.flatnonzero(np.all((q > lo) & (q < hi), axis=1))
        d = self.field.sample(np.take(q, inb, axis=0))
        near = inb[d < c + w]
        if len(near) == 0:
            return V, near
        amount = np.zeros(len(V))
        amount[near] = _capped(_ramp(d[d < c + w], c, w))
        if self.smooth_push:
            amount = self._smooth_amount(amount)
        moved = np.flatnonzero(amount > 0.0)
        G = np.take(self._v_grad, moved, axis=0)
        qm = np.take(q, moved, axis=0) + amount[moved, None] * G
        qm += self._field_push(qm, G)
        D = np.zeros_like(V)
        Lm = np.take(L, moved, axis=0)
        D[moved] = np.einsum("nj,nji->ni", qm - np.take(q, moved, axis=0), Lm)
        D = self._welded(D)
        # The vertices moved far enough for their nearest posed body vertex (step 5's
        # screen) to be asked again; the others keep the one found before the move.
        far = np.flatnonzero(np.einsum("ij,ij->i", D, D) > _REQUERY_CM**2)
        return V + D, far

    def _welded(self, D):
        """Displacements D (n,3) as the seams carry them: a welded or attached vertex
        moves as the vertices it follows, so the garment stays closed. What that leaves
        an attached vertex short of its own push (an armhole vertex on the chord between
        two torso vertices can be inside where they are not) is handed to the vertices it
        follows, in proportion to its weights on them and scaled by 1 / sum(w^2) so that
        it gets all of it back (0 where its own push is 0: the result stays a continuous
        function of D)."""
        if self._weld is None:
            return D
        W = self._weld @ D
        n = np.sqrt(np.einsum("ij,ij->i", D, D))
        rows = np.flatnonzero((n > 0.0) & self._attached)
        if len(rows) == 0:
            return W
        u = D[rows] / n[rows, None]
        short = np.maximum(n[rows] - np.einsum("ij,ij->i", W[rows], u), 0.0)
        if not short.any():
            return W
        R = np.zeros_like(D)
        # Scaled by 1 / sum(w^2) of the vertex's weights: through them it gets all of it.
        R[rows] = (short / self._attach_w2[rows])[:, None] * u
        return self._weld @ (D + self._weld.T @ R)

    def _smooth_amount(self, amount):
        """The smooth envelope over each panel's grid of a push-out amount per vertex: the
        3 x 3 maximum, then the 5 x 5 mean, never below the amount itself (both filters
        are Lipschitz in their input: no switch)."""
        out = amount.copy()
        for i, m in enumerate(self.meshes):
            s = slice(self.vertex_offsets[i], self.vertex_offsets[i + 1])
            G = amount[s].reshape(m.grid_shape)
            rows, cols = np.flatnonzero(G.any(axis=1)), np.flatnonzero(G.any(axis=0))
            if len(rows) == 0:
                continue
            r0, r1 = max(rows[0] - 4, 0), min(rows[-1] + 5, G.shape[0])
            c0, c1 = max(cols[0] - 4, 0), min(cols[-1] + 5, G.shape[1])
            g = G[r0:r1, c0:c1]
            env = ndimage.uniform_filter(ndimage.maximum_filter(g, size=3), 5, mode="nearest")
            H = G.copy()
            H[r0:r1, c0:c1] = np.maximum(env, g)
            out[s] = H.ravel()
        return out

    def _vertex_frames(self, M):
        """Each refined vertex's blended skinning transform: linear part, translation and
        the linear part's inverse (step 4)."""
        A = _blend(self._v_W, M)
        Linv = _inv3_rows(np.ascontiguousarray(A.reshape(-1, 12).T))
        return A[:, :3], A[:, 3], Linv.T.reshape(-1, 3, 3)

    def _exact_pass(self, V, k):
        """Optional global check (``exact_pass``): every vertex inside the posed body mesh
        by libigl's fast winding number goes to its closest body point (AABB tree) plus
        the clearance; up to three rounds, on the vertices just moved. Right for any
        closed meshes, unions of overlapping ones included, at about 60 ms per pose for
        the shirt (two trees built per pose)."""
        import igl

        B = np.ascontiguousarray(self.body.posed_points[k], dtype=np.float64)
        F = np.ascontiguousarray(self.body.faces, dtype=np.int64)
        tree = None
        idx = np.arange(len(V))
        for _ in range(3):
            P = np.ascontiguousarray(V[idx])
            inside = np.flatnonzero(igl.fast_winding_number(B, F, P) >= 0.5)
            if len(inside) == 0:
                break
            if tree is None:
                tree = igl.AABB()
                tree.init(B, F)
            _, _, C = tree.squared_distance(B, F, np.ascontiguousarray(P[inside]))
            i = idx[inside]
            out = C - V[i]
            out /= np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-12)
            V[i] = C + self.clearance * out
            idx = i
        return V

    def _screen_query(self, tree, V):
        """The nearest posed body vertex of every vertex of V within step 5's reach, once
        the ``tree`` job has built the k-d tree (worker thread)."""
        tree.result()
        return self._surface.nearest(V, 1, self._posed_reach)

    def _posed_pass(self, V, k, dist, j):
        """Step 5 (see the module docstring) on pose k's posed body (its geometry and k-d
        tree set), with the (n,1) distances to and indices of the nearest posed body
        vertex of every vertex of V (:meth:`_screen_query`). Returns the moved V and
        whether the posed body was seen intersecting itself near the garment."""
        S = self._posed_surface(k)
        B, Nv = S.points, S.vertex_normals
        j1 = np.minimum(j[:, 0], len(B) - 1)
        s = np.einsum("ij,ij->i", V - np.take(B, j1, axis=0), np.take(Nv, j1, axis=0))
        idx = np.flatnonzero(np.isfinite(dist[:, 0]) & (s < self._posed_screen))
        # The two nearest vertices of the screened ones.
        nearest = S.nearest(V[idx], 2, self._posed_reach)[1]
        overlaps = False
        c, w = self.clearance, self._ramp_width
        for _ in range(_POSED_ROUNDS):
            if len(idx) == 0:
                break
            d, _, N = S.signed_distance(V[idx], k=2, nearest=nearest)
            # Seen intersecting itself where the vertices are now (after the pushes).
            overlaps = S.conflicts > 0
            ok = np.isfinite(d)
            push = np.zeros(len(idx))
            push[ok] = _capped(_ramp(d[ok], c, w))
            act = push > 0.0
            if not act.any():
                break
            # The smooth ramp along the pseudonormal: no snap to the closest point.
            D = np.zeros_like(V)
            D[idx[act]] = push[act, None] * N[act]
            D = self._welded(D)
            V += D
            # Asked again: what moved by more than half a millimetre. A vertex moved less
            # was in the ramp's tail and is now where a second push would be below 0.4 mm.
            idx = np.flatnonzero(np.einsum("ij,ij->i", D, D) > 0.05**2)
            nearest = None
        return V, overlaps

    def _posed_surface(self, k):
        """The posed body of pose k (points, normals), kept for the last pose; its k-d tree
        comes from :meth:`_posed_tree`."""
        if self._surface_pose != k:
            self._surface.set_geometry(self.body.posed_points[k])
            self._surface_pose = k
        return self._surface

    def _posed_tree(self, k):
        """The k-d tree of pose k's body vertices, kept for the last pose (worker thread)."""
        if self._tree_pose != k:
            self._surface.set_tree(self.body.posed_points[k])
            self._tree_pose = k

    def st(self, packing: Packing) -> NDArray[np.float64]:
        """(NV,2) packed texture coordinates per vertex: the patterns' st map (same affine
        map as ``packing.st(i, patterns[i])``) applied to :attr:`pattern_uv`."""
        out = np.empty_like(self.pattern_uv)
        for i in range(len(self.patterns)):
            s = slice(self.vertex_offsets[i], self.vertex_offsets[i + 1])
            out[s] = packing.scale * self.pattern_uv[s] + packing.offsets[i]
        return out
