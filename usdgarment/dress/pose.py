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
3. *Folds.* Every panel's buckling mesh is evaluated on its posed control points; the
   refined vertices of two panels along a seam (and the two legs of a tube's own seam)
   are averaged so the garment stays closed.
4. *Collisions of the refined vertices.* The distance field is that of the rest body.
   Rather than building a field per pose (3 s each for the mannequin at 1 cm), each refined
   vertex has its own skin weights (from the nearest rest body point, bound at set-up);
   per pose it is pulled back to rest space by the inverse of its own blended skinning
   transform, pushed out to ``clearance`` there (one step along the field gradient taken
   at its rest place, precomputed; the displacements smoothed over the panel grid,
   ``smooth_push``; then ``DistanceField.push_out`` for whatever is still short of the
   clearance), and mapped forward again. Its nearest body
   points move with nearly the same blended transform, so distances to the body are kept
   to first order; where the skinning bends strongly (elbow, knee creases) this is an
   approximation, which :func:`penetration` measures independently on the posed body.
5. *Posed pass* (``posed_pass``), against the posed body mesh itself (UsdSkel's points),
   for what the inverse skinning of step 4 misses in creases: a k-d tree of the posed
   body vertices (built per pose, 0.7 ms) screens the refined vertices (those less than
   3 mm above the tangent plane of their nearest body vertex; the largest value for a
   vertex really inside was 1.1 mm over the examples); each of those gets its exact
   local signed distance (closest point on the one-rings of its two nearest body
   vertices, angle-weighted pseudonormal sign: :class:`_PosedSurface`), and those more
   than 1 mm inside go out along the pseudonormal to the clearance (the displacements
   smoothed as in step 4); then what was inside and what the smoothing moved near the
   body is asked again, and whatever is still inside goes straight to its closest point
   plus the clearance (outside there, unless the body intersects itself: step 6). A
   vertex caught in a crease narrower than twice the clearance (a skirt's hem between
   thigh and calf in a deep squat) cannot be the clearance away from both sides and may
   stay up to the clearance inside one of them.
6. *Exact pass* (``exact_pass``): the local sign of step 5 is exact on a closed manifold
   body that does not intersect itself. A posed body does intersect itself (the calf
   inside the thigh in a squat, the forearm in the upper arm at a bent elbow), and there
   the nearest sheet can be one inside another part; step 5 sees it when the two
   one-rings disagree. Then (``"auto"``), or always (``"always"``), every vertex is
   signed by libigl's fast winding number and whatever is inside goes to its closest
   surface point (AABB tree) plus the clearance.

Set-up cost: skin-weight transfer for control points and refined vertices (exact closest
triangles, each part's garment from its own body triangles: ``BodyPart.skin_faces``).
Per-pose cost (``benchmarks/bench_dress.py``; the shirt, 11,742 fold vertices, 2 cores):
15-17 ms median. On the caller's thread: the buckling-mesh evaluation (3.8 ms alone,
panels of one grid shape stacked), step 4 (one trilinear field lookup per refined
vertex, the push-out of the few near the body), step 5's local distances for the
vertices near the body. On a worker thread: the refined vertices' blended transforms and
the posed body's k-d tree and normals beside the evaluation, then step 5's
nearest-vertex query (pykdtree, without the GIL) beside step 4. A pose where the body
intersects itself near the garment adds step 6's winding numbers (about 70 ms).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray
from scipy import ndimage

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
from usdgarment.patterns.pack import Packing
from usdgarment.patterns.pattern import Pattern
from usdgarment.sketch._geometry import _point_segment_distance
from usdgarment.sketch.garment_mesh import GarmentMesh

__all__ = ["Dressing"]

# The numeric options that Dressing.check_options checks for being finite numbers.
_NUMBER_OPTIONS = ("clearance", "loose_gap", "sleeve_push", "bend_spread", "weld_tol", "gravity")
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
        )
        lam = _fabric(fabric).lam if isinstance(fabric, str) else float(fabric)
        self.body = body
        self.field = field
        self.clearance = float(clearance)
        self._posed_reach = 4.0
        self._posed_screen = 0.3
        self._posed_tol = 0.1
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
            BucklingMesh(R, g.uv, subdiv=subdiv) for R, g in zip(rest, self.grids, strict=True)
        ]
        self._stacks = BucklingMesh.stacks(self.meshes)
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
        V0 = self._evaluate(self._c_rest)
        S = self._attach_matrix(V0, 2.0 * weld_tol)
        if S is not None:
            S = (S @ S @ S).tocsr()  # chains: a sleeve back on a sleeve front on the torso
            self._weld = S if self._weld is None else (S @ self._weld).tocsr()
        V0 = self._evaluate(self._c_posed_rest)
        self._v_grad = field.gradient(V0)
        self._v_idx, self._v_w = self._transfer(V0, self.vertex_offsets)
        J = len(body.joint_names)
        self._c_W = _weight_matrix(self._c_idx, self._c_w, J)
        self._v_W = _weight_matrix(self._v_idx, self._v_w, J)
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

    def _evaluate(self, C):
        """Step 3: every panel's buckling mesh on its posed control points (panels of one
        control-grid shape, such as the four sleeve panels, in one stacked pass)."""
        V = np.empty((self.n_vertices, 3))
        for members, stack in self._stacks:
            P = np.stack(
                [
                    C[self.control_offsets[i] : self.control_offsets[i + 1]].reshape(
                        *self.meshes[i].control_shape, 3
                    )
                    for i in members
                ]
            )
            out = stack.evaluate_many(P)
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
        """(Nc,3) posed control points of all panels for pose index k (steps 1-2)."""
        M = self._transforms(k)
        A = _blend(self._c_W, M)
        P = self._c_posed_rest
        return np.einsum("nj,nji->ni", P, A[:, :3]) + A[:, 3]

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
        V = self._evaluate(self.control_points(k))
        if self.posed_pass:
            # Step 5's screen query on the worker while step 4 runs here (the k-d tree
            # query does not hold the GIL); step 4 works on a copy of V and the vertices
            # it moves are asked again in step 5.
            jobs["screen"] = submit(self._screen_query, jobs["tree"], V)
        L, t, Linv = jobs["frames"].result()
        q = np.einsum("nj,nji->ni", V - t, Linv)
        d = self.field.sample(q)
        hit = np.flatnonzero(d < self.clearance)
        if len(hit):
            # One step along the field gradient at the vertex's rest place (precomputed),
            # smoothed, then the exact push-out for what is still short of the clearance.
            D = np.zeros_like(q)
            step = self.clearance - d[hit] + 0.01 * self.field.voxel
            D[hit] = step[:, None] * np.take(self._v_grad, hit, axis=0)
            if self.smooth_push:
                D = self._smooth_displacement(D)
            moved = np.flatnonzero(np.einsum("ij,ij->i", D, D) > 0)
            q_moved = np.take(q, moved, axis=0)
            q2 = self.field.push_out(q_moved + np.take(D, moved, axis=0), self.clearance)
            V = V.copy()
            V[moved] += np.einsum("nj,nji->ni", q2 - q_moved, np.take(L, moved, axis=0))
        else:
            moved = hit  # none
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

    def _smooth_displacement(self, D):
        """A smooth envelope of the push-out displacements over each panel's grid: the
        magnitude dilated (3 x 3) then averaged (5 x 5), along the averaged direction, so
        that a region pushed out moves as one smooth bump rather than vertex by vertex."""
        out = np.zeros_like(D)
        for i, m in enumerate(self.meshes):
            s = slice(self.vertex_offsets[i], self.vertex_offsets[i + 1])
            G = D[s].reshape(*m.grid_shape, 3)
            mag = np.sqrt(np.einsum("ijk,ijk->ij", G, G))
            rows, cols = np.flatnonzero(mag.any(axis=1)), np.flatnonzero(mag.any(axis=0))
            if len(rows) == 0:
                continue
            # Only the box round the displaced vertices, with the filters' reach (4) around:
            # beyond it everything is zero, at the grid's own border the modes apply as before.
            r0, r1 = max(rows[0] - 4, 0), min(rows[-1] + 5, G.shape[0])
            c0, c1 = max(cols[0] - 4, 0), min(cols[-1] + 5, G.shape[1])
            g, mg = G[r0:r1, c0:c1], mag[r0:r1, c0:c1]
            # grey dilation by a 3 x 3 square = the 3 x 3 maximum filter (separable: faster)
            env = ndimage.uniform_filter(ndimage.maximum_filter(mg, size=3), 5, mode="nearest")
            dirs = ndimage.uniform_filter(g, (5, 5, 1), mode="nearest")
            n = np.sqrt(np.einsum("ijk,ijk->ij", dirs, dirs))
            ok = n > 1e-12
            Gs = np.zeros_like(G)
            Gs[r0:r1, c0:c1][ok] = dirs[ok] * (env[ok] / n[ok])[:, None]
            out[s] = Gs.reshape(-1, 3)
        return out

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
        for it in range(2):
            if len(idx) == 0:
                break
            d, C, N = S.signed_distance(V[idx], k=2, nearest=nearest)
            overlaps |= S.conflicts > 0
            bad = d < (-self._posed_tol if it == 0 else 0.0)
            if not bad.any():
                break
            rows = idx[bad]
            target = C[bad] + self.clearance * N[bad]
            if it == 0 and self.smooth_push:
                D = np.zeros_like(V)
                D[rows] = target - V[rows]
                D = self._smooth_displacement(D)
                V += D
                # Again: what was inside, and what the smoothing moved near the body.
                m = np.flatnonzero(np.any(D != 0.0, axis=1))
                sm = np.einsum("ij,ij->i", V[m] - B[j1[m]], Nv[j1[m]])
                idx = np.union1d(rows, m[sm < self._posed_screen])
            else:
                # At the closest point plus the clearance along its pseudonormal a vertex is
                # outside, unless the body intersects itself there: step 6 then follows.
                V[rows] = target
                break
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
