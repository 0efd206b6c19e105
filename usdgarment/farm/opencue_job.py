"""An OpenCue job that bakes the approved garment (``usdgarment opencue``).

Written with the Academy Software Foundation's own library, ``opencue-pyoutline``: an
outline of two layers, serialised as the OpenCue job specification (XML) without a
Cuebot, or launched where one is configured (``--submit``):

- ``bake``: a Shell layer over the frame range in chunks of K frames; each task runs
  ``usdgarment bake SCENE --frames #FRAME_START#-#FRAME_END# -o FRAMES -q`` (the render
  node substitutes the chunk's first and last frame), posing the garment recorded in the
  scene's OUTDIR (never sketch, develop or flatten);
- ``assemble``: one frame, depending on the whole bake layer, that joins the frames into
  value clips (``usdgarment assemble FRAMES --frames A-B -q``: FRAMES/folds.usda), and
  fails when a frame of the range is missing.
"""

from __future__ import annotations

import logging
import re
import shlex
import shutil
import tempfile
from pathlib import Path

from usdgarment._files import replacing
from usdgarment.approved import load_garment, recorded_dressing
from usdgarment.errors import InputError
from usdgarment.progress import Progress

BAKE_LAYER = "bake"
ASSEMBLE_LAYER = "assemble"


def opencue_job(
    scene: Path,
    frames: tuple[float, float],
    chunk: int,
    out: Path,
    *,
    frames_dir: Path | None = None,
    command: str = "usdgarment",
    name: str | None = None,
    show: str | None = None,
    shot: str | None = None,
    submit: bool = False,
    progress: Progress | None = None,
) -> Path:
    """Write the OpenCue job specification that bakes ``frames`` of ``scene`` to ``out``.

    Parameters
    ----------
    scene : a ``process`` output (its ``scene.usda``, ``garment.usda`` or OUTDIR).
    frames : whole frames (first, last); every one must be a pose time code of the
        mannequin (what ``assemble`` needs for one shot).
    chunk : frames per bake task (OpenCue's chunk size).
    out : the job file (XML) to write.
    frames_dir : the frames' folder, seen the same from every render node (default
        ``OUTDIR/frames``).
    command : how render nodes run usdgarment (``usdgarment``, a path to it, or
        ``python -m usdgarment.cli``).
    name, show, shot : the job's name (default ``usdgarment-bake-<OUTDIR name>``), show
        and shot (default: pyoutline's configuration).
    submit : also launch the job on the configured Cuebot.

    Raises
    ------
    InputError
        No recorded garment at ``scene``, frames that are not the mannequin's time codes,
        a chunk below 1, or (``submit``) no Cuebot reachable.

    Examples
    --------
    The job of frames 0-3 of a processed garment in chunks of 2: a bake layer whose
    tasks the render nodes give their chunk's range, and an assemble layer:

    >>> import tempfile
    >>> import usdgarment as ug
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = ug.process(ug.example("bra"), Path(tmp) / "out", iterations=2, quiet=True)
    ...     job = opencue_job(Path(tmp) / "out" / "scene.usda", (0, 3), 2, Path(tmp) / "job.xml")
    ...     spec = job.read_text()
    >>> spec.startswith("<?xml"), spec.count("<layer "), "#FRAME_START#-#FRAME_END#" in spec
    (True, 2, True)
    >>> "assemble" in spec and "<chunk>2</chunk>" in spec
    True
    """
    progress = progress or Progress(quiet=True)
    scene = Path(scene)
    recorded = recorded_dressing(scene)
    if recorded is None:
        raise InputError(
            "an input stage: a farm bakes an approved garment; run usdgarment process "
            "INPUT -o OUTDIR first and give OUTDIR/scene.usda",
            file=str(scene),
        )
    if chunk < 1:
        raise InputError(f"--chunk must be at least 1, got {chunk}")
    first, last = frames
    if first != int(first) or last != int(last):
        raise InputError(f"--frames {first:g}-{last:g}: an OpenCue range is whole frames")
    first, last = int(first), int(last)
    garment = load_garment(recorded, progress=progress)
    times = {float(t) for t in garment.times}
    missing = [f for f in range(first, last + 1) if float(f) not in times]
    if missing:
        body = garment.dressing.body
        raise InputError(
            f"frames {_short(missing)} of {first}-{last} are not pose time codes of the "
            f"mannequin (it has {_short(sorted(times))}); give a range inside them",
            file=body.file,
            prim=body.skeleton_prim,
        )
    outdir = recorded.parent.resolve()
    frames_dir = Path(frames_dir).resolve() if frames_dir else outdir / "frames"
    scene_path = scene.resolve()
    q = shlex.quote
    bake_cmd = (
        f"{command} bake {q(str(scene_path))} --frames #FRAME_START#-#FRAME_END# "
        f"-o {q(str(frames_dir))} -q"
    )
    assemble_cmd = f"{command} assemble {q(str(frames_dir))} --frames {first}-{last} -q"
    job_name = name or _job_name(f"usdgarment-bake-{outdir.name}")

    # pyoutline's INFO lines (each layer added, the session folder) under our progress.
    outline_log = logging.getLogger("outline")
    level = outline_log.level
    outline_log.setLevel(logging.WARNING)

    import outline
    import outline.cuerun
    from outline.modules.shell import Shell, ShellCommand

    session = tempfile.mkdtemp(prefix="usdgarment-outline-")
    saved = outline.config.get("outline", "session_dir")
    outline.config.set("outline", "session_dir", session)
    try:
        kwargs = {k: v for k, v in (("show", show), ("shot", shot)) if v}
        ol = outline.Outline(job_name, **kwargs)
        bake_layer = Shell(BAKE_LAYER, command=bake_cmd, range=f"{first}-{last}", chunk=chunk)
        assemble_layer = ShellCommand(ASSEMBLE_LAYER, command=assemble_cmd)
        assemble_layer.depend_all(bake_layer)
        ol.add_layer(bake_layer)
        ol.add_layer(assemble_layer)
        launcher = outline.cuerun.OutlineLauncher(ol, range=f"{first}-{last}")
        spec = launcher.serialize(use_pycuerun=False)
        out = Path(out)
        out.parent.mkdir(parents=True, exist_ok=True)
        with replacing(out, f".{out.stem}.", out.suffix or ".xml") as tmp:
            tmp.write_text(spec + "\n")
        progress.say(
            f"wrote {out}: {BAKE_LAYER} {first}-{last} in chunks of {chunk}, then {ASSEMBLE_LAYER}"
        )
        if submit:
            try:
                jobs = launcher.launch(use_pycuerun=False)
            except Exception as error:  # grpc / Cuebot errors of every kind
                raise InputError(
                    f"the job could not be submitted ({type(error).__name__}: {error}); "
                    "set CUEBOT_HOSTS (or opencue's config) to a running Cuebot",
                    file=str(out),
                ) from None
            progress.say(f"submitted {', '.join(j.name() for j in jobs)}")
    finally:
        outline.config.set("outline", "session_dir", saved)
        shutil.rmtree(session, ignore_errors=True)
        outline_log.setLevel(level)
    return out


def _job_name(text: str) -> str:
    """OpenCue job names: letters, digits, ``-``, ``_`` and ``.``."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text)


def _short(frames) -> str:
    """``[1, 2, 3, 7]`` -> ``1-3, 7``."""
    out, run = [], []
    for f in [int(x) for x in frames]:
        if run and f == run[-1] + 1:
            run.append(f)
            continue
        if run:
            out.append(f"{run[0]}-{run[-1]}" if len(run) > 1 else f"{run[0]}")
        run = [f]
    if run:
        out.append(f"{run[0]}-{run[-1]}" if len(run) > 1 else f"{run[0]}")
    return ", ".join(out)
