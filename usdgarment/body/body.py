"""The skinned mannequin as plain arrays, in cm, Y up, facing +Z."""

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, eq=False)
class Body:
    """A skinned body read from a stage (see ``usdgarment.usd.read_body``).

    All positions are world space in centimetres, Y up, the body facing +Z. Matrices follow
    the USD convention: row vectors, ``p' = [p, 1] @ M``, translation in the last row.

    Attributes
    ----------
    points : (n,3) float64, rest (bind-pose) points of the skinned mesh.
    faces : (m,3) int64, triangles (polygons fan-triangulated on read).
    joint_names : (J,) the Skeleton's joint paths (``"Root/pelvis/spine_01"``...).
    joint_parents : (J,) int64, parent index per joint, -1 for a root.
    joint_indices : (n,k) int64, influencing joint per point (k influences, usually 4).
    joint_weights : (n,k) float64, weights per point, each row sums to 1.
    bind_transforms : (J,4,4) float64, world-space bind transform per joint (cm, Y up).
    times : (T,) float64, the pose time codes of the SkelAnimation (one entry, the rest
        pose, when the stage has no animation).
    pose_names : (T,) name of each pose (from custom data, else ``"t<time>"``).
    skinning_transforms : (T,J,4,4) float64, per pose and joint the matrix taking a rest
        point to its posed place (inverse bind times posed joint world transform), so that
        linear blend skinning of ``points`` reproduces ``posed_points``.
    posed_points : (T,n,3) float64, the skinned points per pose as UsdSkel computes them.
    file : the layer the body was read from.
    prim : prim path of the skinned mesh.
    skeleton_prim : prim path of the Skeleton.
    """

    points: NDArray[np.float64]
    faces: NDArray[np.int64]
    joint_names: tuple[str, ...]
    joint_parents: NDArray[np.int64]
    joint_indices: NDArray[np.int64]
    joint_weights: NDArray[np.float64]
    bind_transforms: NDArray[np.float64]
    times: NDArray[np.float64]
    pose_names: tuple[str, ...]
    skinning_transforms: NDArray[np.float64]
    posed_points: NDArray[np.float64]
    file: str = ""
    prim: str = ""
    skeleton_prim: str = ""

    @property
    def height(self) -> float:
        """Standing height of the rest body in cm (extent along Y)."""
        return float(np.ptp(self.points[:, 1]))

    @classmethod
    def from_arrays(
        cls,
        points,
        faces,
        *,
        joint_names=("root",),
        joint_parents=None,
        joint_indices=None,
        joint_weights=None,
        bind_transforms=None,
        skinning_transforms=None,
        times=None,
        pose_names=None,
    ) -> "Body":
        """A body made of arrays (no file), cm, Y up, facing +Z.

        With only ``points`` (n,3) and ``faces`` (m,3) it is a body of one joint in one
        (rest) pose. A skinned body gives its skeleton (``joint_names`` (J,) paths,
        ``joint_parents`` (J,), ``bind_transforms`` (J,4,4) world, row vectors), skin
        (``joint_indices``, ``joint_weights``: (n,k)) and poses (``skinning_transforms``
        (T,J,4,4), rest point to posed point, with ``times`` (T,) and ``pose_names``); the
        posed points are made by linear blend skinning.

        Example
        -------
        >>> import numpy as np
        >>> V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
        >>> F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
        >>> Body.from_arrays(V, F).posed_points.shape
        (1, 4, 3)
        """
        from usdgarment.body.skinning import linear_blend_skin

        P = np.ascontiguousarray(points, dtype=np.float64)
        F = np.ascontiguousarray(faces, dtype=np.int64)
        if P.ndim != 2 or P.shape[1] != 3 or F.ndim != 2 or F.shape[1] != 3:
            raise ValueError(f"points must be (n,3) and faces (m,3), got {P.shape}, {F.shape}")
        names = tuple(str(n) for n in joint_names)
        J = len(names)
        parents = (
            np.full(J, -1, np.int64)
            if joint_parents is None
            else np.asarray(joint_parents, np.int64)
        )
        if joint_indices is None:
            if J != 1:
                raise ValueError("joint_indices and joint_weights are needed for J > 1 joints")
            idx, w = np.zeros((len(P), 1), np.int64), np.ones((len(P), 1))
        else:
            idx = np.asarray(joint_indices, np.int64)
            w = np.asarray(joint_weights, np.float64)
        bind = (
            np.tile(np.eye(4), (J, 1, 1))
            if bind_transforms is None
            else np.asarray(bind_transforms, np.float64)
        )
        M = (
            np.tile(np.eye(4), (1, J, 1, 1))
            if skinning_transforms is None
            else np.asarray(skinning_transforms, np.float64)
        )
        T = len(M)
        t = np.arange(T, dtype=np.float64) if times is None else np.asarray(times, np.float64)
        pnames = tuple(pose_names) if pose_names is not None else tuple(f"t{x:g}" for x in t)
        if len(t) != T or len(pnames) != T:
            raise ValueError(f"{T} poses but {len(t)} times and {len(pnames)} pose names")
        posed = linear_blend_skin(P, idx, w, M)
        return cls(P, F, names, parents, idx, w, bind, t, pnames, M, posed)

    def joint(self, short_name: str) -> int:
        """Index of the joint whose last path element is ``short_name``."""
        for i, name in enumerate(self.joint_names):
            if name.rsplit("/", 1)[-1] == short_name:
                return i
        raise KeyError(short_name)
