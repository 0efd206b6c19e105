"""Geometry shared by the stages: polylines (arc length, nearest points, distances to
segments). Plain numpy in and out; every stage uses these instead of its own copy."""

from usdgarment.geometry.polyline import arc_length, nearest_on_polyline, point_segment_distance

__all__ = ["arc_length", "nearest_on_polyline", "point_segment_distance"]
