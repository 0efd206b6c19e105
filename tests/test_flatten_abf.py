"""Tests for usdgarment.flatten.abf (ABF++, paper Sec. 4.4)."""

import logging

import numpy as np
import pytest

from usdgarment import metrics
from usdgarment.flatten import abf, true_size
from usdgarment.flatten._mesh import DiskTopology, corner_angles, signed_areas
from usdgarment.sketch.garment_mesh import cut_mesh

# ---------------------------------------------------------------- test meshes


def _quad_grid(nu, nv):
    idx = np.arange((nu + 1) * (nv + 1)).reshape(nu + 1, nv + 1)
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
    c, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    return np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])


def _polar_disk(nr, nt):
    """Centre vertex 0 and nr rings of nt vertices: (r, t) per vertex, faces."""
    r = np.concatenate([[0.0], np.repeat(np.arange(1, nr + 1) / nr, nt)])
    t = np.concatenate([[0.0], np.tile(2 * np.pi * np.arange(nt) / nt, nr)])
    j = np.arange(nt)
    F = [np.column_stack([np.zeros(nt, int), 1 + j, 1 + (j + 1) % nt])]
    for i in range(1, nr):
        a, b = 1 + (i - 1) * nt + j, 1 + (i - 1) * nt + (j + 1) % nt
        c, d = 1 + i * nt + j, 1 + i * nt + (j + 1) % nt
        F += [np.column_stack([a, c, d]), np.column_stack([a, d, b])]
    return r, t, np.concatenate(F).astype(np.int64)


def _sphere_cap(cap, nr=12, nt=28, radius=10.0):
    r, t, F = _polar_disk(nr, nt)
    th = r * cap
    V = radius * np.column_stack([np.sin(th) * np.cos(t), np.sin(th) * np.sin(t), np.cos(th)])
    return V, F


def _cone_frustum(half_angle, nr=6, nt=24, s0=4.0, s1=12.0):
    """A cone frustum cut open along the generator t = 0 (columns 0 and nt)."""
    s, t = np.meshgrid(np.linspace(s0, s1, nr + 1), np.linspace(0, 2 * np.pi, nt + 1))
    s, t = s.T.ravel(), t.T.ravel()
    sa, ca = np.sin(half_angle), np.cos(half_angle)
    V = np.column_stack([s * sa * np.cos(t), s * sa * np.sin(t), -s * ca])
    return V, _quad_grid(nr, nt)


def _lscm(V, F):
    """Plain LSCM (Lévy et al. 2002), two far vertices pinned: the comparison baseline."""
    n = len(V)
    e1, e2 = V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]
    x = e1 / np.linalg.norm(e1, axis=1, keepdims=True)
    nrm = np.cross(e1, e2)
    y = np.cross(nrm / np.linalg.norm(nrm, axis=1, keepdims=True), x)
    z = np.stack(
        [
            np.zeros(len(F), complex),
            np.linalg.norm(e1, axis=1) + 0j,
            np.einsum("ij,ij->i", e2, x) + 1j * np.einsum("ij,ij->i", e2, y),
        ],
        axis=1,
    )
    W = np.stack([z[:, 2] - z[:, 1], z[:, 0] - z[:, 2], z[:, 1] - z[:, 0]], axis=1)
    W /= np.sqrt(np.linalg.norm(nrm, axis=1))[:, None]  # |sum W u|^2 / (2 area)
    A = np.zeros((len(F), n), complex)
    np.add.at(A, (np.repeat(np.arange(len(F)), 3), F.ravel()), W.ravel())
    p = int(np.argmax(np.linalg.norm(V - V.mean(0), axis=1)))
    q = int(np.argmax(np.linalg.norm(V - V[p], axis=1)))
    free = np.setdiff1d(np.arange(n), [p, q])
    u = np.zeros(n, complex)
    u[q] = 1.0
    u[free] = np.linalg.lstsq(A[:, free], -A[:, [p, q]] @ u[[p, q]], rcond=None)[0]
    return np.column_stack([u.real, u.imag])


def _edge_lengths(P, F):
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    return np.linalg.norm(P[E[:, 0]] - P[E[:, 1]], axis=1)


# ---------------------------------------------------------------- developable panels


def test_cone_unrolls_exactly_into_its_sector():
    half = np.radians(15.0)
    V, F = _cone_frustum(half)
    UV, info = abf(V, F, return_info=True)
    assert info.method == "abf++" and info.converged
    assert abs(metrics.l2_stretch(V, F, UV) - 1.0) < 1e-5
    np.testing.assert_allclose(_edge_lengths(UV, F), _edge_lengths(V, F), rtol=1e-8)
    # The two cut lines (columns t = 0 and t = 2 pi) meet at the sector angle: 2 pi sin(half)
    # for the smooth cone, nt * 2 asin(sin(half) sin(pi / nt)) for this polyhedral one.
    nr, nt = 6, 24
    sector = nt * 2 * np.arcsin(np.sin(half) * np.sin(np.pi / nt))
    assert sector == pytest.approx(2 * np.pi * np.sin(half), rel=1e-2)
    col0 = np.arange(nr + 1) * (nt + 1)
    col1 = col0 + nt
    d0, d1 = UV[col0[-1]] - UV[col0[0]], UV[col1[-1]] - UV[col1[0]]
    ang = np.arccos(d0 @ d1 / np.linalg.norm(d0) / np.linalg.norm(d1))
    assert ang == pytest.approx(sector, abs=1e-8)
    assert metrics.flipped(F, UV) == 0


def test_cylinder_patch_unrolls_to_a_rectangle_of_true_size():
    radius, arc, height = 5.0, 2.0, 7.0
    nu, nv = 10, 6
    p, z = np.meshgrid(np.linspace(0, arc, nu + 1), np.linspace(0, height, nv + 1), indexing="ij")
    V = np.column_stack([radius * np.cos(p.ravel()), radius * np.sin(p.ravel()), z.ravel()])
    F = _quad_grid(nu, nv)
    UV = abf(V, F, direction=[0.0, 0.0, 1.0])
    np.testing.assert_allclose(_edge_lengths(UV, F), _edge_lengths(V, F), rtol=1e-8)
    # The cylinder axis points along +y, the unrolled arc along x.
    span = UV.max(0) - UV.min(0)
    chord = 2 * radius * np.sin(arc / nu / 2)  # the polygonal arc
    np.testing.assert_allclose(span, [nu * chord, height], rtol=1e-8)
    np.testing.assert_allclose(UV[1] - UV[0], [0.0, height / nv], atol=1e-8)
    assert abs(metrics.l2_stretch(V, F, UV) - 1.0) < 1e-10


def test_dart_slit_opens_as_a_wedge():
    # A cone whose apex lies inside the panel; a dart slit runs from the rim to the apex.
    half = np.radians(60.0)
    nr, nt, L = 5, 24, 10.0
    r, t, F = _polar_disk(nr, nt)
    V = L * np.column_stack(
        [r * np.sin(half) * np.cos(t), r * np.sin(half) * np.sin(t), -r * np.cos(half)]
    )
    spoke = np.concatenate([[0], 1 + np.arange(nr) * nt])  # the vertices at t = 0
    Vc, Fc, vmap = cut_mesh(V, F, np.column_stack([spoke[:-1], spoke[1:]]))
    assert len(Vc) == len(V) + nr  # the slit's rim-side vertices are doubled, not the apex
    UV, info = abf(Vc, Fc, return_info=True)
    assert info.converged
    assert metrics.flipped(Fc, UV) == 0
    assert np.all(signed_areas(Fc, UV) > 0)
    assert abs(metrics.l2_stretch(Vc, Fc, UV) - 1.0) < 1e-5
    # The fabric around the apex keeps its 3D angle; the rest of the turn is the wedge.
    apex = int(np.flatnonzero(vmap == 0)[0])
    at_apex = Fc.ravel() == apex
    fabric = corner_angles(UV, Fc)[at_apex].sum()
    assert fabric == pytest.approx(corner_angles(Vc, Fc)[at_apex].sum(), abs=1e-8)
    wedge = 2 * np.pi - fabric  # 2 pi (1 - sin(half)) for a smooth cone; polygonal here:
    assert wedge == pytest.approx(
        2 * np.pi - nt * 2 * np.arcsin(np.sin(half) * np.sin(np.pi / nt))
    )
    lips = np.flatnonzero(vmap == spoke[-1])  # the two copies of the rim end of the slit
    gap = np.linalg.norm(UV[lips[0]] - UV[lips[1]])
    assert gap == pytest.approx(2 * L * np.sin(wedge / 2), rel=1e-8)


# ---------------------------------------------------------------- curved panels


@pytest.mark.parametrize("cap", [np.pi / 3, np.pi / 2, 2 * np.pi / 3])
def test_sphere_cap_beats_lscm_on_angles_without_flips(cap):
    V, F = _sphere_cap(cap)
    UV, info = abf(V, F, return_info=True)
    assert info.converged and info.iterations <= 10
    assert metrics.flipped(F, UV) == 0
    assert np.all(signed_areas(F, UV) > 0)
    ours = metrics.angle_error(V, F, UV)
    assert ours < metrics.angle_error(V, F, _lscm(V, F))
    # the converged angles satisfy the ABF constraints and make the layout's angles
    a = info.angles
    np.testing.assert_allclose(a.reshape(-1, 3).sum(1), np.pi, atol=1e-9)
    np.testing.assert_allclose(corner_angles(UV, F), a, atol=1e-8)
    topo = DiskTopology(F, len(V))
    wheel = np.bincount(F.ravel(), weights=a, minlength=len(V))[topo.interior]
    np.testing.assert_allclose(wheel, 2 * np.pi, atol=1e-9)


def test_sphere_cap_beats_libigl_lscm():
    igl = pytest.importorskip("igl")
    V, F = _sphere_cap(np.pi / 2)
    b = np.array([0, len(V) - 1])
    uv = igl.lscm(V, F, b, np.array([[0.0, 0.0], [1.0, 0.0]]))[0]
    assert metrics.angle_error(V, F, abf(V, F)) < metrics.angle_error(V, F, uv)


def test_pattern_area_equals_3d_area_and_is_centred():
    V, F = _sphere_cap(np.pi / 2)
    UV = abf(V, F)
    A2 = signed_areas(F, UV)
    A3 = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)
    assert A2.sum() == pytest.approx(A3.sum(), rel=1e-12)
    np.testing.assert_allclose((A2[:, None] * UV[F].mean(1)).sum(0) / A2.sum(), 0, atol=1e-9)


def test_rigid_motion_of_the_panel_does_not_change_the_pattern():
    V, F = _sphere_cap(np.pi / 2, nr=8, nt=17)
    V = V * [1.0, 0.7, 1.0]  # break the symmetry so the principal axis is well defined
    c, s = np.cos(0.7), np.sin(0.7)
    R = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]) @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    UV0 = abf(V, F)
    UV1 = abf(V @ R.T + [3.0, -1.0, 2.0], F)
    np.testing.assert_allclose(UV1, UV0, atol=1e-8)
    np.testing.assert_array_equal(abf(V, F), UV0)  # deterministic


def test_direction_is_aligned_with_plus_y():
    V, F = _sphere_cap(np.pi / 2, nr=8, nt=17)
    d = np.array([1.0, 1.0, 0.0])
    UV = abf(V, F, direction=d)
    # the image of d, averaged over the triangles, points along +y: the vertex most
    # extreme along d lands near the top
    top = np.argmax(V @ d)
    assert UV[top, 1] == pytest.approx(UV[:, 1].max(), rel=0.05)
    assert abs(UV[top, 0]) < 0.1 * np.ptp(UV[:, 0])


# ---------------------------------------------------------------- robustness


def test_near_degenerate_triangles_are_clamped_and_do_not_flip(caplog):
    nu, nv = 8, 6
    u, v = np.meshgrid(np.linspace(0, 4, nu + 1), np.linspace(0, 3, nv + 1), indexing="ij")
    P = np.column_stack([u.ravel(), v.ravel()])
    F = _quad_grid(nu, nv)
    idx = np.arange(len(P)).reshape(nu + 1, nv + 1)
    # Vertex (2,2) exactly onto the edge (3,2)-(3,3): a zero-area triangle; vertex (5,4)
    # almost onto (6,4): needles.
    P[idx[2, 2]] = 0.5 * (P[idx[3, 2]] + P[idx[3, 3]])
    P[idx[5, 4]] = 0.999 * P[idx[6, 4]] + 0.001 * P[idx[5, 4]]
    V = np.column_stack([5 * np.cos(P[:, 0] / 5), 5 * np.sin(P[:, 0] / 5), P[:, 1]])
    with caplog.at_level(logging.INFO, logger="usdgarment.flatten.abf"):
        UV, info = abf(V, F, return_info=True)
    assert info.clamped >= 3
    assert "clamped" in caplog.text
    assert np.all(np.isfinite(UV))
    assert np.all(signed_areas(F, UV) > 0)


def test_unconverged_angles_warn_and_still_give_a_valid_pattern(caplog):
    V, F = _sphere_cap(np.pi / 2)
    with caplog.at_level(logging.WARNING, logger="usdgarment.flatten.abf"):
        UV, info = abf(V, F, max_iterations=0, return_info=True)
    assert not info.converged
    assert "did not converge" in caplog.text
    assert info.method in ("abf++ (not converged)", "lscm", "tutte")
    assert np.all(signed_areas(F, UV) > 0)


def test_hopeless_angle_system_falls_back_to_a_flip_free_embedding(caplog):
    # An almost closed, noisy sphere with a tiny hole: Newton does not converge here.
    V, F = _sphere_cap(0.97 * np.pi, nr=10, nt=20)
    V = V + np.random.default_rng(0).normal(scale=0.05, size=V.shape)
    with caplog.at_level(logging.WARNING, logger="usdgarment.flatten.abf"):
        UV, info = abf(V, F, max_iterations=15, return_info=True)
    assert caplog.records
    assert np.all(signed_areas(F, UV) > 0)
    assert metrics.flipped(F, UV) == 0


def test_one_newton_step_matches_a_dense_kkt_solve():
    from usdgarment.flatten.abf import _constraints, _optimal_angles, _solve_angles

    V, F = _sphere_cap(np.pi / 2, nr=3, nt=7)
    topo = DiskTopology(F, len(V))
    beta, _ = _optimal_angles(corner_angles(V, F), topo, np.radians(1.0))
    alpha, _, _ = _solve_angles(beta, topo, 1, 1e-300)
    # Dense oracle: at alpha = beta with zero multipliers, the KKT system of
    # min sum w (a - b)^2 s.t. C(a) = 0 linearised at beta.
    m3 = 3 * len(F)
    w = 1 / beta**2
    eps = 1e-7
    c0 = np.concatenate(_constraints(beta, topo))
    J = np.stack(
        [(np.concatenate(_constraints(beta + eps * e, topo)) - c0) / eps for e in np.eye(m3)], 1
    )
    K = np.block([[np.diag(2 * w), J.T], [J, np.zeros((len(J), len(J)))]])
    sol = np.linalg.solve(K, np.concatenate([np.zeros(m3), -c0]))
    np.testing.assert_allclose(alpha - beta, sol[:m3], atol=1e-6)


@pytest.mark.parametrize(
    ("V", "F", "name"),
    [
        (np.eye(3)[:, :2], [[0, 1, 2]], "V"),
        (np.full((3, 3), np.nan), [[0, 1, 2]], "V"),
        (np.eye(3), [[0, 1, 5]], "F"),
        (np.eye(3), [[0, 1, 1]], "F"),
        (np.eye(4)[:, :3], [[0, 1, 2]], "V"),  # an unused vertex
        # closed tetrahedron
        (
            np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]),
            [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
            "F",
        ),
        # two separate triangles
        (np.eye(6, 3) + np.arange(6)[:, None], [[0, 1, 2], [3, 4, 5]], "F"),
        # inconsistent orientation
        (np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]), [[0, 1, 2], [1, 2, 3]], "F"),
    ],
)
def test_bad_panels_raise_value_error_naming_the_argument(V, F, name):
    with pytest.raises(ValueError, match=rf"^{name}\b"):
        abf(V, F)


def test_annulus_is_not_a_disk():
    nu, nv = 12, 2
    t, r = np.meshgrid(np.linspace(0, 2 * np.pi, nu + 1)[:-1], [1.0, 1.5, 2.0], indexing="ij")
    V = np.column_stack(
        [r.ravel() * np.cos(t.ravel()), r.ravel() * np.sin(t.ravel()), np.zeros(t.size)]
    )
    F = _quad_grid(nu, nv)
    F = F % (nu * (nv + 1))  # wrap the last column onto the first: an annulus
    with pytest.raises(ValueError, match="boundary loops|not a disk"):
        abf(V, F)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"max_iterations": -1}, "max_iterations"),
        ({"tolerance": 0.0}, "tolerance"),
        ({"min_angle": 2.0}, "min_angle"),
        ({"direction": [0.0, 0.0, 0.0]}, "direction"),
        ({"direction": [1.0, 0.0]}, "direction"),
    ],
)
def test_bad_options_raise_value_error_naming_the_option(kwargs, name):
    V, F = _sphere_cap(np.pi / 3, nr=2, nt=6)
    with pytest.raises(ValueError, match=rf"^{name}\b"):
        abf(V, F, **kwargs)


# ------------------------------------------------ border-length (seam-true) refinement


def _border_ratio(V, F, UV):
    loop = DiskTopology(F, len(V)).boundary_loop()
    nxt = np.roll(loop, -1)
    return np.linalg.norm(UV[loop] - UV[nxt], axis=1) / np.linalg.norm(V[loop] - V[nxt], axis=1)


def _area_ratio(V, F, UV):
    A3 = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)
    return signed_areas(F, UV).sum() / A3.sum()


@pytest.mark.parametrize("cap", [np.pi / 6, np.pi / 4])
def test_border_lengths_keep_the_border_of_a_curved_panel_true(cap, caplog):
    # A sphere cap cannot be flattened isometrically: ABF++ lets its border drift by
    # several percent; the refinement holds every border edge to its 3D length and
    # lowers the L2 stretch as well. A true border all round encloses less than the cap's
    # area (isoperimetry), so the area cannot be held too: that is said, and the border
    # alone is held.
    V, F = _sphere_cap(cap)
    plain = abf(V, F)
    with caplog.at_level(logging.WARNING, logger="usdgarment.flatten.abf"):
        UV, info = abf(V, F, border_lengths=True, return_info=True)
    assert info.method == "abf++ + border"
    assert "with the 3D area flips" in caplog.text
    assert np.abs(_border_ratio(V, F, plain) - 1).max() > 0.03
    assert np.abs(_border_ratio(V, F, UV) - 1).max() < 0.0015
    assert _area_ratio(V, F, UV) < 0.99
    assert metrics.l2_stretch(V, F, UV) < metrics.l2_stretch(V, F, plain)
    assert np.all(signed_areas(F, UV) > 0)
    np.testing.assert_array_equal(abf(V, F, border_lengths=True), UV)  # deterministic


@pytest.mark.parametrize("cap", [np.pi / 6, np.pi / 4])
def test_sewn_border_and_true_area_together(cap):
    # Half of the cap's border sewn, the other half a free hem: the sewn edges keep their
    # 3D lengths and the piece its 3D area (true size), which holding the whole border
    # cannot give; the free half takes up the difference.
    V, F = _sphere_cap(cap)
    loop = DiskTopology(F, len(V)).boundary_loop()
    nxt = np.roll(loop, -1)
    half = len(loop) // 2
    sewn = np.column_stack([loop[:half], nxt[:half]])
    UV, info = abf(V, F, border_lengths=True, sewn=sewn, return_info=True)
    assert info.method == "abf++ + border + area"
    assert _area_ratio(V, F, UV) == pytest.approx(1.0, abs=1e-9)
    ratio = _border_ratio(V, F, UV)
    assert np.abs(ratio[:half] - 1).max() < 0.0015
    assert ratio[half:].mean() > 1.01  # the hem stretches to hold the area
    held_only, info = abf(V, F, border_lengths=True, sewn=sewn, true_area=False, return_info=True)
    assert info.method == "abf++ + border"
    assert _area_ratio(V, F, held_only) < 0.995  # what true_area corrects
    assert np.all(signed_areas(F, UV) > 0)
    # A sewn list with edges reversed or interior pairs in it holds the same edges.
    inner = F[:3, :2]
    again = abf(V, F, border_lengths=True, sewn=np.concatenate([sewn[:, ::-1], inner]))
    np.testing.assert_allclose(again, UV, atol=1e-9)


def test_true_area_with_a_free_border_is_a_uniform_scale():
    # No sewn edge: the refinement is plain ARAP at the 3D area, so on a cap it differs from
    # ABF++ rescaled to the 3D area only by ARAP's lower stretch; the area is exact.
    V, F = _sphere_cap(np.pi / 4)
    UV = abf(V, F, border_lengths=True, sewn=np.zeros((0, 2), np.int64))
    assert _area_ratio(V, F, UV) == pytest.approx(1.0, abs=1e-9)
    assert metrics.l2_stretch(V, F, UV) < metrics.l2_stretch(V, F, abf(V, F))


def test_true_size_of_a_layout_holds_the_seams_and_the_area():
    # From ABF++'s layout (area-normalised, border drifting by several percent): the sewn
    # half keeps its 3D lengths within 0.05 %, the area is the 3D area, nothing flips,
    # the result is placed like abf's (centred, the direction along +y) and repeatable.
    V, F = _sphere_cap(np.pi / 4)
    loop = DiskTopology(F, len(V)).boundary_loop()
    nxt = np.roll(loop, -1)
    half = len(loop) // 2
    sewn = np.column_stack([loop[:half], nxt[:half]])
    start = abf(V, F)
    assert np.abs(_border_ratio(V, F, start)[:half] - 1).max() > 0.02
    UV = true_size(V, F, start, sewn=sewn, direction=[1.0, 0.0, 0.0])
    assert np.abs(_border_ratio(V, F, UV)[:half] - 1).max() < 5e-4
    assert _area_ratio(V, F, UV) == pytest.approx(1.0, abs=1e-9)
    assert np.all(signed_areas(F, UV) > 0)
    A2 = signed_areas(F, UV)
    np.testing.assert_allclose((A2[:, None] * UV[F].mean(1)).sum(0) / A2.sum(), 0, atol=1e-9)
    along_x = UV[np.argmax(V[:, 0])] - UV[np.argmin(V[:, 0])]
    assert along_x[1] > 0.9 * np.linalg.norm(along_x)
    np.testing.assert_array_equal(true_size(V, F, start, sewn=sewn, direction=[1.0, 0, 0]), UV)


def test_true_size_refuses_a_flipped_layout():
    V, F = _sphere_cap(np.pi / 4)
    UV = abf(V, F)
    UV[:, 0] *= -1.0
    with pytest.raises(ValueError, match="UV flips"):
        true_size(V, F, UV)
    with pytest.raises(ValueError, match="UV must be"):
        true_size(V, F, UV[:-1])


def test_bad_sewn_raises_value_error():
    V, F = _sphere_cap(np.pi / 4)
    with pytest.raises(ValueError, match="sewn"):
        abf(V, F, border_lengths=True, sewn=np.array([[0, len(V)]]))
    with pytest.raises(ValueError, match="sewn"):
        abf(V, F, border_lengths=True, sewn=np.array([0.0, 1.0]))


def test_border_lengths_leave_a_developable_panel_isometric():
    radius, arc, height = 5.0, 2.0, 7.0
    p, z = np.meshgrid(np.linspace(0, arc, 11), np.linspace(0, height, 7), indexing="ij")
    V = np.column_stack([radius * np.cos(p.ravel()), radius * np.sin(p.ravel()), z.ravel()])
    F = _quad_grid(10, 6)
    UV = abf(V, F, direction=[0.0, 0.0, 1.0], border_lengths=True)
    np.testing.assert_allclose(_edge_lengths(UV, F), _edge_lengths(V, F), rtol=1e-6)
    np.testing.assert_allclose(UV[1] - UV[0], [0.0, height / 6], atol=1e-6)


# ------------------------------------------------ solves (labelling, reused factorisation)


def test_shuffled_vertices_give_the_same_pattern():
    # The solves are put in a fill-reducing order of their own, so the vertex labelling
    # changes neither the pattern (beyond round-off) nor the work.
    V, F = _sphere_cap(np.pi / 2, nr=20, nt=40)
    V = V * [1.0, 0.7, 1.0]  # no symmetry: the placement is well defined
    p = np.random.default_rng(3).permutation(len(V))
    inv = np.empty_like(p)
    inv[p] = np.arange(len(p))
    UV, info = abf(V, F, return_info=True)
    UVs, infos = abf(V[p], inv[F], return_info=True)
    assert infos.iterations == info.iterations and infos.converged
    np.testing.assert_allclose(infos.angles, info.angles, atol=1e-10)
    np.testing.assert_allclose(_edge_lengths(UVs, inv[F]), _edge_lengths(UV, F), rtol=1e-8)


def test_conjugate_gradients_with_a_nearby_factorisation():
    import scipy.sparse as sp

    from usdgarment.flatten._solve import SPDSolver
    from usdgarment.flatten.abf import _pcg

    rng = np.random.default_rng(0)
    n = 200
    B = sp.random(n, n, density=0.02, random_state=1)
    A = (B @ B.T + sp.identity(n) * 2.0).tocsr()
    b = rng.normal(size=n)
    x = np.linalg.solve(A.toarray(), b)
    near = SPDSolver(A * 1.05 + sp.diags(rng.uniform(0, 0.05, n)))
    got = _pcg(lambda v: A @ v, b, near.solve, np.zeros(n))
    np.testing.assert_allclose(got, x, atol=1e-9 * np.abs(x).max())
    assert _pcg(lambda v: A @ v, b, near.solve, np.zeros(n), max_iterations=1) is None
    np.testing.assert_allclose(SPDSolver(A).solve(b), x, rtol=1e-10)
