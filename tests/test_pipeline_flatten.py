"""Tests for the flattening stages of usdgarment.pipeline (panels on threads)."""

import numpy as np
import pytest

from usdgarment import pipeline
from usdgarment.errors import InputError
from usdgarment.sketch import GarmentMesh


def _cap(nr, nt, cap, radius, shift):
    r = np.concatenate([[0.0], np.repeat(np.arange(1, nr + 1) / nr, nt)])
    t = np.concatenate([[0.0], np.tile(2 * np.pi * np.arange(nt) / nt, nr)])
    j = np.arange(nt)
    F = [np.column_stack([np.zeros(nt, np.int64), 1 + j, 1 + (j + 1) % nt])]
    for i in range(1, nr):
        a, b = 1 + (i - 1) * nt + j, 1 + (i - 1) * nt + (j + 1) % nt
        c, d = 1 + i * nt + j, 1 + i * nt + (j + 1) % nt
        F += [np.column_stack([a, c, d]), np.column_stack([a, d, b])]
    th = r * cap
    s = np.sin(th)
    V = radius * np.column_stack([s * np.cos(t), 0.8 * s * np.sin(t), np.cos(th)])
    return V + shift, np.concatenate(F).astype(np.int64)


def _garment(sizes):
    Vs, Fs, panel, n = [], [], [], 0
    for p, (nr, nt) in enumerate(sizes):
        V, F = _cap(nr, nt, 0.6 + 0.1 * p, 10.0 + p, [30.0 * p, 0.0, 0.0])
        Vs.append(V)
        Fs.append(F + n)
        panel.append(np.full(len(F), p, np.int64))
        n += len(V)
    names = tuple(f"panel_{p}" for p in range(len(sizes)))
    return GarmentMesh(np.concatenate(Vs), np.concatenate(Fs), np.concatenate(panel), names)


def test_balanced_groups_take_every_panel_once_and_share_the_faces():
    sizes = [2534, 2522, 517, 569, 517, 569, 40]
    for parts in (1, 2, 3, 8):
        groups = pipeline._balanced_groups(sizes, parts)
        assert sorted(i for g in groups for i in g) == list(range(len(sizes)))
        assert len(groups) <= parts
        loads = [sum(sizes[i] for i in g) for g in groups]
        # Greedy largest-first: no group exceeds another by more than the largest item.
        assert max(loads) - min(loads) <= max(sizes)
    assert pipeline._balanced_groups([], 2) == []


def test_panels_on_threads_give_the_sequential_patterns_bit_for_bit(monkeypatch):
    garment = _garment([(10, 24), (14, 30), (6, 16), (8, 20)])
    grains = [np.array([0.0, 1.0, 0.0])] * 4
    monkeypatch.setattr(pipeline, "THREADS", 3)
    got = pipeline.flatten_panels(garment, grains, true_size=True)
    assert [r.name for r in got] == list(garment.panel_names)
    for p, r in enumerate(got):
        alone = pipeline._flatten_panel(garment, grains, p, True)
        assert np.array_equal(r.UV, alone.UV)
        assert (r.stretch, r.shear) == (alone.stretch, alone.shear)


def test_the_first_panel_that_fails_raises_in_panel_order(monkeypatch):
    garment = _garment([(6, 16), (6, 16), (6, 16)])
    # Panels 1 and 2 flattened onto a line: zero area, each a ValueError in abf.
    V = garment.V.copy()
    for p in (1, 2):
        used = np.unique(garment.F[garment.panel == p])
        V[used, 1:] = 0.0
    garment = garment.with_points(V)
    monkeypatch.setattr(pipeline, "THREADS", 2)
    with pytest.raises(InputError, match="panel 'panel_1'"):
        pipeline.flatten_panels(garment, [np.array([0.0, 1.0, 0.0])] * 3, true_size=False)
