"""The seams of the fold mesh: the fall-off of a seam's pull into its panel."""

import numpy as np
import pytest

from usdgarment.dress.seams import seam_falloff


def test_falloff_is_the_borders_own_at_the_border_and_fades_inside():
    shapes = [(9, 13), (5, 5)]
    offsets = np.array([0, 9 * 13, 9 * 13 + 25])
    E = seam_falloff(shapes, offsets, 3.0).toarray()
    total = E.sum(axis=1)
    assert np.all(E >= 0.0)
    G = total[: 9 * 13].reshape(9, 13)
    # Border vertices get a full (weighted mean) share, the far interior none.
    assert np.allclose(G[0], 1.0) and np.allclose(G[:, -1], 1.0)
    assert np.allclose(G[3:6, 3:10], 0.0)
    # Fading monotonically with the distance to the border, and only from that panel.
    assert G[0, 6] > G[1, 6] > G[2, 6] > G[3, 6]
    assert np.all(E[: 9 * 13, 9 * 13 :] == 0.0) and np.all(E[9 * 13 :, : 9 * 13] == 0.0)
    # A uniform border displacement moves the interior by the fall-off alone.
    D = np.zeros((len(E), 3))
    D[np.flatnonzero(total > 0.999), 2] = 1.0
    out = E @ D
    assert np.all(out[:, 2] <= 1.0 + 1e-12) and out[6 * 13 + 1, 2] > 0.4


def test_falloff_refuses_a_reach_that_is_not_positive():
    with pytest.raises(ValueError, match="reach"):
        seam_falloff([(3, 3)], np.array([0, 9]), 0.0)
