"""SVG path data and transforms: exact lines, curves flattened within the tolerance."""

import math

import numpy as np
import pytest

from usdgarment.drawing.svg_path import (
    PathError,
    apply_transform,
    flatten_path,
    parse_transform,
)


def _dist_to_polyline(Q, P):
    A, B = P[:-1], P[1:]
    AB = B - A
    t = np.clip(np.einsum("qsk,sk->qs", Q[:, None] - A[None], AB) / (AB**2).sum(1), 0, 1)
    C = A[None] + t[..., None] * AB[None]
    return np.linalg.norm(Q[:, None] - C, axis=2).min(axis=1)


def test_lines_absolute_relative_h_v_and_implicit_repeats():
    ((P, closed),) = flatten_path("M 1,2 L 3 2 h 2 v -1 l -1,-1 1,0 Z", 0.1)
    np.testing.assert_allclose(P, [[1, 2], [3, 2], [5, 2], [5, 1], [4, 0], [5, 0]])
    assert closed
    ((P, closed),) = flatten_path("m 10 10 5 0 0 5", 0.1)  # implicit relative linetos
    np.testing.assert_allclose(P, [[10, 10], [15, 10], [15, 15]])
    assert not closed


def test_two_subpaths():
    pieces = flatten_path("M0,0 L1,0 M5,5 L6,5", 0.1)
    assert [len(P) for P, _ in pieces] == [2, 2]


@pytest.mark.parametrize("tol", [0.5, 0.05])
def test_cubic_is_within_tolerance_of_the_exact_curve(tol):
    p = np.array([[0.0, 0.0], [30.0, 80.0], [70.0, -40.0], [100.0, 20.0]])
    ((P, _),) = flatten_path("M0,0 C30,80 70,-40 100,20", tol)
    t = np.linspace(0, 1, 2001)[:, None]
    exact = (
        (1 - t) ** 3 * p[0] + 3 * (1 - t) ** 2 * t * p[1] + 3 * (1 - t) * t**2 * p[2] + t**3 * p[3]
    )
    assert _dist_to_polyline(exact, P).max() <= tol
    np.testing.assert_allclose(P[[0, -1]], p[[0, -1]])
    # adaptive: a finer tolerance needs more points, but not wastefully many
    assert len(P) < 4 * math.sqrt(100 / tol) + 10


def test_smooth_cubic_and_quadratic_reflect_the_control_point():
    ((A, _),) = flatten_path("M0,0 C0,10 10,10 10,0 S20,-10 20,0", 0.01)
    ((B, _),) = flatten_path("M0,0 C0,10 10,10 10,0 C10,-10 20,-10 20,0", 0.01)
    np.testing.assert_allclose(A, B)
    ((A, _),) = flatten_path("M0,0 Q5,10 10,0 T20,0", 0.01)
    ((B, _),) = flatten_path("M0,0 Q5,10 10,0 Q15,-10 20,0", 0.01)
    np.testing.assert_allclose(A, B)
    # a quadratic's apex: (0.25, 0.5, 0.25) of the control points
    ((P, _),) = flatten_path("M0,0 Q5,10 10,0", 0.001)
    assert abs(P[:, 1].max() - 5.0) < 0.002


@pytest.mark.parametrize("sweep,sign", [(1, -1), (0, 1)])
def test_arc_points_lie_on_the_circle_within_tolerance(sweep, sign):
    # half circle of radius 50 from (0,0) to (100,0), centre (50,0)
    ((P, _),) = flatten_path(f"M0,0 A50,50 0 0 {sweep} 100,0", 0.05)
    r = np.linalg.norm(P - [50.0, 0.0], axis=1)
    np.testing.assert_allclose(r, 50.0, atol=1e-9)  # vertices on the arc
    mid = 0.5 * (P[:-1] + P[1:])
    assert (50.0 - np.linalg.norm(mid - [50.0, 0.0], axis=1)).max() <= 0.05  # sagitta
    # sweep 1 (positive angle: clockwise on the y-down page) passes over the top, y = -50
    assert np.sign(P[len(P) // 2, 1]) == sign


def test_arc_radius_too_small_is_scaled_up():
    ((P, _),) = flatten_path("M0,0 A1,1 0 0 1 10,0", 0.01)
    np.testing.assert_allclose(np.linalg.norm(P - [5.0, 0.0], axis=1), 5.0, atol=1e-9)


def test_bad_path_data_is_a_path_error():
    for d in ("L 1 2", "M 1", "M 0 0 L 1 2 x", "M 0 0 Z 3 4"):
        with pytest.raises(PathError):
            flatten_path(d, 0.1)


def test_transforms_compose_right_to_left():
    M = parse_transform("translate(10,20) rotate(90) scale(2)")
    np.testing.assert_allclose(apply_transform(M, [[1.0, 0.0]]), [[10.0, 22.0]], atol=1e-12)
    M = parse_transform("matrix(1,0,0,-1,5,7)")
    np.testing.assert_allclose(apply_transform(M, [[1.0, 1.0]]), [[6.0, 6.0]])
    M = parse_transform("rotate(180, 5, 5)")
    np.testing.assert_allclose(apply_transform(M, [[0.0, 0.0]]), [[10.0, 10.0]], atol=1e-12)
    np.testing.assert_allclose(parse_transform(None), np.eye(3))
    with pytest.raises(PathError):
        parse_transform("shear(3)")
    with pytest.raises(PathError):
        parse_transform("translate(1,2,3)")
