"""The shirt's collisions (steps 4-6 of Dressing.pose, step 5's ``release`` on) as a
continuous function of the pose.

Between the bundled walk_1 and walk_2 poses a swinging forearm passes through the
shirt's side seam: the push out of the forearm once turned over there (the cloth jumped
by the forearm's thickness). Poses along the way are the two poses' skinning matrices
blended linearly (the posed body points are then blended alike, exactly: linear blend
skinning is linear in the matrices).
"""

import dataclasses

import numpy as np
import pytest

from usdgarment._resources import resource_dir

SHIRT = resource_dir("examples") / "shirt" / "shirt.usda"

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not SHIRT.exists(), reason="shirt example not built"),
]


def _sweep(body, a, b, n):
    """The body with n + 1 poses evenly from pose a to pose b."""
    t = np.linspace(0.0, 1.0, n + 1)
    M = np.einsum("t,jrc->tjrc", 1 - t, body.skinning_transforms[a]) + np.einsum(
        "t,jrc->tjrc", t, body.skinning_transforms[b]
    )
    P = np.einsum("t,vc->tvc", 1 - t, body.posed_points[a]) + np.einsum(
        "t,vc->tvc", t, body.posed_points[b]
    )
    names = tuple(f"s{i}" for i in range(n + 1))
    return dataclasses.replace(
        body, skinning_transforms=M, posed_points=P, times=t, pose_names=names
    )


@pytest.fixture(scope="module")
def walk_sweep():
    from usdgarment.pipeline import run
    from usdgarment.products import dressing_of, patterns_of

    result = run(SHIRT)
    patterns, _ = patterns_of(result)
    names = list(result.body.pose_names)
    body = _sweep(result.body, names.index("walk_1"), names.index("walk_2"), 64)
    dr = dressing_of(dataclasses.replace(result, body=body), patterns, None, release=0.95)
    pushes = np.stack([dr.pose(k) - dr.uncollided(k) for k in range(dr.n_poses)])
    return body, pushes, dr


def _largest_step(X):
    return float(np.linalg.norm(np.diff(X, axis=0), axis=2).max())


def test_the_push_out_moves_no_faster_than_the_body(walk_sweep):
    """The collision displacement of every fold vertex (posed folds minus the folds before
    collisions) changes between neighbouring poses by at most a small multiple of the
    largest step of the body itself (the release falls off with slope
    ``collisions.SLOPE`` in the depth): no snap as the forearm passes the cloth. Without
    the release it jumps 6.5 cm while the body moves 0.7 cm; with it 1.2 cm is left,
    where the closest side of the body turns over inside the forearm's overlap with the
    torso."""
    body, pushes, _ = walk_sweep
    body_step = _largest_step(body.posed_points)
    step = _largest_step(pushes)
    assert step < 2.5 * body_step + 0.05, (step, body_step)


def test_sweep_frames_do_not_depend_on_the_order(walk_sweep):
    """Posed in reverse order by another Dressing (a farm worker's), every frame of the
    sweep is the same bit for bit as posed in order."""
    import pickle

    dr, pushes = walk_sweep[2], walk_sweep[1]
    other = pickle.loads(pickle.dumps(dr))
    for k in range(dr.n_poses - 1, -1, -7):
        np.testing.assert_array_equal(other.pose(k) - other.uncollided(k), pushes[k])
