"""Tests of the developable approximation loop (approximate, Sec. 4.1-4.3)."""

import numpy as np
import pytest
from develop_meshes import (
    Ball,
    cone_mesh,
    cylinder_mesh,
    grid_mesh,
    hip_panel,
    interior_rms,
    panel_seam_edges,
)

from usdgarment.develop import (
    approximate,
    approximate_with_history,
    local_fit,
)
from usdgarment.develop._mesh import (
    face_normals,
    interior_vertices,
)


def test_wide_cone_respects_the_inequality():
    # Normals at 30 degrees from the axis: cos θ = 0.87 is not allowed (|cos θ| <= 0.5).
    V, F = cone_mesh(30.0)
    fit = local_fit(V, F)
    cone = ~fit.plane
    assert np.all(np.abs(fit.cos_theta[cone]) <= 0.5 + 1e-12)


def test_developable_inputs_stay_put():
    for V, F in (cylinder_mesh(), cone_mesh(70.0, jitter=False)):
        assert interior_rms(V, F) < 1e-12
        V2 = approximate(V, F, iterations=2)
        np.testing.assert_allclose(V2, V, atol=1e-9)


def test_developable_input_with_noise_stays_within_noise():
    V, F = cylinder_mesh(nu=20, nv=12)
    rng = np.random.default_rng(5)
    noise = 1e-3
    Vn = V + rng.normal(scale=noise, size=V.shape)
    V2 = approximate(Vn, F, iterations=1)
    assert np.max(np.linalg.norm(V2 - V, axis=1)) < 10 * noise


def test_noisy_cylinder_becomes_much_more_developable():
    V, F = cylinder_mesh(nu=20, nv=12)
    rng = np.random.default_rng(6)
    Vn = V + rng.normal(scale=0.02, size=V.shape)
    # The paper's small neighbourhood (the default rings=2 before it became 5).
    V2, hist = approximate_with_history(Vn, F, iterations=1, rings=2)
    assert hist[1]["angle_defect_rms"] < hist[0]["angle_defect_rms"] / 5
    np.testing.assert_allclose(hist[1]["angle_defect_rms"], interior_rms(V2, F))


def test_bumpy_cone_and_sphere_cap_become_more_developable():
    V, F = cone_mesh(70.0, nu=30, nv=14, jitter=False)
    V = V * (1 + 0.03 * np.sin(2 * V[:, 2]))[:, None] * [1, 1, 0] + V * [0, 0, 1]
    _, hist = approximate_with_history(V, F, iterations=3)
    rms = [h["angle_defect_rms"] for h in hist]
    assert np.all(np.diff(rms) < 0)
    assert rms[3] < 0.75 * rms[0]
    bump = 0.03 * np.max(np.linalg.norm(V[:, :2], axis=1))
    assert 0 < hist[3]["deviation_max"] < 2 * bump
    u, v, F = grid_mesh(16, 16)
    x, y = (u - 0.5) * 12, (v - 0.5) * 12
    V = np.stack([x, y, np.sqrt(100 - x * x - y * y)], 1)
    _, hist = approximate_with_history(V, F, iterations=3, rings=3)
    assert hist[3]["angle_defect_rms"] < 0.9 * hist[0]["angle_defect_rms"]


def test_pinned_vertices_stay_bit_identical():
    V, F = cylinder_mesh(nu=14, nv=10, bump=0.05)
    waist = np.flatnonzero(V[:, 2] == V[:, 2].max())
    V2 = approximate(V, F, iterations=2, pinned=waist)
    np.testing.assert_array_equal(V2[waist], V[waist])
    assert np.max(np.abs(V2 - V)) > 1e-3


def test_two_panels_stay_welded_without_flips():
    V, F = cylinder_mesh(nu=20, nv=10, bump=0.05)
    panels = (V[F, 0].mean(axis=1) > 0).astype(np.int64)
    # rings=2: the default before it became 5 (written out when the default changed).
    V2, hist = approximate_with_history(V, F, panels, iterations=2, rings=2)
    assert np.all(np.isfinite(V2))
    assert np.all(np.sum(face_normals(V, F) * face_normals(V2, F), axis=1) > 0.9)
    # Welded: the seam vertices are shared, so both panels' seam edges coincide; the
    # seam moved with the surface rather than being held.
    seam = np.unique(panel_seam_edges(F, panels))
    assert len(seam) and np.max(np.abs(V2[seam] - V[seam])) > 1e-4
    assert set(hist[2]["angle_defect_rms_panel"]) == {0, 1}
    interior = interior_vertices(F, panels, np.zeros((0, 2), np.int64), len(V))
    assert not interior[seam].any()


def test_history_callback_and_determinism():
    V, F = cylinder_mesh(nu=10, nv=8, bump=0.05)
    seen = []
    V2, hist = approximate_with_history(
        V, F, iterations=2, callback=lambda i, X, s: seen.append((i, X.shape, s["iteration"]))
    )
    assert seen == [(0, V.shape, 0), (1, V.shape, 1), (2, V.shape, 2)]
    assert hist[0]["deviation_max"] == 0.0 and len(hist) == 3
    np.testing.assert_array_equal(approximate(V, F, iterations=2), V2)
    np.testing.assert_array_equal(approximate(V, F, iterations=0), V)


def test_unused_vertex_keeps_its_place():
    V, F = cylinder_mesh(nu=8, nv=6, bump=0.05)
    V = np.vstack([V, [[100.0, 0.0, 0.0]]])
    V2 = approximate(V, F)
    np.testing.assert_array_equal(V2[-1], V[-1])


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda V, F: (V[:, :2], F), "V must be"),
        (lambda V, F: (np.where(np.arange(len(V))[:, None] == 3, np.nan, V), F), "NaN"),
        (lambda V, F: (V, F + len(V)), "outside"),
        (lambda V, F: (V, F[:, :2]), "F must be"),
        (lambda V, F: (V, np.vstack([F, [[0, 0, 1]]])), "repeats"),
        (
            lambda V, F: (
                np.vstack([V, V[:1] + 1e-20, V[:1] + 2e-20]),
                np.vstack([F, [[0, len(V), len(V) + 1]]]),
            ),
            "degenerate",
        ),  # noqa: E501
    ],
)
def test_bad_mesh_raises(change, match):
    V, F = cylinder_mesh(nu=4, nv=4)
    V, F = change(V, F)
    with pytest.raises(ValueError, match=match):
        approximate(V, F)


def test_bad_options_raise():
    V, F = cylinder_mesh(nu=4, nv=4)
    with pytest.raises(ValueError, match="panels"):
        approximate(V, F, panels=np.zeros(3, int))
    with pytest.raises(ValueError, match="pinned"):
        approximate(V, F, pinned=[len(V)])
    with pytest.raises(ValueError, match="iterations"):
        approximate(V, F, iterations=-1)
    with pytest.raises(ValueError, match="rings"):
        approximate(V, F, rings=0)
    with pytest.raises(ValueError, match="cut_edges"):
        approximate(V, F, cut_edges=[[0, 99]])


def test_hip_panel_with_pinned_waist_loses_most_of_its_stretch():
    # The default neighbourhood (rings per panel: 4 on these 792 faces, 1.4 cm edges) and
    # the examples' iteration count on a smooth doubly curved panel, curvature at the
    # panel's scale, top edge pinned like a waist: the L2 stretch of the ABF++ unfolding
    # drops at least 10x (measured 1.001247 -> 1.000025, 50x; the former defaults, 2
    # rings and 3 iterations, reach 1.000923, 1.4x; 2 rings and 15 iterations 1.000253,
    # 4.9x), the waist stays bit for bit and the deviation stays bounded (6.6 cm on a
    # panel 30 cm high: the plane fits drift, see the next test).
    from usdgarment.develop.approximate import DEFAULT_ITERATIONS
    from usdgarment.flatten import abf
    from usdgarment.metrics import l2_stretch

    V, F = hip_panel(19, 23)
    waist = np.flatnonzero(V[:, 1] == V[:, 1].max())
    before = l2_stretch(V, F, abf(V, F))
    kw = {"iterations": DEFAULT_ITERATIONS, "pinned": waist}
    V2, hist = approximate_with_history(V, F, **kw)
    after = l2_stretch(V2, F, abf(V2, F))
    V_two = approximate(V, F, rings=2, **kw)
    after_two = l2_stretch(V_two, F, abf(V_two, F))
    assert before > 1.001
    assert after - 1.0 < (before - 1.0) / 10.0
    assert after - 1.0 < (after_two - 1.0) / 3.0
    np.testing.assert_array_equal(V2[waist], V[waist])
    assert hist[-1]["deviation_max"] < 8.0
    assert np.all(np.sum(face_normals(V, F) * face_normals(V2, F), axis=1) > 0.5)


def test_body_keeps_the_garment_out():
    # A cap of a 10.5 cm sphere over a 10 cm ball, two edges pinned: without the body the
    # developable approximation cuts into the ball (measured: -0.28 cm), with it every
    # vertex stays near the clearance (0.45 cm of 0.5) and the cap still gets more
    # developable.
    u, v, F = grid_mesh(14, 14)
    x, y = (u - 0.5) * 12, (v - 0.5) * 12
    V = np.stack([x, y, np.sqrt(10.5**2 - x * x - y * y)], 1)
    rim = np.flatnonzero((u == 0) | (u == 1))
    ball = Ball(10.0)
    free = approximate(V, F, iterations=10, pinned=rim)
    assert ball.sample(free).min() < 0.0
    V2, hist = approximate_with_history(V, F, iterations=10, pinned=rim, body=ball, clearance=0.5)
    assert ball.sample(V2).min() > 0.4
    assert hist[-1]["body_distance_min"] > 0.4
    assert hist[-1]["angle_defect_rms"] < hist[0]["angle_defect_rms"]
    np.testing.assert_array_equal(V2[rim], V[rim])
    with pytest.raises(ValueError, match="body"):
        approximate(V, F, body=object())
    with pytest.raises(ValueError, match="clearance"):
        approximate(V, F, body=ball, clearance=float("nan"))
