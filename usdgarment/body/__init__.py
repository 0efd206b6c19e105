"""The mannequin: skinned body arrays and the distance field around it (Sec. 3, Sec. 6)."""

from usdgarment.body.body import Body
from usdgarment.body.capsule import CAPSULE_POSES, CapsuleBody, capsule_body
from usdgarment.body.distance_field import DistanceField, SurfacePoints
from usdgarment.body.field_cache import cached_distance_field
from usdgarment.body.signed_distance import signed_distance
from usdgarment.body.skinning import linear_blend_skin, transfer_weights

__all__ = [
    "CAPSULE_POSES",
    "Body",
    "CapsuleBody",
    "DistanceField",
    "SurfacePoints",
    "cached_distance_field",
    "capsule_body",
    "linear_blend_skin",
    "signed_distance",
    "transfer_weights",
]
