"""Tests of the developability / deviation trade-off plot (develop/tradeoff_plot.py)."""

import pytest
from develop_meshes import cylinder_mesh

from usdgarment.develop import (
    approximate_with_history,
)


def test_plot_tradeoff_writes_png(tmp_path):
    pytest.importorskip("matplotlib")
    from usdgarment.develop import plot_tradeoff

    V, F = cylinder_mesh(nu=10, nv=8, bump=0.05)

    def add_stretch(iteration, X, stats):
        stats["l2_stretch"] = 1.0 + stats["angle_defect_rms"]

    _, hist = approximate_with_history(V, F, iterations=2, callback=add_stretch)
    assert all("l2_stretch" in h for h in hist)
    out = plot_tradeoff(hist, tmp_path / "tradeoff.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="lacks"):
        plot_tradeoff([{"iteration": 0}], tmp_path / "bad.png")
    with pytest.raises(ValueError, match="empty"):
        plot_tradeoff([], tmp_path / "bad.png")
