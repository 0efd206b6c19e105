"""Frames of the approved garment spread over Dask workers (``bake --workers`` /
``bake --scheduler``).

The frame range is cut into chunks of consecutive pose time codes; each chunk is one
Dask task (:func:`bake_chunk`) that poses its frames and writes them atomically into the
shared output folder. A worker process reads the recorded garment once
(:func:`usdgarment.approved.load_garment`, kept for the next chunks of the same garment);
for a raw input stage the garment is made once here and sent to every worker instead.
A worker that dies mid-chunk (killed, out of memory, its machine gone) loses no frame:
the scheduler runs its chunk again elsewhere, a frame is either whole or absent, and
the temporary files of the dead attempt are removed at the end. Every frame is the
same bytes as a one-process bake: a frame depends on its pose alone.
"""

from __future__ import annotations

import logging
import math
import os
import re
import threading
import uuid
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from usdgarment.approved import ApprovedGarment, load_garment
from usdgarment.errors import InputError
from usdgarment.progress import Progress

log = logging.getLogger(__name__)

NANNY_ENVIRON = "distributed.nanny.pre-spawn-environ"

# How long a bake waits for a scheduler to answer, and for a first worker to join it.
CONNECT_TIMEOUT_S = 10.0
WORKER_TIMEOUT_S = 30.0
# Chunks per worker when --chunk is not given: small enough to balance, few enough that
# the per-task overhead stays small against posing the frames (docs/farm.md, Figures).
CHUNKS_PER_WORKER = 4

_ADDRESS = re.compile(r"^(tcp|tls|ws|wss)://(\[[0-9a-fA-F:]+\]|[^:/\s]+):(\d{1,5})$")

# The garment a worker process has read, by (dressing layer, mtime, size); posing one is
# not thread-safe, so a worker with several threads bakes one chunk at a time.
_LOADED: dict[tuple, object] = {}
_LOCK = threading.Lock()


def chunks_of(frames: Sequence[float], chunk: int) -> list[tuple[float, float]]:
    """Consecutive runs of ``chunk`` of the (sorted) frame times, as (first, last).

    Example
    -------
    >>> chunks_of([1, 2, 3, 4, 5], 2)
    [(1.0, 2.0), (3.0, 4.0), (5.0, 5.0)]
    """
    if chunk < 1:
        raise InputError(f"--chunk must be at least 1, got {chunk}")
    t = [float(x) for x in frames]
    return [(t[i], t[min(i + chunk, len(t)) - 1]) for i in range(0, len(t), chunk)]


def bake_chunk(source, first: float, last: float, outdir: str) -> list[str]:
    """One Dask task: bake the pose time codes in ``first``-``last`` of ``source`` (the
    path of a recorded garment, or an :class:`usdgarment.approved.ApprovedGarment`) into
    ``outdir``; the files written.

    Examples
    --------
    >>> import tempfile
    >>> import usdgarment as ug
    >>> from usdgarment.approved import garment_of_input
    >>> garment = garment_of_input(ug.example("bra"), iterations=2)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     files = bake_chunk(garment, 3, 4, tmp)
    ...     names = [Path(f).name for f in files]
    >>> names
    ['folds.0003.usdc', 'folds.0004.usdc']
    """
    with _LOCK:
        if isinstance(source, ApprovedGarment):
            garment = source
        else:
            path = Path(source)
            st = path.stat()
            key = (str(path), st.st_mtime_ns, st.st_size)
            garment = _LOADED.get(key)
            if garment is None:
                _LOADED.clear()
                garment = _LOADED[key] = load_garment(path)
        indices = garment.frame_indices((first, last))
        return [str(p) for p in garment.bake(indices, Path(outdir))]


def bake_on_dask(
    source,
    frames: Sequence[float],
    outdir: Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    chunk: int | None = None,
    progress: Progress | None = None,
) -> list[Path]:
    """Bake ``frames`` (pose time codes, sorted) of ``source`` into ``outdir`` on Dask.

    Parameters
    ----------
    source : the recorded garment's dressing layer (a path every worker can read: a
        shared file system for a cluster), or an ``ApprovedGarment`` (sent to workers).
    frames : the time codes to bake.
    outdir : folder of the frames (made; shared by the workers).
    workers : an embedded ``LocalCluster`` of this many worker processes (one thread
        each; None with no ``scheduler``: the cores).
    scheduler : address of a running scheduler (``tcp://HOST:8786``, started with
        ``dask scheduler``, workers with ``dask worker``); its workers are used.
    chunk : frames per task (default: about 4 tasks per worker).

    Returns
    -------
    The frame files, in frame order.

    Raises
    ------
    InputError
        A malformed or unreachable scheduler address, a scheduler no worker joins, or
        ``workers`` below 1.

    Examples
    --------
    Two frames on a local cluster of one worker process, the same bytes as baked in
    this process:

    >>> import tempfile
    >>> import usdgarment as ug
    >>> from usdgarment.approved import garment_of_input
    >>> garment = garment_of_input(ug.example("bra"), iterations=2)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     files = bake_on_dask(garment, [3.0, 4.0], Path(tmp) / "dask", workers=1)
    ...     here = garment.bake([3, 4], Path(tmp) / "here")
    ...     same = [a.read_bytes() == b.read_bytes() for a, b in zip(files, here)]
    >>> [f.name for f in files], same
    (['folds.0003.usdc', 'folds.0004.usdc'], [True, True])
    """
    progress = progress or Progress(quiet=True)
    outdir = Path(outdir).resolve()
    outdir.mkdir(parents=True, exist_ok=True)
    import distributed  # noqa: F401  (sets up Dask's loggers, whose levels we lower)

    # Dask's own log (every worker started and stopped) under our progress lines: only
    # its errors.
    loggers = [logging.getLogger("distributed")] + [
        logging.getLogger(name)
        for name in list(logging.root.manager.loggerDict)
        if name.startswith("distributed.")
    ]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.ERROR)
    try:
        return _bake_on_dask(source, frames, outdir, workers, scheduler, chunk, progress)
    finally:
        for lg, level in zip(loggers, levels, strict=True):
            lg.setLevel(level)


def _bake_on_dask(source, frames, outdir, workers, scheduler, chunk, progress):
    import dask
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is not None:
        address = scheduler_address(scheduler)
        try:
            client = Client(address, timeout=f"{CONNECT_TIMEOUT_S}s")
        except (OSError, TimeoutError) as error:
            raise InputError(
                f"cannot reach the Dask scheduler at {address} ({type(error).__name__}: "
                f"{error}); start one with `dask scheduler` and workers with `dask worker "
                f"{address}`, or use --workers N for a local cluster"
            ) from None
    else:
        n = (os.cpu_count() or 1) if workers is None else int(workers)
        if n < 1:
            raise InputError(f"--workers must be at least 1, got {n}")
        with (
            progress.stage("dask", f"local cluster of {n} worker processes"),
            dask.config.set({NANNY_ENVIRON: local_worker_environ()}),
        ):
            cluster = LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
                # No dashboard, and the scheduler's health server on a free local port
                # (not 8787, which two bakes at once would both want).
                scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
            )
            client = Client(cluster)
    try:
        if cluster is None:
            try:
                client.wait_for_workers(1, timeout=WORKER_TIMEOUT_S)
            except TimeoutError:
                raise InputError(
                    f"no Dask worker joined the scheduler at {address} in "
                    f"{WORKER_TIMEOUT_S:g} s; start some with `dask worker {address}`"
                ) from None
        n_workers = max(1, len(client.scheduler_info(n_workers=-1).get("workers", {})))
        size = chunk or max(1, math.ceil(len(frames) / (CHUNKS_PER_WORKER * n_workers)))
        chunks = chunks_of(frames, size)
        if isinstance(source, str | Path):
            task_source = str(Path(source).resolve())
        else:
            task_source = client.scatter(source, broadcast=True, hash=False)
        token = uuid.uuid4().hex[:8]
        futures = [
            client.submit(
                bake_chunk,
                task_source,
                a,
                b,
                str(outdir),
                key=f"usdgarment-bake-{token}-{a:g}-{b:g}",
                retries=2,
                pure=False,
            )
            for a, b in chunks
        ]
        progress.say(
            f"bake: {len(frames)} frames in {len(chunks)} chunks of {size} on "
            f"{n_workers} Dask workers"
        )
        written: list[Path] = []
        for done, future in enumerate(as_completed(futures), start=1):
            paths = future.result()
            written += [Path(p) for p in paths]
            a, b = chunks[futures.index(future)]
            progress.say(f"bake: frames {a:g}-{b:g} done ({done}/{len(chunks)} chunks)")
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    remove_stale_temporaries(outdir, frames)
    return sorted(written, key=lambda p: p.name)


def local_worker_environ() -> dict:
    """The environment Dask's nanny gives the local cluster's worker processes: Dask's own
    (``OMP_NUM_THREADS=1`` and the like: one single-threaded process per core) without
    ``MALLOC_TRIM_THRESHOLD_``, which turns off glibc's adaptive mmap threshold, so that
    every array over 128 KB the posing makes is mapped and faulted in afresh, which slows
    the posing down (figures in docs/farm.md).

    Examples
    --------
    >>> "MALLOC_TRIM_THRESHOLD_" in local_worker_environ()
    False
    """
    import dask
    import distributed  # noqa: F401  (defines Dask's distributed config)

    environ = dict(dask.config.get(NANNY_ENVIRON, default={}) or {})
    environ.pop("MALLOC_TRIM_THRESHOLD_", None)
    return environ


def scheduler_address(text: str) -> str:
    """``tcp://HOST:PORT`` from ``HOST:PORT`` or an address with its protocol;
    InputError for anything else."""
    text = text.strip()
    address = text if "://" in text else f"tcp://{text}"
    m = _ADDRESS.match(address)
    if not m or not 0 < int(m.group(3)) < 65536:
        raise InputError(
            f"--scheduler must look like tcp://HOST:PORT (the address `dask scheduler` "
            f"prints, port 8786 by default), got {text!r}"
        )
    return address


def remove_stale_temporaries(outdir: Path, frames: Sequence[float]) -> list[Path]:
    """Remove what an attempt killed mid-write left of ``frames`` in ``outdir``: the
    temporary files (``.folds.0003.*.usdc``) beside frames that are now complete."""
    from usdgarment.usd.clips import FRAME_FILE

    removed = []
    for t in np.asarray(frames, dtype=np.float64):
        final = Path(outdir) / FRAME_FILE.format(int(round(float(t))))
        if not final.is_file():
            continue
        for tmp in final.parent.glob(f".{final.stem}.*{final.suffix}"):
            tmp.unlink(missing_ok=True)
            removed.append(tmp)
    if removed:
        log.info("removed %d temporary files of interrupted attempts", len(removed))
    return removed
