"""Geometry shared by the stages: mesh validation, edges, areas and angles
(:mod:`usdgarment.geometry.mesh`), closest points on triangles
(:mod:`usdgarment.geometry.triangles`), points in planar triangulations
(:mod:`usdgarment.geometry.locate`) and polylines (:mod:`usdgarment.geometry.polyline`).
Plain numpy in and out; every stage uses these instead of its own copy.
"""

from usdgarment.geometry.locate import locate_in_triangles
from usdgarment.geometry.mesh import (
    corner_angles,
    degenerate_faces,
    edge_keys,
    face_edges,
    face_normals,
    signed_areas,
    triangle_areas,
    validate_faces,
    validate_mesh,
    validate_points,
)
from usdgarment.geometry.polyline import (
    arc_length,
    nearest_on_polyline,
    point_segment_distance,
    polyline_length,
)

__all__ = [
    "arc_length",
    "corner_angles",
    "degenerate_faces",
    "edge_keys",
    "face_edges",
    "face_normals",
    "locate_in_triangles",
    "nearest_on_polyline",
    "point_segment_distance",
    "polyline_length",
    "signed_areas",
    "triangle_areas",
    "validate_faces",
    "validate_mesh",
    "validate_points",
]
