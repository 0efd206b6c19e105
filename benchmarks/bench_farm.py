"""Farm bakes of the approved garment (``usdgarment bake --workers`` / ``--scheduler``).

The pant leg example with its mannequin's ten poses resampled into a 48-frame shot (a
copy of the input whose SkelAnimation is overridden with UsdSkel's interpolation at 48
evenly spaced times; the rest mesh, hence the recorded garment, is the same) is
processed once; then its frames are baked:

- ``one_process_fps``: frames per second of a bake in this process (the garment loaded);
- ``load_s``: reading the recorded garment (mannequin, distance field from the cache,
  ``dressing.usdc``), what each worker process pays once;
- ``cluster_start_s``: starting an embedded ``LocalCluster`` of 2 worker processes (with
  the environment ``bake --workers`` gives them);
- ``workers1_cold_fps``, ``workers2_cold_fps``: frames per second on a just started
  local cluster of 1 and 2 single-threaded worker processes, chunks of 4 (from the
  connection to the last frame written): each worker's first chunk imports usdgarment
  and reads the garment (``load_s``), which dominates a short shot;
- ``workers1_warm_fps``, ``workers2_warm_fps``: the same bake again on those workers
  (the garment kept in each worker process): the farm's steady rate;
- ``..._bytes_equal``: 1 when every frame is the bytes of the one-process bake;
- ``task_overhead_ms``: what a task costs beyond its frames, on 1 warm worker: (time
  with 48 chunks of 1 - time with 4 chunks of 12) / 44, each the best of three
  interleaved runs;
- ``noop_task_ms``: the mean round trip of a task that does nothing (scheduler and
  transport alone).

On the development machine (2 cores shared with other work) two workers cannot reach
twice the rate of one, and the figures are noisy: compare within one run.

    python benchmarks/run.py --only farm
"""

import tempfile
import time
from pathlib import Path

import numpy as np

N_FRAMES = 48


def _long_shot(folder: Path) -> Path:
    """A copy of the pant leg input whose animation has N_FRAMES frames (0..N-1)."""
    from pxr import Usd, UsdSkel, Vt

    from usdgarment import resource_dir

    src = resource_dir("examples") / "pantleg" / "pantleg.usda"
    rig = (resource_dir("rigs") / "makehuman.usda").resolve()
    path = folder / "pantleg_long.usda"
    path.write_text(src.read_text().replace("@../../rigs/makehuman.usda@", f"@{rig.as_posix()}@"))
    stage = Usd.Stage.Open(str(path))
    anim = next(UsdSkel.Animation(p) for p in stage.Traverse() if p.IsA(UsdSkel.Animation))
    attrs = [anim.GetTranslationsAttr(), anim.GetRotationsAttr(), anim.GetScalesAttr()]
    times = attrs[1].GetTimeSamples()
    lo, hi = times[0], times[-1]
    values = {
        a.GetName(): [a.Get(lo + (hi - lo) * k / (N_FRAMES - 1)) for k in range(N_FRAMES)]
        for a in attrs
        if a.GetTimeSamples()
    }
    for a in attrs:
        if a.GetName() in values:
            a.Clear()
            for k, v in enumerate(values[a.GetName()]):
                a.Set(v, float(k))
    anim.GetPrim().SetCustomDataByKey(
        "poseNames", Vt.StringArray([f"f{k}" for k in range(N_FRAMES)])
    )
    stage.GetRootLayer().Save()
    return path


def bench_farm():
    import dask
    from distributed import Client, LocalCluster

    import usdgarment  # noqa: F401
    from usdgarment.approved import load_garment
    from usdgarment.farm import bake_on_dask
    from usdgarment.farm.dask_bake import NANNY_ENVIRON, local_worker_environ
    from usdgarment.pipeline import process

    out = {"frames": N_FRAMES}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        source = _long_shot(tmp)
        outdir = tmp / "out"
        process(source, outdir, quiet=True)
        dressing = outdir / "dressing.usdc"

        t0 = time.perf_counter()
        garment = load_garment(dressing)
        out["load_s"] = time.perf_counter() - t0
        indices = garment.frame_indices((0, N_FRAMES - 1))
        assert len(indices) == N_FRAMES
        t0 = time.perf_counter()
        garment.bake(indices, tmp / "one")
        out["one_process_fps"] = N_FRAMES / (time.perf_counter() - t0)
        frames = garment.times[indices]
        reference = {p.name: p.read_bytes() for p in (tmp / "one").iterdir()}

        for n in (1, 2):
            t0 = time.perf_counter()
            with dask.config.set({NANNY_ENVIRON: local_worker_environ()}):  # as bake's
                cluster = LocalCluster(
                    n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None
                )
            client = Client(cluster)
            if n == 2:
                out["cluster_start_s"] = time.perf_counter() - t0
            try:
                address = cluster.scheduler_address
                for run in ("cold", "warm"):
                    t0 = time.perf_counter()
                    folder = tmp / f"w{n}{run}"
                    bake_on_dask(dressing, frames, folder, scheduler=address, chunk=4)
                    fps = N_FRAMES / (time.perf_counter() - t0)
                    out[f"workers{n}_{run}_fps"] = fps
                    got = {p.name: p.read_bytes() for p in folder.iterdir()}
                    out[f"workers{n}_{run}_bytes_equal"] = int(got == reference)
                if n == 1:  # the worker has the garment loaded now
                    spans = {1: [], 12: []}
                    for _ in range(3):  # interleaved, best of three: the load varies
                        for size in (1, 12):
                            t0 = time.perf_counter()
                            bake_on_dask(
                                dressing, frames, tmp / f"c{size}", scheduler=address, chunk=size
                            )
                            spans[size].append(time.perf_counter() - t0)
                    spans = {k: min(v) for k, v in spans.items()}
                    tasks = (N_FRAMES, N_FRAMES // 12)
                    out["task_overhead_ms"] = 1e3 * (spans[1] - spans[12]) / (tasks[0] - tasks[1])
                    lat = []
                    for _ in range(50):
                        t0 = time.perf_counter()
                        client.submit(int, 0, pure=False).result()
                        lat.append(time.perf_counter() - t0)
                    out["noop_task_ms"] = 1e3 * float(np.mean(lat))
            finally:
                client.close()
                cluster.close()
    return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in out.items()}


BENCHMARKS = {"farm": bench_farm}
