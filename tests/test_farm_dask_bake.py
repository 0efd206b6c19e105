"""usdgarment.farm.dask_bake: frames spread over Dask workers are the bytes of a
one-process bake, also when a worker is killed mid-run; a real ``dask scheduler`` and two
``dask worker`` processes on 127.0.0.1 (bounded timeouts, always torn down)."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import usdgarment.farm.dask_bake as dask_bake
from usdgarment.bake import bake
from usdgarment.errors import InputError
from usdgarment.farm import chunks_of
from usdgarment.farm.dask_bake import remove_stale_temporaries, scheduler_address

REPO = Path(__file__).resolve().parents[1]
FRAMES = (0, 9)  # the mannequin's ten poses


def _dask(command: str) -> list[str]:
    """``dask scheduler`` / ``dask worker`` of this Python's environment."""
    script = Path(sys.executable).parent / "dask"
    if script.is_file():
        return [str(script), command]
    return [sys.executable, "-m", f"distributed.cli.dask_{command}"]


def _frames_bytes(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.glob("folds.*.usdc"))}


@pytest.fixture(scope="module")
def one_process(pantleg_outdir, tmp_path_factory):
    """The frames of a one-process bake (the reference bytes)."""
    out = tmp_path_factory.mktemp("one_process")
    bake(pantleg_outdir / "scene.usda", out, FRAMES, quiet=True)
    return _frames_bytes(out)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A scheduler and two single-threaded workers without nannies (a killed worker stays
    dead), as subprocesses; yields (address, {worker address: Popen})."""
    from distributed import Client

    folder = tmp_path_factory.mktemp("dask")
    scheduler_file = folder / "scheduler.json"
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
    }
    procs = []
    try:
        procs.append(
            subprocess.Popen(
                _dask("scheduler")
                + ["--host", "127.0.0.1", "--port", "0", "--no-dashboard"]
                + ["--scheduler-file", str(scheduler_file)],
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        deadline = time.monotonic() + 60
        while not scheduler_file.is_file() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert scheduler_file.is_file(), "dask scheduler did not start in 60 s"
        address = json.loads(scheduler_file.read_text())["address"]
        for i in range(2):
            procs.append(
                subprocess.Popen(
                    _dask("worker")
                    + [address, "--nthreads", "1", "--no-nanny", "--no-dashboard"]
                    + ["--name", f"w{i}", "--host", "127.0.0.1"],
                    env=env,
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )
            )
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
            pids = client.run(os.getpid)
        by_pid = {p.pid: p for p in procs[1:]}
        yield address, {addr: by_pid[pid] for addr, pid in pids.items()}
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=20)


def test_chunks_of_and_addresses():
    assert chunks_of([0, 1, 2, 3, 4], 2) == [(0, 1), (2, 3), (4, 4)]
    assert chunks_of([5], 24) == [(5, 5)]
    with pytest.raises(InputError, match="--chunk must be at least 1"):
        chunks_of([1], 0)
    assert scheduler_address("127.0.0.1:8786") == "tcp://127.0.0.1:8786"
    assert scheduler_address("tcp://farm-01:8786") == "tcp://farm-01:8786"
    for bad in ("farm-01", "tcp://farm-01", "http://x:1", "tcp://x:99999", "tcp://a b:1"):
        with pytest.raises(InputError, match="tcp://HOST:PORT"):
            scheduler_address(bad)


def test_stale_temporaries_of_complete_frames_are_removed(tmp_path):
    (tmp_path / "folds.0003.usdc").write_bytes(b"frame")
    dead = tmp_path / ".folds.0003.abc123.usdc"
    dead.write_bytes(b"half")
    other = tmp_path / ".folds.0004.abc123.usdc"  # frame 4 not complete: maybe in flight
    other.write_bytes(b"half")
    assert remove_stale_temporaries(tmp_path, [3.0, 4.0]) == [dead]
    assert not dead.exists() and other.exists()


def test_unreachable_scheduler_is_an_input_error(pantleg_outdir, tmp_path, monkeypatch):
    import socket

    monkeypatch.setattr(dask_bake, "CONNECT_TIMEOUT_S", 1.0)
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(
        InputError, match=f"cannot reach the Dask scheduler at tcp://127.0.0.1:{port}"
    ):
        bake(
            pantleg_outdir / "scene.usda",
            tmp_path / "frames",
            FRAMES,
            quiet=True,
            scheduler=f"127.0.0.1:{port}",
        )
    assert not list((tmp_path / "frames").glob("folds.*"))


@pytest.mark.slow
def test_local_cluster_gives_the_bytes_of_one_process(pantleg_outdir, one_process, tmp_path):
    out = tmp_path / "frames"
    written = bake(pantleg_outdir / "scene.usda", out, FRAMES, quiet=True, workers=2, chunk=3)
    assert [p.name for p in written] == sorted(one_process)
    assert _frames_bytes(out) == one_process
    assert sorted(p.name for p in out.iterdir()) == sorted(one_process)  # nothing else


@pytest.mark.slow
def test_scheduler_with_a_worker_killed_mid_bake(pantleg_outdir, one_process, cluster, tmp_path):
    """A bake on the real cluster gives the one-process bytes; a second bake, with one
    worker SIGKILLed while it holds a chunk, still completes with every frame whole and
    the same bytes (Dask runs the lost chunk again on the other worker)."""
    from distributed import Client

    address, workers = cluster
    out = tmp_path / "first"
    bake(pantleg_outdir / "scene.usda", out, FRAMES, quiet=True, scheduler=address, chunk=2)
    assert _frames_bytes(out) == one_process

    out = tmp_path / "killed"
    result: dict = {}

    def run():
        try:
            result["written"] = bake(
                pantleg_outdir / "scene.usda", out, FRAMES, quiet=True, scheduler=address, chunk=1
            )
        except BaseException as error:  # reported below
            result["error"] = error

    thread = threading.Thread(target=run)
    killed = None
    with Client(address, timeout="30s") as client:
        thread.start()
        deadline = time.monotonic() + 60
        while killed is None and time.monotonic() < deadline and thread.is_alive():
            busy = [w for w, tasks in client.processing().items() if tasks]
            if busy:
                killed = busy[0]
                workers[killed].send_signal(signal.SIGKILL)
                workers[killed].wait(timeout=20)
            else:
                time.sleep(0.005)
    thread.join(timeout=120)
    assert not thread.is_alive(), "the bake did not finish in 120 s after the kill"
    assert killed is not None, "no worker was seen holding a chunk"
    assert "error" not in result, result.get("error")
    assert _frames_bytes(out) == one_process
    assert sorted(p.name for p in out.iterdir()) == sorted(one_process)  # no partial files


@pytest.mark.slow
def test_a_raw_input_is_processed_once_and_sent_to_the_workers(
    pantleg_outdir, one_process, tmp_path, caplog
):
    """``bake INPUT --workers``: the garment is made once, in the client, and scattered to
    the workers; the frames are the bytes of the processed scene's bake."""
    import logging

    import usdgarment.pipeline

    runs = []
    real_run = usdgarment.pipeline.run

    def counting_run(*args, **kwargs):
        runs.append(args)
        return real_run(*args, **kwargs)

    source = pantleg_outdir.parent / "input" / "pantleg.usda"  # what the scene was made of
    out = tmp_path / "frames"
    with pytest.MonkeyPatch.context() as m, caplog.at_level(logging.WARNING, "usdgarment"):
        m.setattr(usdgarment.pipeline, "run", counting_run)
        bake(source, out, FRAMES, quiet=True, workers=2, chunk=2)
    assert len(runs) == 1
    assert "processing it first" in caplog.text
    assert _frames_bytes(out) == one_process
