"""Group the garment panels into roughly cylindrical body parts with their axes (Sec. 6.1).

Sec. 6.1: "the seam lines between panels were chosen so as to divide the body into a set of
roughly cylindrical parts (typically the arms, the legs and the torso)", and the pattern is
rotated "so that the vertical axis corresponds to the major axis of the associated body
part". The paper leaves the grouping to the sketch; here it is read from the skeleton:

1. The skeleton's spine, arms and legs are found from its hierarchy and rest geometry,
   never from joint names (:func:`usdgarment.body.skeleton_structure`; an explicit joint
   map overrides it). Every panel vertex takes the skin weights of the nearest body
   surface point (:func:`usdgarment.body.transfer_weights`) and is labelled with the
   category of its heaviest joint: ``arm_l`` / ``arm_r`` (the upper arm and everything
   below it), ``leg_l`` / ``leg_r`` (the leg from the hip down) or ``torso`` (the spine,
   the clavicles, everything else); ``_l`` is +X, the body's left, ``_r`` is -X.
2. A panel that straddles the body's mid-plane (at least 10 % of its width on each side of
   the pelvis' x) belongs to the torso, whatever its weights (a skirt's lower half is
   skinned to the thighs but wraps both legs). Any other panel takes the limb label
   covering most of its area, else the torso.
3. The axis of a part, in the rest pose, points from its distal (hem / cuff) end to its
   proximal end, so that the pattern rows run bottom to top: for a limb the weighted sum
   over its joints of ``joint - child`` (the bone towards the body), weights being the
   panels' skin weights of each joint; for the torso the direction from the lowest to the
   highest torso joint that the panels use (pelvis to neck for a shirt), oriented to +Y.
4. The body triangles a part's garment takes its skin weights from (``skin_faces``): the
   nearest body point of a shirt's hip is often on the hand or the forearm hanging beside
   it, and a garment skinned to it would follow the hand (a flap lifted 50 cm in
   arms_raised). So a triangle is left out for a part when one of its vertices is
   dominated by joints the part must not follow: for the torso the arms, except the top
   30 % of the upper arm (the shoulder cap, so the armholes rise with a raised arm), for
   an arm the legs and the other arm, for a leg the arms and the other leg.
5. A panel the sketch names a sleeve (``sleeve_left...``) or a leg (``leg_right...``)
   needs that limb: a skeleton without it is bad input (naming the Skeleton prim and the
   missing limbs).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from usdgarment.body.body import Body
from usdgarment.body.skeleton import Skeleton, skeleton_structure
from usdgarment.body.skinning import transfer_weights
from usdgarment.errors import InputError
from usdgarment.sketch.garment_mesh import GarmentMesh

__all__ = ["BodyPart", "body_parts"]

log = logging.getLogger(__name__)

_SHOULDER = 0.3  # fraction of the upper arm, from the shoulder, that the torso follows


@dataclass(frozen=True, eq=False)
class BodyPart:
    """A roughly cylindrical part of the body and the panels around it (Sec. 6.1).

    Attributes
    ----------
    name : "torso", "arm_l", "arm_r", "leg_l" or "leg_r" (``_l`` is +X, the body's left).
    panels : panel ids (``GarmentMesh.panel_names`` order) around this part.
    axis : (3,) float64 unit major axis in the rest pose, pointing from the distal end
        (hem, cuff) to the proximal end; the grain line of its patterns.
    joints : joint indices whose bones define the axis.
    skin_faces : indices of the body triangles the part's garment takes skin weights from
        (rule 4 of the module docstring); None for all of them.

    Examples
    --------
    >>> part = BodyPart("torso", (0, 1), np.array([0.0, 1.0, 0.0]), (1, 4))
    >>> part.name, part.panels, part.axis.tolist(), part.skin_faces is None
    ('torso', (0, 1), [0.0, 1.0, 0.0], True)
    """

    name: str
    panels: tuple[int, ...]
    axis: NDArray[np.float64]
    joints: tuple[int, ...]
    skin_faces: NDArray[np.int64] | None = None


def _dominant_joints(body: Body) -> NDArray[np.int64]:
    """(n,) the joint of largest weight at each body vertex."""
    dense = np.zeros((len(body.points), len(body.joint_names)))
    rows = np.repeat(np.arange(len(body.points)), body.joint_indices.shape[1])
    np.add.at(dense, (rows, body.joint_indices.ravel()), body.joint_weights.ravel())
    return np.argmax(dense, axis=1)


def _skin_faces(
    name: str,
    body: Body,
    skeleton: Skeleton,
    dominant: NDArray[np.int64],
) -> NDArray[np.int64]:
    """Rule 4: the body triangles part ``name`` may take skin weights from (``dominant``:
    each body vertex's joint of largest weight)."""
    cats = skeleton.category
    if name == "torso":
        banned = np.array([c.startswith("arm") for c in cats])[dominant]
        pos = body.bind_transforms[:, 3, :3]
        for arm, j in skeleton.shoulder.items():
            bone = pos[skeleton.elbow[arm]] - pos[j]
            t = (body.points - pos[j]) @ bone / max(float(bone @ bone), 1e-12)
            banned[(dominant == j) & (t < _SHOULDER)] = False
    else:
        banned = np.array([c != "torso" and c != name for c in cats])[dominant]
    keep = ~banned[body.faces].any(axis=1)
    return np.flatnonzero(keep).astype(np.int64)


_NEEDS = {"sleeve": "arm", "leg": "leg"}
_SIDES = {"left": "l", "right": "r"}
_LIMB_WORDS = {
    "arm_l": "left arm",
    "arm_r": "right arm",
    "leg_l": "left leg",
    "leg_r": "right leg",
}


def _needed_limbs(panel_names: tuple[str, ...]) -> dict[str, str]:
    """Limb -> the first panel that needs it (rule 5)."""
    out: dict[str, str] = {}
    for name in panel_names:
        words = name.split("_")
        if len(words) >= 2 and words[0] in _NEEDS and words[1] in _SIDES:
            out.setdefault(f"{_NEEDS[words[0]]}_{_SIDES[words[1]]}", name)
    return out


def body_parts(
    garment: GarmentMesh,
    body: Body,
    *,
    joint_map: dict[str, str] | None = None,
    skeleton: Skeleton | None = None,
) -> tuple[BodyPart, ...]:
    """Assign every panel to a body part and give each part its major axis (Sec. 6.1).

    Parameters
    ----------
    garment : the garment (V (n,3) cm, rest pose of ``body``).
    body : the skinned mannequin (rest points, faces, skin weights, bind transforms).
    joint_map : optional explicit joints of the limbs (``usdgarment.body.JOINT_MAP_KEYS``).
    skeleton : the body's structure when already known (else found from ``body``).

    Returns
    -------
    The body parts that have panels, ordered torso, arm_l, arm_r, leg_l, leg_r; see the
    module docstring for the rules.

    Raises
    ------
    ValueError if the garment has no faces.
    InputError (naming the body's file and Skeleton prim) for a bad joint map or a
    skeleton without a limb that a panel needs.

    Examples
    --------
    On the capsule test body, a square across the chest and a small patch on the
    left forearm: the first is the torso's (axis +Y), the second the left arm's, whose
    axis points from the hand up to the shoulder (-X, +Y in the A pose). Each part
    takes skin weights from a subset of the body triangles:

    >>> from usdgarment.body.capsule import capsule_body
    >>> def square(c, half):
    ...     return np.array(c) + np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]) * half
    >>> body = capsule_body()
    >>> V = np.concatenate([square([0, 120, 14], 10.0), square([45, 111, 7], 2.0)])
    >>> F = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]])
    >>> garment = GarmentMesh(V, F, np.array([0, 0, 1, 1]), ("front", "sleeve_left"))
    >>> parts = body_parts(garment, body)
    >>> [(p.name, p.panels, p.axis.round(3).tolist()) for p in parts]
    [('torso', (0,), [0.0, 1.0, 0.0]), ('arm_l', (1,), [-0.707, 0.707, 0.0])]
    >>> all(0 < len(p.skin_faces) < len(body.faces) for p in parts)
    True
    """
    if len(garment.F) == 0:
        raise ValueError("garment has no faces")
    J = len(body.joint_names)
    pos = body.bind_transforms[:, 3, :3]
    if skeleton is None:
        try:
            skeleton = skeleton_structure(
                body.joint_parents, pos, names=body.joint_names, joint_map=joint_map
            )
        except ValueError as error:
            raise InputError(str(error), file=body.file, prim=body.skeleton_prim) from error
    needed = _needed_limbs(garment.panel_names)
    missing = skeleton.missing(sorted(needed))
    if missing:
        what = ", ".join(f"{_LIMB_WORDS[m]} (for panel {needed[m]})" for m in missing)
        raise InputError(
            f"the skeleton has no {what}: found no chain of joints branching off the spine "
            f"there; add the limb's joints or name them in a joint map "
            f"(garment:jointMap on the sketch, or --joint-map FILE.json)",
            file=body.file,
            prim=body.skeleton_prim,
        )
    cats = list(skeleton.category)
    used = np.unique(garment.F)
    idx, w = transfer_weights(
        garment.V[used], body.points, body.faces, body.joint_indices, body.joint_weights
    )
    dense = np.zeros((len(used), J))
    np.add.at(dense, (np.repeat(np.arange(len(used)), idx.shape[1]), idx.ravel()), w.ravel())
    vweight = np.zeros((len(garment.V), J))
    vweight[used] = dense
    vcat = np.array(cats, dtype=object)[np.argmax(vweight, axis=1)]
    # Vertex area (a third of each adjacent face) for the area majority.
    T = garment.V[garment.F]
    area = 0.5 * np.linalg.norm(np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]), axis=1)
    mid_x = float(pos[skeleton.pelvis, 0]) if skeleton.pelvis >= 0 else skeleton.mid_x
    groups: dict[str, list[int]] = {}
    for p in range(len(garment.panel_names)):
        faces = np.flatnonzero(garment.panel == p)
        if len(faces) == 0:
            continue
        vs = np.unique(garment.F[faces])
        x = garment.V[vs, 0] - mid_x
        width = max(float(np.ptp(x)), 1e-9)
        straddles = min(-x.min(), x.max()) >= 0.1 * width
        label = "torso"
        if not straddles:
            va = np.zeros(len(garment.V))
            np.add.at(va, garment.F[faces].ravel(), np.repeat(area[faces] / 3.0, 3))
            votes: dict[str, float] = {}
            for c in ("arm_l", "arm_r", "leg_l", "leg_r", "torso"):
                votes[c] = float(va[vs][vcat[vs] == c].sum())
            limb = max(("arm_l", "arm_r", "leg_l", "leg_r"), key=lambda c: votes[c])
            if votes[limb] >= votes["torso"]:
                label = limb
        groups.setdefault(label, []).append(p)
        log.debug("panel %s -> %s", garment.panel_names[p], label)
    children: dict[int, list[int]] = {}
    for j, par in enumerate(body.joint_parents):
        if par >= 0:
            children.setdefault(int(par), []).append(j)
    dominant = _dominant_joints(body)
    parts = []
    for name in ("torso", "arm_l", "arm_r", "leg_l", "leg_r"):
        if name not in groups:
            continue
        panels = tuple(groups[name])
        faces = np.flatnonzero(np.isin(garment.panel, panels))
        vs = np.unique(garment.F[faces])
        jw = vweight[vs].sum(axis=0)
        member = np.array([c == name for c in cats])
        if name == "torso":
            js = np.flatnonzero(member & (jw > 1e-6 * jw.sum()))
            if len(js) < 2:
                js = np.flatnonzero(member)
            top, bottom = js[np.argmax(pos[js, 1])], js[np.argmin(pos[js, 1])]
            axis = pos[top] - pos[bottom]
            if np.linalg.norm(axis) < 1e-6 or axis[1] <= 0:
                axis = np.array([0.0, 1.0, 0.0])
            joints = (int(bottom), int(top))
        else:
            js = np.flatnonzero(member & (jw > 0))
            axis = np.zeros(3)
            for j in js:
                kids = [c for c in children.get(int(j), []) if cats[c] == name]
                bone = pos[j] - (
                    pos[kids].mean(axis=0) if kids else 2 * pos[j] - pos[body.joint_parents[j]]
                )
                axis += jw[j] * bone
            if np.linalg.norm(axis) < 1e-9:
                axis = np.array([0.0, 1.0, 0.0])
            joints = tuple(int(j) for j in js)
        skin = _skin_faces(name, body, skeleton, dominant)
        parts.append(BodyPart(name, panels, axis / np.linalg.norm(axis), joints, skin))
    return tuple(parts)
