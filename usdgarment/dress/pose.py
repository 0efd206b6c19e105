"""The final 3D garment: buckling meshes on the control mesh, posed by the skeleton (Sec. 6.2).

:class:`Dressing` is the precompute object (libigl's precompute / solve pair): built once
per garment, it fits the control mesh to the patterns (Sec. 6.1,
:func:`fit_control_mesh`), lifts it onto the developable panels (:func:`lift_control_grid`)
and makes one :class:`usdgarment.folds.BucklingMesh` per panel whose rest lengths are
measured there. :meth:`Dressing.pose` then gives the garment with folds for one skeleton
pose (Sec. 6.2), composing the modules of the steps: :mod:`usdgarment.dress.skin_weights`
(step 2), :mod:`usdgarment.dress.strain` (step 2b), :mod:`usdgarment.dress.seams` (the
welds and attachments that keep the garment closed) and
:mod:`usdgarment.dress.collisions` (steps 4-6):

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
   the skinned ones), the last three each followed by the push out of the body (rest
   space through each point's own transform, the smooth ramp below along the field
   gradient; :mod:`usdgarment.dress.strain`). Where skinning would stretch the cloth, it
   slides; compression stays and becomes folds.
3. *Folds.* Every panel's buckling mesh is evaluated on its posed control points, with
   the rest control normals carried by the skinning as reference normals (where the
   control mesh crumples its own normal flips); the refined vertices of two panels along
   a seam (and the two legs of a tube's own seam) are averaged, and a border vertex
   attached to an earlier panel's border follows it, so the garment stays closed; what
   the seams move a border by fades into the panel over one patch
   (:func:`usdgarment.dress.seams.seam_falloff`), so a pulled armhole row does not
   stretch one row of triangles.
4. *Collisions of the refined vertices.* The distance field is that of the rest body.
   Rather than building a field per pose (seconds each for the mannequin), each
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
   two nearest body vertices, angle-weighted pseudonormal sign: :class:`PosedSurface`)
   and moves out along the pseudonormal by the same smooth ramp, capped (up to four
   rounds, each on what the last moved); no vertex snaps to a closest point. *Release*:
   the pseudonormal turns over where a vertex crosses the middle of a thin part (a
   swinging forearm sinking through the shirt's side): the push jumps there by the
   part's thickness. With ``release`` > 0 each body vertex has its rest medial depth
   (:func:`usdgarment.dress.collisions.medial_depth`: about the radius of a limb); a
   vertex's total push is at most ``SLOPE`` times (``release`` times the medial depth
   at its closest point less its depth), smoothly, so the push falls to 0 before the
   middle and the response stays continuous: a vertex that deep stays inside that part
   until it has passed. A vertex caught in a crease narrower than twice the clearance (a
   skirt's hem between thigh and calf in a deep squat) cannot be the clearance away
   from both sides and may stay up to the clearance inside one of them.
5a. *Shadow* (``shadow``, off by default), before step 5: a vertex whose nearest body
   vertex belongs to a part it is not skinned to (:func:`collisions.ownness` of the skin
   weights) casts a ray towards its own part (its rest direction from that part's
   surface, carried as a normal by its blended transform); if a foreign part lies on
   the ray before its own body, the vertex goes to that part's far side plus the
   clearance (libigl's AABB ray casts on the posed body).
6. *Exact pass* (``exact_pass``): the local sign of step 5 is exact on a closed manifold
   body that does not intersect itself. A posed body does intersect itself (the calf
   inside the thigh in a squat, the forearm in the upper arm at a bent elbow), and there
   the nearest sheet can be one inside another part; step 5 sees it when the two
   one-rings disagree where the vertices end up. Then (``"auto"``), or always
   (``"always"``), every vertex is signed by libigl's fast winding number and whatever
   is inside goes to its closest surface point (AABB tree) plus the clearance, except
   the vertices step 5 released (there the closest point is on the far side of the
   thin part half the time: a jump).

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
then step 5's nearest-vertex query (pykdtree, without the GIL) beside step 4. A pose where
the body intersects itself near the garment adds step 6's winding numbers.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray
from scipy.sparse.linalg import splu

from usdgarment._threads import submit
from usdgarment.body.body import Body
from usdgarment.body.distance_field import DistanceField
from usdgarment.dress import collisions, seams, skin_weights, strain
from usdgarment.dress._posed_surface import PosedSurface
from usdgarment.dress.body_parts import BodyPart, body_parts
from usdgarment.dress.control_mesh import ControlGrid, fit_control_mesh
from usdgarment.dress.to_3d import lift_control_grid
from usdgarment.folds.buckling_mesh import BucklingMesh
from usdgarment.folds.fabrics import fabric as _fabric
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
    "release",
)

log = logging.getLogger(__name__)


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
        6 x 6 quads; 4 looks the same on the examples and costs more).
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
        ``"always"``; ``"never"``. It builds libigl's winding-number octree and AABB tree
        of the posed body per pose.
    stretch_limit : step 2b, the longest a control-grid edge may be, in times its
        pattern length (>= 1; 1.03 by default).
    limit_iterations : step 2b's local / global steps (0: no strain limiting).
    seam_blend : step 2's rounds of averaging the control points' skin weights over the
        control graph (0: off).
    release : step 5's release, in (0, 1] (0: off). A fold vertex deeper inside a body
        part than ``release`` times that part's medial depth (about its radius) at the
        closest point is not pushed out, and shallower ones at most by a smooth, steep
        fall-off of the margin: the push is continuous in the pose where a thin part (a
        swinging forearm) passes through the cloth, at the price of cloth left inside
        it meanwhile (:func:`usdgarment.dress.collisions.posed_pass`). Off, the push
        turns over (by the part's thickness) as the part's middle passes the vertex.
    shadow : step 5a before step 5 (off by default): every fold vertex near a body part
        it is not skinned to (a forearm over torso cloth) casts a ray towards its own
        part; one that meets a foreign part before its own body goes to that part's far
        side plus the clearance (:func:`usdgarment.dress.collisions.shadow_push`): cloth
        stays outside and between the foreign part and its own body. It turns the
        jump as a swinging forearm's middle passes into one as its silhouette reaches
        the vertex's ray (no push that keeps cloth outside is continuous there), and
        costs an AABB tree and a ray per candidate vertex per pose.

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

    Examples
    --------
    The capsule test body in its rest pose and moved 5 cm along x (pose 1), and a tube of
    radius 13 cm around its torso (two panels, exact patterns; the torso's cross-section
    is 15 x 10 cm, so the tube is pushed out where it is inside):

    >>> from usdgarment.body import capsule_body
    >>> from usdgarment.dress import penetration
    >>> from usdgarment.dress._tube import tube_garment
    >>> c = capsule_body()
    >>> M = np.tile(np.eye(4), (2, len(c.joint_names), 1, 1))
    >>> M[1, :, 3, 0] = 5.0  # pose 1: every joint 5 cm along x (row vectors)
    >>> body = Body.from_arrays(
    ...     c.points, c.faces, joint_names=c.joint_names, joint_parents=c.joint_parents,
    ...     joint_indices=c.joint_indices, joint_weights=c.joint_weights,
    ...     bind_transforms=c.bind_transforms, skinning_transforms=M,
    ... )
    >>> field = DistanceField.from_mesh(body.points, body.faces, voxel=2.0)
    >>> garment, patterns = tube_garment(13.0, 106.0, 126.0)
    >>> d = Dressing(garment, patterns, body, field, "cotton", posed_pass=False)
    >>> d.n_poses, len(d.meshes), d.faces.shape[1], d.pattern_uv.shape == (d.n_vertices, 2)
    (2, 2, 3, True)
    >>> V0, V1 = d.pose(0), d.pose(1)
    >>> V0.shape == (d.n_vertices, 3), bool(np.allclose(V1 - V0, [5.0, 0, 0]))
    (True, True)
    >>> penetration(V0, body.posed_points[0], body.faces)[0]  # vertices > 3 mm inside
    0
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
        release: float = 0.0,
        shadow: bool = False,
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
            release=release,
        )
        lam = _fabric(fabric).lam if isinstance(fabric, str) else float(fabric)
        self.body = body
        self.field = field
        self.clearance = float(clearance)
        self._posed_reach = 4.0
        self._ramp_width = 0.1  # cm, the fall-off of the smooth push-outs (collisions.ramp)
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
        names = [pt.name for pt in self.patterns]
        pairs = seams.seam_pairs(rest, weld_tol, names)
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
        self._weld = seams.weld_matrix(pairs, self._grid_shapes, self.vertex_offsets)
        # What the seams move a border by fades into its panel over one patch (step 3).
        self._falloff = seams.seam_falloff(self._grid_shapes, self.vertex_offsets, 2.0 * subdiv)
        # Control points at rest after the external forces and the rest push-out.
        shapes = [R.shape[:2] for R in rest]
        self.control_offsets = np.concatenate([[0], np.cumsum([a * b for a, b in shapes])])
        C = np.concatenate([R.reshape(-1, 3) for R in rest])
        self._c_rest = C
        C_mod = C + self._forces(C, gravity, loose_gap, sleeve_push)
        self._c_posed_rest = field.push_out(C_mod, self.clearance)
        self._c_idx, self._c_w = self._transfer(C, self.control_offsets)
        J = len(body.joint_names)
        if bend_spread > 0:
            self._c_idx, self._c_w = skin_weights.spread_along_limbs(
                self._c_idx,
                self._c_w,
                J,
                self.rest_controls,
                [g.part for g in self.grids],
                self.control_offsets,
                bend_spread,
            )
        self.stretch_limit = float(stretch_limit)
        self.limit_iterations = int(limit_iterations)
        k = strain.strain_constraints(
            self._c_posed_rest,
            self.grids,
            self.patterns,
            self.control_offsets,
            pairs,
            weld_tol,
            self.stretch_limit,
        )
        self._k_a, self._k_b, self._k_limit, self._k_inc, self._k_matrix = k
        self._k_lu = None  # the global step's factorisation, made on first use
        if seam_blend > 0:
            self._c_idx, self._c_w = skin_weights.blend_across_seams(
                self._c_idx, self._c_w, J, self._k_a, self._k_b, int(seam_blend)
            )
        S = self._attach_matrix(self._evaluate(self._c_rest), 2.0 * weld_tol)
        # _attached: the border vertices that follow another panel's border (not welds).
        self._weld, self._attached, self._attach_w2 = seams.seam_operator(
            self._weld, S, self.n_vertices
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
        # Step 5a's inward directions at rest: towards each vertex's own part.
        self._v_own_normal = self._own_normals(V0) if posed_pass and shadow else None
        self._v_idx, self._v_w = self._transfer(V0, self.vertex_offsets)
        self._c_W = skin_weights.weight_matrix(self._c_idx, self._c_w, J)
        W = skin_weights.weight_matrix(self._v_idx, self._v_w, J)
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
        self._surface = PosedSurface(body.faces, len(body.points)) if posed_pass else None
        self.release = float(release)
        self.shadow = bool(shadow)
        # Step 5's own-ness: the body's skin weights per vertex (dense (m, J)).
        self._body_W = None
        if posed_pass and self.shadow:
            Wb = skin_weights.weight_matrix(body.joint_indices, body.joint_weights, J)
            self._body_W = np.ascontiguousarray(Wb.toarray())
        self._medial = None
        if posed_pass and self.release > 0:  # step 5's release: the rest medial depth
            rest = PosedSurface(body.faces, len(body.points))
            rest.set_geometry(body.points)
            self._medial = collisions.medial_depth(field, rest.points, rest.vertex_normals)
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
        if not 0.0 <= options.get("release", 0.0) <= 1.0:
            raise ValueError(f"release must be in [0, 1], got {options['release']!r}")
        if not 0.0 <= options.get("gravity", 0.0) <= 1.0:
            raise ValueError(f"gravity must be in [0, 1], got {options['gravity']!r}")

    # ------------------------------------------------------------------ set-up helpers
    # ------------------------------------------------------------------ set-up helpers
    @property
    def _grid_shapes(self) -> list[tuple[int, int]]:
        """Per panel, its fold mesh's (NR, NC) vertex grid."""
        return [m.grid_shape for m in self.meshes]

    def _transfer(self, P, offsets):
        """Skin weights of points P (pattern i owns rows offsets[i]:offsets[i+1]) from the
        body triangles of each pattern's part (``BodyPart.skin_faces``)."""
        return skin_weights.transfer_to_parts(self.body, self.parts, self.patterns, P, offsets)

    def __getstate__(self) -> dict:
        # A SuperLU factorisation does not pickle: it is made again on first use.
        return {**self.__dict__, "_k_lu": None}

    def _own_normals(self, P):
        """(n, 3) unit outward directions of the rest points P (the fold vertices, in
        :attr:`vertex_offsets` order) from their own part's body surface (the gradient of
        the distance to that part's ``BodyPart.skin_faces``; its closest triangle's normal
        within 1 mm of it)."""
        import igl

        out = np.zeros_like(P)
        part_of = {p: part for part in self.parts for p in part.panels}
        B = np.ascontiguousarray(self.body.points, dtype=np.float64)
        for i, pt in enumerate(self.patterns):
            part = part_of.get(pt.panel)
            skin = None if part is None else part.skin_faces
            F = self.body.faces if skin is None else self.body.faces[skin]
            F = np.ascontiguousarray(F, dtype=np.int64)
            s = slice(self.vertex_offsets[i], self.vertex_offsets[i + 1])
            Q = np.ascontiguousarray(P[s])
            _, tri, C = igl.point_mesh_squared_distance(Q, B, F)
            g = Q - C
            n = np.linalg.norm(g, axis=1, keepdims=True)
            A = B[F[tri, 0]]
            fn = np.cross(B[F[tri, 1]] - A, B[F[tri, 2]] - A)
            fn /= np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-300)
            out[s] = np.where(n > 0.1, g / np.maximum(n, 1e-300), fn)
        return out

    def _forces(self, C, gravity, loose_gap, sleeve_push):
        """Step 1's displacements of the rest control points C (Nc, 3): gravity across
        each part's axis for loose points, the sleeve push along the arm axis."""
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
        if self._weld is None:
            return V
        # The seams' pull, spread over one patch into each panel (seams.seam_falloff), so
        # that an armhole row pulled onto the torso's border does not stretch one row.
        V = V + self._falloff @ (self._weld @ V - V)
        return self._weld @ V

    def _border_polylines(self, i):
        """Vertex index sequences of the four border lines of mesh i's refined grid."""
        return seams.border_polylines(self.meshes[i].grid_shape, self.vertex_offsets[i])

    def _attach_matrix(self, V0, tol):
        """The attachment seams of the fold vertices V0 at rest
        (:func:`usdgarment.dress.seams.attach_matrix`)."""
        return seams.attach_matrix(
            V0,
            tol,
            [g.part for g in self.grids],
            self.patterns,
            self._grid_shapes,
            self.vertex_offsets,
            self.pattern_uv,
        )

    @property
    def n_poses(self) -> int:
        return int(self.body.skinning_transforms.shape[0])

    def control_points(self, k: int) -> NDArray[np.float64]:
        """(Nc,3) posed control points of all panels for pose index k (steps 1-2b)."""
        return self._controls(k)[0]

    def uncollided(self, k: int) -> NDArray[np.float64]:
        """(NV,3) the fold mesh for pose index k before any collision (steps 1-3): what
        steps 4-6 of :meth:`pose` push out of the body (cm).

        Example: ``dressing.pose(k) - dressing.uncollided(k)`` is the collisions' push.
        """
        M = self._transforms(k)
        V = self._evaluate(*self._controls(k))
        L = skin_weights.blend(self._v_W, M)[:, :3]
        return V + np.einsum("nj,nji->ni", self._detail, L)

    def _controls(self, k):
        """Steps 1-2b for pose k: the control points and their reference normals (the
        rest control mesh's normals carried by each point's blended transform)."""
        M = self._transforms(k)
        A = skin_weights.blend(self._c_W, M)
        P = self._c_posed_rest
        L = A[:, :3]
        C = np.einsum("nj,nji->ni", P, L) + A[:, 3]
        N = np.einsum("nj,nji->ni", self._c_normals, L)
        N /= np.maximum(np.sqrt(np.einsum("ij,ij->i", N, N)), 1e-12)[:, None]
        if self.limit_iterations == 0:
            return C, N
        Linv = skin_weights.inv3_rows(np.ascontiguousarray(A.reshape(-1, 12).T))
        Linv = Linv.T.reshape(-1, 3, 3)
        return self._limit_strain(C, L, A[:, 3], Linv), N

    def _limit_strain(self, C, L, t, Linv):
        """Step 2b (:func:`usdgarment.dress.strain.limit_strain`), the push out of the body
        along the field gradient at each control point's rest place."""
        if self._k_lu is None:
            self._k_lu = splu(self._k_matrix)
        k = strain.StrainConstraints(
            self._k_a, self._k_b, self._k_limit, self._k_inc, self._k_matrix
        )
        return strain.limit_strain(
            C, L, t, Linv, k, self._k_lu.solve, self.limit_iterations, self._control_push
        )

    def _control_push(self, q):
        """Step 2b's rest-space push of the control points q (Nc, 3)."""
        return collisions.field_push(self.field, q, self._c_grad, self.clearance, self._ramp_width)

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
            V, overlaps, released = self._posed_pass(V, k, dist, j, Linv)
        else:
            released = None
        if self.exact_pass == "always" or (self.exact_pass == "auto" and overlaps):
            V = self._exact_pass(V, k, released)
        return V

    def _rest_push(self, V, L, t, Linv):
        """Step 4 (:func:`usdgarment.dress.collisions.rest_push`): the new V and the
        vertices it moved far enough for step 5 to ask the k-d tree again."""
        return collisions.rest_push(
            V,
            L,
            t,
            Linv,
            self.field,
            self._v_grad,
            self.clearance,
            self._ramp_width,
            smooth=self._smooth_amount if self.smooth_push else None,
            weld=self._welded,
        )

    def _welded(self, D):
        """Displacements D (NV, 3) as the seams carry them
        (:func:`usdgarment.dress.seams.welded`)."""
        return seams.welded(D, self._weld, self._attached, self._attach_w2)

    def _smooth_amount(self, amount):
        """A push-out amount per vertex, smoothed over each panel's grid
        (:func:`usdgarment.dress.collisions.smooth_amount`)."""
        return collisions.smooth_amount(amount, self._grid_shapes, self.vertex_offsets)

    def _vertex_frames(self, M):
        """Each refined vertex's blended skinning transform: linear part, translation and
        the linear part's inverse (step 4)."""
        A = skin_weights.blend(self._v_W, M)
        Linv = skin_weights.inv3_rows(np.ascontiguousarray(A.reshape(-1, 12).T))
        return A[:, :3], A[:, 3], Linv.T.reshape(-1, 3, 3)

    def _exact_pass(self, V, k, skip=None):
        """Step 6 on pose k's posed body (:func:`usdgarment.dress.collisions.exact_pass`),
        ``skip`` the vertices step 5 released."""
        B = self.body.posed_points[k]
        return collisions.exact_pass(V, B, self.body.faces, self.clearance, skip)

    def _screen_query(self, tree, V):
        """The nearest posed body vertex of every vertex of V within step 5's reach, once
        the ``tree`` job has built the k-d tree (worker thread)."""
        tree.result()
        return self._surface.nearest(V, 1, self._posed_reach)

    def _posed_pass(self, V, k, dist, j, Linv=None):
        """Step 5 on pose k's posed body (its geometry and k-d tree set), with the (n,1)
        distances to and indices of the nearest posed body vertex of every vertex of V
        (:meth:`_screen_query`; :func:`usdgarment.dress.collisions.posed_pass`), after
        step 5a with ``shadow`` on; Linv: the inverses of the vertices' blended linear
        parts (step 5a's rays: the rest direction from the own part is a normal, mapped
        by Linv^T)."""
        if self._body_W is not None and Linv is not None:
            u = -np.einsum("nj,nij->ni", self._v_own_normal, Linv)
            u /= np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-12)
            # Candidates: near the body, nearest body vertex not wholly their own part.
            near = np.flatnonzero(np.isfinite(dist[:, 0]))
            jb = np.minimum(j[near, 0], len(self._body_W) - 1)
            wv = self._v_W[near].toarray()
            o = collisions.ownness(wv, self._body_W[jb])
            cand = near[o < 0.99]
            V0 = V.copy()
            V = collisions.shadow_push(
                V,
                self.body.posed_points[k],
                self.body.faces,
                cand,
                u,
                self._v_W,
                self._body_W,
                self.clearance,
                weld=self._welded,
            )
            mv = np.flatnonzero(np.einsum("ij,ij->i", V - V0, V - V0) > 0.0)
            if len(mv):
                dist, j = dist.copy(), j.copy()
                dist[mv], j[mv] = self._surface.nearest(V[mv], 1, self._posed_reach)
        return collisions.posed_pass(
            V,
            self._posed_surface(k),
            dist,
            j,
            screen=self._posed_screen,
            reach=self._posed_reach,
            clearance=self.clearance,
            width=self._ramp_width,
            weld=self._welded,
            medial=self._medial,
            release=self.release,
        )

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
