"""The skeleton's structure: spine, arms and legs found from hierarchy and rest geometry.

Sec. 6.1 of the paper divides the body "into a set of roughly cylindrical parts (typically
the arms, the legs and the torso)". Which joints make up each part is read here from the
skeleton itself, never from joint names, so that any convention works (Mixamo's
``mixamorig:LeftArm``, MakeHuman's ``upperarm_l``, anonymous names), with 20 to 100+
joints, with or without fingers and toes, with twist or roll joints:

1. **Spine**: the path from the root to the highest joint of the rest pose (the head or a
   head-top end joint). Its mean x is the body's mid-plane.
2. **Legs**: on each side of the mid-plane (more than 3 % of the skeleton's height away),
   the lowest joint off the spine; the leg is the branch of the spine holding it (from
   the spine joint it hangs off, the *pelvis*, down). A leg must reach the lowest 30 % of
   the height and be at least 25 % of the height long.
3. **Arms**: on each side, the joint off the spine and off the legs farthest from the
   mid-plane; the arm is the spine's branch holding it. It must be at least 20 % of the
   height long. The *shoulder* (where the upper arm begins) is the first joint of the
   arm's chain at least 6.5 % of the height from the mid-plane (the joints before it are
   the clavicle, part of the torso); the *elbow* the first chain joint at least 13 % of the
   height beyond the shoulder (a twist joint at mid-humerus is skipped), the *wrist* the
   first one at least 10.5 % of the height beyond the elbow.
4. Left is +X (the body faces +Z; ``_l`` in part names), right is -X.

An explicit joint map overrides the search: ``{"head": J, "upperarm_l": J, "upperarm_r": J,
"thigh_l": J, "thigh_r": J}`` (each value a joint name or path; any subset): the spine then
runs from the root to ``head``, and a limb is the named joint with all its descendants.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["JOINT_MAP_KEYS", "Skeleton", "parse_joint_map", "skeleton_structure"]

JOINT_MAP_KEYS = ("head", "upperarm_l", "upperarm_r", "thigh_l", "thigh_r")
LIMBS = ("arm_l", "arm_r", "leg_l", "leg_r")

_SIDE_TOL = 0.03  # of the height: a joint this far from the mid-plane has a side
_LEG_REACH = 0.30  # a leg reaches the lowest 30 % of the height
_LEG_LENGTH = 0.25
_ARM_LENGTH = 0.20
_SHOULDER = 0.065  # upper arm starts this far (of the height) from the mid-plane
_ELBOW = 0.13  # the elbow is at least this far (of the height) from the shoulder
_WRIST = 0.105  # the wrist is at least this far (of the height) from the elbow


@dataclass(frozen=True, eq=False)
class Skeleton:
    """Structure of a skeleton (joint indices into the skeleton's joint order).

    Attributes
    ----------
    spine : root ... head, the path from the root to the top of the head.
    pelvis : the spine joint the legs hang off (-1 without legs).
    limbs : ``arm_l``, ``arm_r``, ``leg_l``, ``leg_r`` -> the joints of that limb (its
        branch below the spine, parents first; for an arm from the shoulder on, the
        clavicle excluded); a missing limb is absent.
    shoulder, elbow, wrist : ``arm_l`` / ``arm_r`` -> joint index of the upper arm's
        start, of the elbow (the end of the upper-arm bone) and of the wrist (the end of
        the forearm).
    category : (J,) per joint ``torso``, ``arm_l``, ``arm_r``, ``leg_l`` or ``leg_r``.
    mid_x : x of the body's mid-plane, cm.

    Example
    -------
    >>> from usdgarment.body import capsule_body
    >>> body = capsule_body()
    >>> sk = skeleton_structure(body.joint_parents, body.bind_transforms[:, 3, :3])
    >>> sk.pelvis, sk.limbs["arm_l"], sk.wrist["arm_l"]
    (1, (8, 9, 10), 10)
    >>> sk.category[8], sk.category[15]
    ('arm_l', 'leg_l')
    """

    spine: tuple[int, ...]
    pelvis: int
    limbs: Mapping[str, tuple[int, ...]]
    shoulder: Mapping[str, int]
    elbow: Mapping[str, int]
    wrist: Mapping[str, int]
    category: tuple[str, ...]
    mid_x: float

    def missing(self, needed: Sequence[str]) -> list[str]:
        """The limbs of ``needed`` that the skeleton lacks."""
        return [n for n in needed if n not in self.limbs]


def parse_joint_map(text: str) -> dict[str, str]:
    """A joint map from its JSON text: an object whose keys are ``JOINT_MAP_KEYS`` and whose
    values are joint names (or paths).

    Raises
    ------
    ValueError
        Not JSON, not an object of strings, or an unknown key (the message says which).

    Example
    -------
    >>> parse_joint_map('{"head": "Head", "thigh_l": "LeftUpLeg"}')
    {'head': 'Head', 'thigh_l': 'LeftUpLeg'}
    """
    try:
        value = json.loads(text)
    except json.JSONDecodeError as error:
        raise ValueError(f"the joint map is not JSON ({error})") from None
    if not isinstance(value, dict) or not all(
        isinstance(k, str) and isinstance(v, str) for k, v in value.items()
    ):
        raise ValueError(
            'the joint map must be a JSON object of joint names, e.g. {"upperarm_l": "LeftArm"}'
        )
    unknown = sorted(set(value) - set(JOINT_MAP_KEYS))
    if unknown:
        raise ValueError(
            f"unknown joint map keys {unknown} (allowed: {', '.join(JOINT_MAP_KEYS)})"
        )
    return dict(value)


def _children(parents: NDArray[np.int64]) -> list[list[int]]:
    kids: list[list[int]] = [[] for _ in parents]
    for j, p in enumerate(parents):
        if p >= 0:
            kids[int(p)].append(j)
    return kids


def _path_to_root(parents: NDArray[np.int64], j: int) -> list[int]:
    out = [j]
    while parents[out[-1]] >= 0:
        out.append(int(parents[out[-1]]))
    return out[::-1]


def _subtree(kids: list[list[int]], j: int) -> list[int]:
    out, stack = [], [j]
    while stack:
        k = stack.pop()
        out.append(k)
        stack.extend(reversed(kids[k]))
    return sorted(out)


def _branch(parents, spine_set: set[int], j: int) -> tuple[int, int]:
    """(the spine joint that joint ``j``'s branch hangs off, the branch's first joint)."""
    path = _path_to_root(parents, j)
    for a, b in zip(path[::-1][1:], path[::-1], strict=False):
        if a in spine_set:
            return a, b
    raise ValueError("joint is not below the spine")


def _resolve(names: Sequence[str], value: str) -> int:
    for i, n in enumerate(names):
        if value in (n, n.rsplit("/", 1)[-1]):
            return i
    raise KeyError(value)


def skeleton_structure(
    parents: ArrayLike,
    positions: ArrayLike,
    *,
    names: Sequence[str] | None = None,
    joint_map: Mapping[str, str] | None = None,
) -> Skeleton:
    """Find the spine, the arms and the legs of a skeleton (module docstring, Sec. 6.1).

    Parameters
    ----------
    parents : (J,) int, parent index per joint (-1 for a root), parents first.
    positions : (J,3) float, rest (bind) joint positions, cm, Y up, facing +Z.
    names : (J,) joint names or paths, needed only with ``joint_map``.
    joint_map : optional override (keys of ``JOINT_MAP_KEYS``, values joint names).

    Returns
    -------
    Skeleton. Limbs that cannot be found are absent (see ``Skeleton.missing``).

    Raises
    ------
    ValueError
        Bad shapes, a parent after its child, or a joint map with an unknown key or joint.

    Example
    -------
    >>> from usdgarment.body import capsule_body
    >>> body = capsule_body()
    >>> sk = skeleton_structure(body.joint_parents, body.bind_transforms[:, 3, :3])
    >>> sk.pelvis, sk.limbs["arm_l"], sk.wrist["arm_l"]
    (1, (8, 9, 10), 10)
    """
    par = np.asarray(parents, np.int64)
    pos = np.asarray(positions, np.float64)
    J = len(par)
    if pos.shape != (J, 3) or J == 0:
        raise ValueError(f"positions must be ({J},3), got {pos.shape}")
    if np.any(par >= np.arange(J)):
        raise ValueError("parents must come before their children")
    joint_map = dict(joint_map or {})
    unknown = sorted(set(joint_map) - set(JOINT_MAP_KEYS))
    if unknown:
        raise ValueError(
            f"unknown joint map keys {unknown} (allowed: {', '.join(JOINT_MAP_KEYS)})"
        )
    mapped: dict[str, int] = {}
    for key, value in joint_map.items():
        if names is None:
            raise ValueError("a joint map needs the joint names")
        try:
            mapped[key] = _resolve(names, str(value))
        except KeyError:
            raise ValueError(f"joint map {key!r}: no joint named {value!r}") from None
    kids = _children(par)
    height = max(float(np.ptp(pos[:, 1])), 1e-9)
    top = mapped.get("head", int(np.argmax(pos[:, 1])))
    spine = _path_to_root(par, top)
    spine_set = set(spine)
    mid_x = float(np.mean(pos[spine, 0]))
    side_of = np.where(pos[:, 0] - mid_x > _SIDE_TOL * height, 1, 0) + np.where(
        pos[:, 0] - mid_x < -_SIDE_TOL * height, -1, 0
    )
    off_spine = np.array([j not in spine_set for j in range(J)])
    y0 = float(pos[:, 1].min())
    limbs: dict[str, tuple[int, ...]] = {}
    pelvis = -1

    def chain_length(branch: list[int]) -> float:
        return float(sum(np.linalg.norm(pos[j] - pos[par[j]]) for j in branch if par[j] >= 0))

    taken = np.zeros(J, bool)
    for side, sign in (("l", 1), ("r", -1)):
        name = f"leg_{side}"
        if f"thigh_{side}" in mapped:
            first = mapped[f"thigh_{side}"]
            limbs[name] = tuple(_subtree(kids, first))
            pelvis = int(par[first]) if par[first] >= 0 else first
            continue
        cand = np.flatnonzero(off_spine & (side_of == sign))
        if len(cand) == 0:
            continue
        low = int(cand[np.argmin(pos[cand, 1])])
        if pos[low, 1] > y0 + _LEG_REACH * height:
            continue
        hub, first = _branch(par, spine_set, low)
        branch = _subtree(kids, first)
        reach = pos[low] - pos[hub]
        if (
            chain_length(_path_to_root(par, low)[len(_path_to_root(par, hub)) :])
            < (_LEG_LENGTH * height)
            or reach[1] >= 0
        ):
            continue
        limbs[name] = tuple(branch)
        pelvis = hub
    for leg in ("leg_l", "leg_r"):
        taken[list(limbs.get(leg, ()))] = True
    shoulder: dict[str, int] = {}
    elbow: dict[str, int] = {}
    wrist: dict[str, int] = {}
    for side, sign in (("l", 1), ("r", -1)):
        name = f"arm_{side}"
        if f"upperarm_{side}" in mapped:
            first = mapped[f"upperarm_{side}"]
            branch = _subtree(kids, first)
            far = int(branch[np.argmax(np.linalg.norm(pos[branch] - pos[first], axis=1))])
            chain = _path_to_root(par, far)
            chain = chain[chain.index(first) :]
            start = first
        else:
            cand = np.flatnonzero(off_spine & ~taken & (side_of == sign))
            if len(cand) == 0:
                continue
            far = int(cand[np.argmax(sign * (pos[cand, 0] - mid_x))])
            hub, first = _branch(par, spine_set, far)
            branch = _subtree(kids, first)
            # the chain to the branch's joint farthest from its start (a fingertip)
            tip = int(branch[np.argmax(np.linalg.norm(pos[branch] - pos[first], axis=1))])
            chain = _path_to_root(par, tip)
            chain = chain[chain.index(first) :]
            if chain_length(chain[1:]) + float(np.linalg.norm(pos[first] - pos[hub])) < (
                _ARM_LENGTH * height
            ):
                continue
            lateral = sign * (pos[chain, 0] - mid_x)
            beyond = np.flatnonzero(lateral >= _SHOULDER * height)
            start = chain[int(beyond[0])] if len(beyond) else chain[0]
            chain = chain[chain.index(start) :]
        dist = np.linalg.norm(pos[chain] - pos[start], axis=1)
        after = np.flatnonzero(dist >= _ELBOW * height)
        elbow[name] = int(chain[int(after[0])]) if len(after) else int(chain[-1])
        rest = chain[chain.index(elbow[name]) :]
        beyond_elbow = np.flatnonzero(
            np.linalg.norm(pos[rest] - pos[elbow[name]], axis=1) >= _WRIST * height
        )
        wrist[name] = int(rest[int(beyond_elbow[0])]) if len(beyond_elbow) else int(rest[-1])
        shoulder[name] = int(start)
        limbs[name] = tuple(_subtree(kids, start))
    category = ["torso"] * J
    for name in ("leg_l", "leg_r", "arm_l", "arm_r"):
        for j in limbs.get(name, ()):
            category[j] = name
    return Skeleton(
        spine=tuple(spine),
        pelvis=pelvis,
        limbs={k: limbs[k] for k in LIMBS if k in limbs},
        shoulder=shoulder,
        elbow=elbow,
        wrist=wrist,
        category=tuple(category),
        mid_x=mid_x,
    )
