"""Worker threads for array work that runs without the GIL (numpy, scipy, LAPACK).

Used where a stage splits element-wise work into blocks (the result is the same bit for
bit however it is split) or overlaps independent steps. ``THREADS`` is the machine's core
count, at most 8; the pool has ``THREADS - 1`` workers, the caller's thread being the
other one.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import TypeVar

import numpy as np

THREADS = max(1, min(os.cpu_count() or 1, 8))
_POOL: ThreadPoolExecutor | None = None
_PREFIX = "usdgarment-worker"

T = TypeVar("T")


def pool() -> ThreadPoolExecutor:
    """The shared pool (made on first use)."""
    global _POOL
    if _POOL is None:
        _POOL = ThreadPoolExecutor(max(1, THREADS - 1), thread_name_prefix=_PREFIX)
    return _POOL


def _in_worker() -> bool:
    return threading.current_thread().name.startswith(_PREFIX)


def submit(fn: Callable[..., T], *args) -> Future:
    """``pool().submit(fn, *args)``; from a pool worker (which must not wait on the pool)
    ``fn`` runs at once and the future is returned done."""
    if not _in_worker():
        return pool().submit(fn, *args)
    job: Future = Future()
    try:
        job.set_result(fn(*args))
    except BaseException as error:  # handed to the caller through the future
        job.set_exception(error)
    return job


def split_rows(fn: Callable[[int, int], T], n: int, min_rows: int) -> list[T]:
    """``[fn(a, b) for (a, b) in blocks]`` over up to ``THREADS`` blocks of ``range(n)``,
    each at least ``min_rows`` long, the first block on the calling thread (one block
    when called from a pool worker, which must not wait on the pool)."""
    parts = 1 if _in_worker() else max(1, min(THREADS, n // max(min_rows, 1)))
    cuts = np.linspace(0, n, parts + 1).astype(np.int64)
    jobs = [pool().submit(fn, int(a), int(b)) for a, b in zip(cuts[1:-1], cuts[2:], strict=True)]
    return [fn(0, int(cuts[1]))] + [j.result() for j in jobs]
