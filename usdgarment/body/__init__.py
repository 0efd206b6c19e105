"""The mannequin: skinned body arrays and the distance field around it (Sec. 3, Sec. 6)."""

from usdgarment.body.body import Body
from usdgarment.body.distance_field import DistanceField, SurfacePoints
from usdgarment.body.field_cache import cached_distance_field
from usdgarment.body.signed_distance import signed_distance
from usdgarment.body.skeleton import JOINT_MAP_KEYS, Skeleton, skeleton_structure
from usdgarment.body.skinning import linear_blend_skin, transfer_weights
from usdgarment.body.test_body import CAPSULE_POSES, CapsuleBody, capsule_body

__all__ = [
    "CAPSULE_POSES",
    "JOINT_MAP_KEYS",
    "Body",
    "CapsuleBody",
    "DistanceField",
    "Skeleton",
    "SurfacePoints",
    "cached_distance_field",
    "capsule_body",
    "linear_blend_skin",
    "signed_distance",
    "skeleton_structure",
    "transfer_weights",
]
