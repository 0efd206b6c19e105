"""The mannequin: skinned body arrays and the distance field around it (Sec. 3, Sec. 6)."""

from usdgarment.body.body import Body
from usdgarment.body.capsule import CAPSULE_POSES, CapsuleBody, capsule_body
from usdgarment.body.distance_field import DistanceField, SurfacePoints
from usdgarment.body.field_cache import cached_distance_field
from usdgarment.body.grading import GradingFrame, body_frame, grade_points
from usdgarment.body.mannequin import MadeMannequin, fit_mannequin
from usdgarment.body.measurements import Measurements, measure_body, measure_points
from usdgarment.body.signed_distance import signed_distance
from usdgarment.body.skeleton import JOINT_MAP_KEYS, Skeleton, skeleton_structure
from usdgarment.body.skinning import linear_blend_skin, transfer_weights

__all__ = [
    "CAPSULE_POSES",
    "JOINT_MAP_KEYS",
    "MadeMannequin",
    "Measurements",
    "Body",
    "CapsuleBody",
    "DistanceField",
    "GradingFrame",
    "Skeleton",
    "SurfacePoints",
    "body_frame",
    "cached_distance_field",
    "capsule_body",
    "fit_mannequin",
    "grade_points",
    "linear_blend_skin",
    "measure_body",
    "measure_points",
    "signed_distance",
    "skeleton_structure",
    "transfer_weights",
]
