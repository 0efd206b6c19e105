"""Girths and ISO 8559-1 landmarks (usdgarment.body.measurements)."""

import numpy as np
import pytest

from usdgarment._resources import resource_dir
from usdgarment.body import measure_body
from usdgarment.body.measurements import arm_vertices, girth
from usdgarment.usd.read_body import read_body


def _cylinder(r=10.0, h=50.0, n=64, rings=11):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ys = np.linspace(0, h, rings)
    V = np.array([(r * np.cos(a), y, r * np.sin(a)) for y in ys for a in t])
    F = []
    for i in range(rings - 1):
        for j in range(n):
            a, b = i * n + j, i * n + (j + 1) % n
            F += [(a, b, b + n), (a, b + n, a + n)]
    return V, np.array(F)


def test_girth_of_a_cylinder_is_the_polygon_perimeter():
    V, F = _cylinder()
    expected = 64 * 2 * 10.0 * np.sin(np.pi / 64)
    assert girth(V, F, 23.7) == pytest.approx(expected, rel=1e-9)
    assert girth(V, F, 60.0) == 0.0


def test_girth_spans_hollows_like_a_tape():
    """Two cylinders side by side: the tape goes around both (convex hull)."""
    V, F = _cylinder(r=5.0)
    V2 = np.concatenate([V - [8, 0, 0], V + [8, 0, 0]])
    F2 = np.concatenate([F, F + len(V)])
    ring = 64 * 2 * 5.0 * np.sin(np.pi / 64)
    assert girth(V2, F2, 20.0) == pytest.approx(ring + 2 * 16.0, rel=1e-3)


def test_bundled_mannequin_landmarks():
    body = read_body(resource_dir("rigs") / "makehuman.usda")
    m = measure_body(body)
    assert m.height == pytest.approx(166.6, abs=0.1)
    # plausible for a 167 cm adult, and in anatomical order
    assert 75 < m.chest < 100 and 60 < m.waist < 80 and 85 < m.hips < 110
    assert m.waist < m.chest and m.waist < m.hips
    assert m.crotch_y < m.hips_y < m.waist_y < m.chest_y
    # the natural waist is narrower than the torso 3 cm above and below it
    arms = arm_vertices(body)
    torso = body.faces[~arms[body.faces].any(axis=1)]
    for dy in (-3.0, 3.0):
        assert m.waist < girth(body.points, torso, m.waist_y + dy)
