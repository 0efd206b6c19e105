"""Blocks of rows on worker threads (usdgarment/_threads.py) and the work split with them."""

import numpy as np

import usdgarment._threads as threads


def test_split_rows_covers_the_range_in_order(monkeypatch):
    monkeypatch.setattr(threads, "THREADS", 3)
    blocks = threads.split_rows(lambda a, b: (a, b), 10, 2)
    assert blocks == [(0, 3), (3, 6), (6, 10)]
    assert threads.split_rows(lambda a, b: (a, b), 5, 4) == [(0, 5)]  # too small to split
    assert threads.split_rows(lambda a, b: (a, b), 0, 4) == [(0, 0)]
    # From a worker: one block, no waiting on the pool it runs in.
    job = threads.pool().submit(threads.split_rows, lambda a, b: (a, b), 10, 2)
    assert job.result(timeout=10) == [(0, 10)]


def test_submit_from_a_worker_runs_at_once():
    """A pool worker that submits (Dressing.pose called from one) would wait on itself."""

    def inner():
        first = threads.submit(lambda: 41)
        failing = threads.submit(lambda: 1 / 0)
        return first.result(timeout=1) + 1, type(failing.exception(timeout=1))

    assert threads.pool().submit(inner).result(timeout=10) == (42, ZeroDivisionError)
    assert threads.submit(lambda: 7).result(timeout=10) == 7


def _same_in_1_and_4_threads(monkeypatch, compute):
    monkeypatch.setattr(threads, "THREADS", 1)
    one = compute()
    monkeypatch.setattr(threads, "THREADS", 4)
    many = compute()
    for a, b in zip(one, many, strict=True):
        assert np.array_equal(a, b)


def test_split_work_is_the_same_bit_for_bit(monkeypatch):
    """The closest-point kernel and the Eq. 1 fit give the same arrays in one block or in
    several (what makes the outputs independent of the machine's core count)."""
    import importlib

    from usdgarment.develop._mesh import face_normals, ring_matrix

    D = importlib.import_module("usdgarment.geometry.triangles")
    L = importlib.import_module(
        "usdgarment.develop.local_fit"
    )  # the package re-exports a function of that name

    rng = np.random.default_rng(0)
    V = rng.normal(size=(300, 3)) * 10
    F = rng.integers(0, 300, (500, 3))
    K = D.triangle_constants(V, F)
    P = rng.normal(size=(5000, 3)) * 10
    tri = rng.integers(0, 500, 5000)
    monkeypatch.setattr(D, "_PARALLEL_PAIRS", 1000)
    monkeypatch.setattr(L, "_PARALLEL_ROWS", 100)
    _same_in_1_and_4_threads(monkeypatch, lambda: D.closest_on_triangles(P, tri, K))

    import trimesh

    m = trimesh.creation.icosphere(subdivisions=2, radius=5.0)
    Vs, Fs = np.asarray(m.vertices, float), np.asarray(m.faces, np.int64)
    Vs = Vs * [1.0, 1.3, 0.8]
    panels = np.zeros(len(Fs), np.int64)
    R = ring_matrix(Fs, panels, np.zeros((0, 2), np.int64), len(Vs), 2)
    N = face_normals(Vs, Fs)
    for test in ("energy", "angle"):
        _same_in_1_and_4_threads(monkeypatch, lambda: L.fit_normals(N, R, test))  # noqa: B023
