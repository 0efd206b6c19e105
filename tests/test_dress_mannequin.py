"""End to end on the MakeHuman mannequin: the skirt example dressed and posed (Sec. 6).

Slower (about 15 s): sketch, develop, flatten the bundled skirt, then dress it and check
every pose of the rig's animation independently on the posed body (UsdSkel's points).
"""

import numpy as np
import pytest

from usdgarment._resources import resource_dir

SKIRT = resource_dir("examples") / "skirt" / "skirt.usda"

pytestmark = pytest.mark.skipif(not SKIRT.exists(), reason="skirt example not built")


@pytest.fixture(scope="module")
def dressed():
    from usdgarment.pipeline import run
    from usdgarment.products import dressing_of, patterns_of

    result = run(SKIRT)
    body = result.body
    patterns, _ = patterns_of(result)
    dr = dressing_of(result, patterns, None)
    return body, dr, [dr.pose(k) for k in range(dr.n_poses)]


def test_skirt_is_the_torso_with_front_and_back_rows_shared(dressed):
    body, dr, _ = dressed
    assert [p.name for p in dr.parts] == ["torso"]
    assert dr.parts[0].axis[1] > 0.95
    a, b = dr.grids
    assert a.shape[0] == b.shape[0] and a.closed and b.closed
    np.testing.assert_array_equal(a.b, b.b)


def test_skirt_outside_the_posed_body(dressed):
    """Independent check on UsdSkel's posed points: no fold vertex more than 3 mm inside
    in any pose but the deep squat (knees_bent), where the thighs press the skirt into the
    belly and the body's own skinning interpenetrates; there at most 1 % of the vertices."""
    from usdgarment.dress import penetration

    body, dr, posed = dressed
    for k, V in enumerate(posed):
        count, dmin = penetration(V, body.posed_points[k], body.faces)
        if body.pose_names[k] == "knees_bent":
            assert count < 0.01 * len(V), (body.pose_names[k], count, dmin)
        else:
            assert count == 0, (body.pose_names[k], count, dmin)


def test_folds_change_with_the_pose(dressed):
    """The twist and the walk move the fold vertices relative to the rest pose by more
    than the skinning alone would (folds appear)."""
    body, dr, posed = dressed
    k = list(body.pose_names).index("torso_twist")
    V0, V1 = posed[0], posed[k]
    assert np.linalg.norm(V1 - V0, axis=1).max() > 2.0


def test_twist_pose_shows_twist_folds(dressed):
    """In torso_twist the buckling meshes' twist mode (D_t, Sec. 5.3 step 3) is active over
    much more of the skirt than at rest (where only the push-out's shear triggers it)."""
    body, dr, _ = dressed
    k = list(body.pose_names).index("torso_twist")

    def twist_height(pose):
        C = dr.control_points(pose)
        o = dr.control_offsets
        beta = [m.evaluate_modes(C[o[i] : o[i + 1]]).beta for i, m in enumerate(dr.meshes)]
        return float(np.abs(np.concatenate(beta)).mean())

    assert twist_height(k) > 3 * twist_height(0)


SHIRT = resource_dir("examples") / "shirt" / "shirt.usda"


@pytest.fixture(scope="module")
def shirt_made():
    from usdgarment.pipeline import run
    from usdgarment.products import patterns_of

    if not SHIRT.exists():
        pytest.skip("shirt example not built")
    result = run(SHIRT)
    patterns, _ = patterns_of(result)
    return result, patterns


@pytest.fixture(scope="module")
def shirt(shirt_made):
    from usdgarment.products import dressing_of

    result, patterns = shirt_made
    return result.body, dressing_of(result, patterns, None)


@pytest.mark.slow
def test_shirt_sleeves_get_the_same_control_mesh(shirt):
    """The two sleeves are mirror images: both close round the arm (2 pi R = l), with the
    same diamond count and about the same radius and rows. (Once a sleeve's steep armhole
    joined its two side seams into one, or a top seam curving over the shoulder was not
    steep enough to count as a side, and the sleeve came out open, R doubled.)"""
    _, dr = shirt
    arms = {}
    for g in dr.grids:
        if g.part.startswith("arm"):
            arms.setdefault(g.part, []).append(g)
    assert sorted(arms) == ["arm_l", "arm_r"]
    (l0, *_), (r0, *_) = arms["arm_l"], arms["arm_r"]
    assert all(g.closed for gs in arms.values() for g in gs)
    assert l0.n_around == r0.n_around
    assert abs(l0.radius - r0.radius) < 0.02 * l0.radius
    assert abs(l0.shape[0] - r0.shape[0]) <= 2


@pytest.mark.slow
def test_shirt_torso_does_not_follow_the_hands(shirt):
    """In A-pose the hands and forearms hang beside the hips, nearer to the shirt's sides
    than the hips are; skinned to them, the sides lifted with the arms (up to 50 cm in
    arms_raised). The torso panels take their skin weights from the torso and the shoulder
    caps only: where the body's torso does not move (elbows_bent, arms_raised, t_pose),
    the shirt below its sleeves (the lowest sleeve vertex at rest; the loose underarm
    above it is skinned partly to the upper arm and rises with it) stays within 1 cm of
    its rest place in elbows_bent; with the arms up the cloth pulled by the sleeves
    slides up (step 2b's strain limiting: it does not stretch) as a whole, a few cm and
    evenly, not as flaps; and the sleeves do follow the arms."""
    body, dr = shirt
    names = list(body.pose_names)
    rest = dr.pose(names.index("rest"))
    part = {p: prt.name for prt in dr.parts for p in prt.panels}
    torso = np.zeros(dr.n_vertices, bool)
    for i, pt in enumerate(dr.patterns):
        torso[dr.vertex_offsets[i] : dr.vertex_offsets[i + 1]] = part[pt.panel] == "torso"
    low = torso & (rest[:, 1] < rest[~torso, 1].min())
    assert low.sum() > 1000
    for pose in ("elbows_bent", "arms_raised", "t_pose"):
        V = dr.pose(names.index(pose))
        moved = np.linalg.norm(V - rest, axis=1)
        if pose == "elbows_bent":
            assert moved[low].max() < 1.0, (pose, moved[low].max())
        else:
            dy = V[low, 1] - rest[low, 1]
            assert moved[low].max() < 15.0, (pose, moved[low].max())
            assert dy.min() > -1.0 and np.ptp(dy) < 6.0, (pose, dy.min(), np.ptp(dy))
        assert moved[~torso].max() > 5.0, pose  # the sleeves go with the arms


@pytest.mark.slow
def test_shirt_sleeves_are_sewn_to_the_torso(shirt):
    """Every fold-mesh border vertex of a sleeve whose pattern edge is the armhole seam
    lies on the torso's border at rest (the middle of the armhole, 2.5 cm off the torso's
    border, once stayed loose and left a hole at the armpit)."""
    _, dr = shirt
    V = dr.pose(0)
    torso = [i for i, g in enumerate(dr.grids) if g.part == "torso"]
    names = {dr.patterns[i].name for i in torso}
    lines = [ln for j in torso for ln in dr._border_polylines(j)]
    A = np.concatenate([ln[:-1] for ln in lines])
    B = np.concatenate([ln[1:] for ln in lines])
    checked = 0
    for i, g in enumerate(dr.grids):
        if g.part == "torso":
            continue
        q = np.unique(np.concatenate(dr._border_polylines(i)))
        q = q[np.isin(dr.patterns[i].border_partner(dr.pattern_uv[q]), list(names))]
        X, PA, AB = V[q], V[A], V[B] - V[A]
        t = np.clip(np.einsum("qsk,sk->qs", X[:, None] - PA[None], AB) / (AB * AB).sum(1), 0, 1)
        d = np.linalg.norm(PA[None] + t[..., None] * AB[None] - X[:, None], axis=2).min(axis=1)
        assert d.max() < 1e-6, (g.name, d.max())
        checked += len(q)
    assert checked > 40


@pytest.mark.slow
def test_sleeve_seams_to_other_sleeve_panels_are_not_sewn_to_the_torso(shirt):
    """A sleeve's underarm seam (sewn to the other sleeve panel) lies along the torso's
    side at rest; attached to the torso border it stayed there when the arms rose and the
    sleeve hung from it as a web down the side (arms_raised). Only a border vertex on no
    seam, or on a seam to an earlier panel, follows an earlier panel's border."""
    body, dr = shirt
    names = [pt.name for pt in dr.patterns]
    torso = [i for i, g in enumerate(dr.grids) if g.part == "torso"]
    S = dr._attach_matrix(dr._evaluate(dr._c_rest), 2.0)
    checked = 0
    for i, g in enumerate(dr.grids):
        if g.part == "torso":
            continue
        q = np.unique(np.concatenate(dr._border_polylines(i)))
        partner = dr.patterns[i].border_partner(dr.pattern_uv[q])
        later = q[np.array([p != "" and names.index(p) > i for p in partner], bool)]
        for r in later:  # keeps its own place: one entry, 1, on the diagonal
            row = S.getrow(r)
            assert row.nnz == 1 and row.indices[0] == r and row.data[0] == 1.0
        checked += len(later)
        # and the armhole is still sewn
        sewn = q[np.isin(partner, [names[j] for j in torso])]
        assert all(S.getrow(r).indices[0] != r or S.getrow(r).nnz > 1 for r in sewn)
    assert checked > 40
    names_pose = list(body.pose_names)
    rest = dr.pose(names_pose.index("rest"))
    up = dr.pose(names_pose.index("arms_raised"))
    sleeve = np.zeros(dr.n_vertices, bool)
    for i, g in enumerate(dr.grids):
        sleeve[dr.vertex_offsets[i] : dr.vertex_offsets[i + 1]] = g.part != "torso"
    # no sleeve vertex stays down at the torso's side below the armpit
    armpit = rest[sleeve, 1].min()
    assert np.count_nonzero(up[sleeve, 1] < armpit) == 0


def _diamond_fraction(dr, k):
    """Fraction of the sleeves' refined vertices in the diamond mode (alpha > 0.3)."""
    C = dr.control_points(k)
    hits = total = 0
    for i, m in enumerate(dr.meshes):
        if not dr.grids[i].part.startswith("arm"):
            continue
        alpha = m.evaluate_modes(C[dr.control_offsets[i] : dr.control_offsets[i + 1]]).alpha
        hits += int(np.count_nonzero(alpha > 0.3))
        total += alpha.size
    return hits / total


@pytest.mark.slow
def test_elbow_bend_buckles_the_sleeve_over_several_rows(shirt, shirt_made):
    """bend_spread spreads the elbow's bend along the sleeve: in elbows_bent far more of
    the sleeves goes into the diamond mode than with the nearest body point's weights
    alone (which turn the sleeve about one row), and the rest pose is unchanged."""
    from usdgarment.products import dressing_of

    body, dr = shirt
    result, patterns = shirt_made
    # (seam_blend off too: its averaging over the control graph also spreads the bend)
    plain = dressing_of(result, patterns, None, bend_spread=0.0, seam_blend=0)
    k = list(body.pose_names).index("elbows_bent")
    spread, alone = _diamond_fraction(dr, k), _diamond_fraction(plain, k)
    assert spread > 0.25 and spread > 1.5 * alone, (spread, alone)
    # The rig's rest pose is the bind pose to 2.4e-5 (its matrices), so 1e-4 cm.
    np.testing.assert_allclose(dr.pose(0), plain.pose(0), atol=1e-4)


# Per bundled example: (lowest, highest) panel area / pattern area, the longest fold
# edge over its pattern length and the share of "blades" (fold triangles whose longest
# edge is above 3 times its pattern length) reached in any pose of the rig, with margin:
# regression bounds of what the posing reaches today (docs/dress/README.md), not the
# goals of 0.95-1.05, 1.1 and no blade it is meant to reach. At rest every panel is
# within 5 % of its pattern's area.
_THREADS = {
    "shirt": (0.94, 1.30, 28.0, 0.020),
    "longsleeve": (0.94, 1.21, 42.0, 0.011),
    "skirt": (0.91, 1.08, 7.5, 0.007),
    "skirt_nodarts": (0.91, 1.08, 7.0, 0.002),
    "miniskirt": (0.84, 1.08, 7.0, 0.003),
    "pantleg": (0.95, 1.04, 12.5, 0.009),
    "trouserleg": (0.95, 1.04, 13.0, 0.005),
    "bra": (0.95, 1.05, 8.5, 0.004),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(_THREADS))
def test_cloth_keeps_its_threads_in_every_pose(name):
    """Every panel's fold-mesh area over its pattern area within 0.95-1.05 at rest and
    within the example's bounds in every pose; no fold edge longer than the example's
    bound times its pattern length, and no more blades than its share."""
    from usdgarment.dress import shot_metrics as sm
    from usdgarment.pipeline import run
    from usdgarment.products import dressing_of, patterns_of

    path = resource_dir("examples") / name / f"{name}.usda"
    if not path.exists():
        pytest.skip(f"{name} example not built")
    result = run(path)
    patterns, _ = patterns_of(result)
    dr = dressing_of(result, patterns, None)
    lo, hi, edge, blades = _THREADS[name]
    for k, pose in enumerate(result.body.pose_names):
        V = dr.pose(k)
        a = sm.area_ratios(V, dr.faces, dr.pattern_uv, dr.panel_of_face)
        e = sm.edge_ratios(V, dr.faces, dr.pattern_uv).max(axis=1)
        if pose == "rest":
            assert np.all(np.abs(a - 1.0) < 0.05), (pose, a)
        assert lo <= a.min() and a.max() <= hi, (pose, a)
        assert e.max() <= edge, (pose, e.max())
        assert np.mean(e > 3.0) <= blades, (pose, np.mean(e > 3.0))
