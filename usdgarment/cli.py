"""The ``usdgarment`` command line: process, inspect, mannequin, folds-demo, bake, assemble,
opencue, template, export-svg, import-svg, edit, fabrics.

Exit status: 0 done; 2 bad input (one message naming the file and the prim path at
fault); 1 an internal error; 141 (128 + SIGPIPE, silently) when the reader of stdout
closes the pipe early.
"""

import argparse
import logging
import os
import signal
import sys
from pathlib import Path

from usdgarment.errors import InputError

log = logging.getLogger("usdgarment")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="usdgarment",
        description="Sketched garments on a skinned USD mannequin: developable panels, "
        "sewing patterns and posed procedural folds (Decaudin et al. 2006).",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("process", help="sketch -> developable garment -> patterns -> folds")
    p.add_argument(
        "input",
        nargs="?",
        type=Path,
        help="stage with a skinned mannequin and a GarmentSketch (default: the bundled skirt)",
    )
    p.add_argument("-o", "--output", type=Path, default=Path("out"), help="output folder")
    p.add_argument("--iterations", type=int, default=None, help="developability iterations")
    p.add_argument("--fabric", default=None, help="fabric name (see usdgarment fabrics)")
    p.add_argument("--sketch", default=None, help="name or path of the GarmentSketch to use")
    p.add_argument(
        "--joint-map",
        type=Path,
        default=None,
        metavar="FILE.json",
        help="the limbs' joints, overriding the skeleton's structure: {\"head\": J, "
        '"upperarm_l": J, "upperarm_r": J, "thigh_l": J, "thigh_r": J} (any subset)',
    )
    p.add_argument(
        "--body",
        type=Path,
        default=None,
        metavar="OTHER.usda",
        help="dress this body instead: the sketch is graded from the input's body to it",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    _folds_arguments(p)
    g = p.add_argument_group("pattern files")
    g.add_argument(
        "--pieces",
        choices=("pairs", "fold", "all"),
        default=None,
        help="pairs: mirror partners are one piece 'cut 2 (mirror)' (default); fold: also "
        "symmetric panels as their half, cut on the fold; all: one piece per panel",
    )
    g.add_argument("--hem", type=float, default=None, metavar="CM", help="hem allowance (3)")
    g.add_argument(
        "--paper", choices=("a4", "letter"), default=None, help="sheets of the PDF (a4)"
    )
    g.add_argument(
        "--roll",
        type=float,
        default=None,
        metavar="CM",
        help="print the PDF as one long page for a plotter roll CM wide (e.g. 150)",
    )

    p = sub.add_parser("inspect", help="what a stage holds: body, joints, poses, sketches")
    p.add_argument("input", type=Path)

    p = sub.add_parser(
        "mannequin", help="a skinned mannequin made to measure (MakeHuman shape targets)"
    )
    p.add_argument("--height", type=float, required=True, metavar="CM", help="standing height")
    p.add_argument(
        "--chest", type=float, required=True, metavar="CM", help="chest girth at the armpits"
    )
    p.add_argument(
        "--waist", type=float, required=True, metavar="CM", help="girth at the natural waist"
    )
    p.add_argument(
        "--hips", type=float, required=True, metavar="CM", help="hip girth at the buttocks"
    )
    p.add_argument("--sex", choices=("female", "male"), default="female")
    p.add_argument("-o", "--output", type=Path, required=True, help="the body .usda to write")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")

    p = sub.add_parser("folds-demo", help="buckling-mesh cylinders of Fig. 6 and Fig. 9")
    p.add_argument("-o", "--output", type=Path, default=Path("folds-demo"))
    p.add_argument("-q", "--quiet", action="store_true")

    p = sub.add_parser("bake", help="bake the folds of a frame range into per-frame layers")
    p.add_argument(
        "input",
        nargs="?",
        type=Path,
        help="the scene.usda (or OUTDIR) of a process run, whose recorded garment is "
        "posed; or an input stage, processed first (default: the bundled skirt)",
    )
    p.add_argument("--frames", required=True, help="time code range, e.g. 1-24")
    p.add_argument("-o", "--output", type=Path, required=True, help="folder of frames")
    p.add_argument("--iterations", type=int, default=None)
    p.add_argument("--fabric", default=None)
    p.add_argument("--sketch", default=None)
    p.add_argument("-q", "--quiet", action="store_true")
    farm = p.add_mutually_exclusive_group()
    farm.add_argument(
        "--workers",
        type=int,
        nargs="?",
        const="cores",
        default=None,
        metavar="N",
        help="spread chunks of frames over a local Dask cluster of N worker processes "
        "(N left out: the cores)",
    )
    farm.add_argument(
        "--scheduler",
        default=None,
        metavar="tcp://HOST:PORT",
        help="spread chunks of frames over the workers of a running Dask scheduler",
    )
    p.add_argument(
        "--chunk", type=int, default=None, metavar="K", help="frames per Dask task (auto)"
    )
    _folds_arguments(p)

    p = sub.add_parser("assemble", help="join baked frames into value clips (folds.usda)")
    p.add_argument("folder", type=Path, help="folder written by bake")
    p.add_argument("-o", "--output", type=Path, default=None, help="default FOLDER/folds.usda")
    p.add_argument("--frames", default=None, help="range that must all be there, e.g. 1-24")
    p.add_argument("-q", "--quiet", action="store_true")

    p = sub.add_parser(
        "opencue", help="write an OpenCue job that bakes a processed scene (bake, assemble)"
    )
    p.add_argument("scene", type=Path, help="the scene.usda (or OUTDIR) of a process run")
    p.add_argument("--frames", required=True, help="frame range, e.g. 1-240")
    p.add_argument("--chunk", type=int, default=24, metavar="K", help="frames per task (24)")
    p.add_argument("-o", "--output", type=Path, required=True, help="job file (job.xml)")
    p.add_argument(
        "--frames-dir", type=Path, default=None, help="the frames' folder (OUTDIR/frames)"
    )
    p.add_argument(
        "--command",
        dest="command_prefix",
        default="usdgarment",
        help="how render nodes run usdgarment (default: usdgarment)",
    )
    p.add_argument("--name", default=None, help="job name (usdgarment-bake-<OUTDIR>)")
    p.add_argument("--show", default=None)
    p.add_argument("--shot", default=None)
    p.add_argument("--submit", action="store_true", help="launch it on the configured Cuebot")
    p.add_argument("-q", "--quiet", action="store_true")

    sub.add_parser("fabrics", help="list the fabric library")
    _drawing_parsers(sub)
    return parser


def _drawing_parsers(sub) -> None:
    """template, export-svg, import-svg and edit: drawing a garment without code."""
    p = sub.add_parser("template", help="SVG and PNG sheets of the mannequin to draw over")
    p.add_argument("input", type=Path, help="stage with the skinned mannequin")
    p.add_argument("-o", "--output", type=Path, required=True, help="output folder")
    p.add_argument("-q", "--quiet", action="store_true")

    p = sub.add_parser("export-svg", help="a stage's GarmentSketch as an SVG drawing sheet")
    p.add_argument("input", type=Path, help="stage with a GarmentSketch")
    p.add_argument("-o", "--output", type=Path, required=True, help="the SVG to write")
    p.add_argument("--sketch", default=None, help="name or path of the GarmentSketch")
    p.add_argument("-q", "--quiet", action="store_true")

    p = sub.add_parser("import-svg", help="an SVG drawing sheet to a GarmentSketch stage")
    p.add_argument("input", type=Path, help="the SVG drawing")
    p.add_argument(
        "--body",
        type=Path,
        default=None,
        help="stage of the mannequin the drawing is over; the output references it "
        "(without --body, OUTPUT must be an existing stage: its sketch is replaced)",
    )
    p.add_argument("-o", "--output", type=Path, required=True, help="the stage to write")
    p.add_argument("--name", default=None, help="the garment's name (default: the SVG's)")
    p.add_argument("--fabric", default=None)
    p.add_argument("--iterations", type=int, default=None)
    p.add_argument("--wrap", choices=("both", "front"), default=None)
    p.add_argument("--offset", type=float, default=None, metavar="CM")
    p.add_argument("--edge-length", type=float, default=None, metavar="CM")
    p.add_argument(
        "--tolerance", type=float, default=0.05, metavar="CM", help="curve flattening (0.05)"
    )
    p.add_argument("-q", "--quiet", action="store_true")

    p = sub.add_parser("edit", help="draw the sketch of a stage in the browser (a local page)")
    p.add_argument("input", type=Path, help="stage to edit (its sketch is saved into it)")
    p.add_argument("--port", type=int, default=8765, help="port (8765; 0: any free one)")
    p.add_argument("--host", default="127.0.0.1", help="address to bind (127.0.0.1)")
    p.add_argument("--sketch", default=None, help="name of the GarmentSketch to edit")
    p.add_argument("-q", "--quiet", action="store_true")


def _run_drawing(args: argparse.Namespace) -> int:
    if args.command == "template":
        from usdgarment.sketch_files import write_template

        for path in write_template(args.input, args.output):
            if not args.quiet:
                print(path, file=sys.stderr)
        return 0
    if args.command == "export-svg":
        from usdgarment.sketch_files import export_svg

        path = export_svg(args.input, args.output, sketch=args.sketch)
        if not args.quiet:
            print(path, file=sys.stderr)
        return 0
    if args.command == "import-svg":
        from usdgarment.sketch_files import import_svg

        given = {
            "fabric": args.fabric,
            "iterations": args.iterations,
            "wrap": args.wrap,
            "offset": args.offset,
            "edgeLength": args.edge_length,
        }
        path = import_svg(
            args.input,
            args.output,
            body=args.body,
            name=args.name,
            settings={k: v for k, v in given.items() if v is not None},
            tolerance_cm=args.tolerance,
        )
        if not args.quiet:
            print(path, file=sys.stderr)
        return 0
    from usdgarment.editor import serve

    serve(args.input, host=args.host, port=args.port, sketch=args.sketch, quiet=args.quiet)
    return 0


def _folds_arguments(p: argparse.ArgumentParser) -> None:
    """The posed folds' options (usdgarment.dress.Dressing), shared by process and bake."""
    g = p.add_argument_group("folds (Sec. 6.2)")
    g.add_argument(
        "--gravity",
        type=float,
        default=None,
        metavar="G",
        help="0-1: loose parts pulled towards the body's axis by G times their gap (0)",
    )
    g.add_argument(
        "--sleeve-push",
        type=float,
        default=None,
        metavar="CM",
        help="cuffs slid up the arm by CM, compressing the sleeves into diamonds (0)",
    )
    g.add_argument(
        "--bend-spread",
        type=float,
        default=None,
        metavar="CM",
        help="length over which a limb's bend is spread along sleeves and legs (6)",
    )
    g.add_argument(
        "--exact-pass",
        choices=("auto", "always", "never"),
        default=None,
        help="exact winding-number collision pass per pose (auto: where the body "
        "intersects itself)",
    )


def _folds_options(args: argparse.Namespace) -> dict:
    from usdgarment.products import FOLDS_OPTIONS

    return {name: getattr(args, name) for name in FOLDS_OPTIONS if getattr(args, name) is not None}


def _joint_map(path: Path | None) -> dict | None:
    """The ``--joint-map`` file's joint map (InputError naming the file when bad)."""
    if path is None:
        return None
    from usdgarment.body.skeleton import parse_joint_map

    try:
        return parse_joint_map(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as error:
        raise InputError(f"--joint-map: {error}", file=str(path)) from None


def _run(args: argparse.Namespace) -> int:
    if args.command == "process":
        from usdgarment.api import process

        process(
            args.input,
            args.output,
            iterations=args.iterations,
            fabric=args.fabric,
            sketch=args.sketch,
            quiet=args.quiet,
            folds=_folds_options(args),
            patterns={
                k: getattr(args, k)
                for k in ("pieces", "hem", "paper", "roll")
                if getattr(args, k) is not None
            },
            joint_map=_joint_map(args.joint_map),
            body=args.body,
        )
        return 0
    if args.command == "inspect":
        from usdgarment.usd.inspect import describe_stage

        print(describe_stage(args.input))
        return 0
    if args.command == "mannequin":
        from usdgarment.progress import Progress
        from usdgarment.usd.write_body import make_mannequin_stage

        progress = Progress(quiet=args.quiet)
        with progress.stage("mannequin", f"fitting to {args.height:g} cm"):
            make_mannequin_stage(
                args.output,
                height=args.height,
                chest=args.chest,
                waist=args.waist,
                hips=args.hips,
                sex=args.sex,
                progress=progress,
            )
        progress.say(f"wrote {args.output}")
        return 0
    if args.command == "folds-demo":
        from usdgarment.usd.folds_demo import folds_demo

        for path in folds_demo(args.output):
            if not args.quiet:
                print(path, file=sys.stderr)
        return 0
    if args.command == "bake":
        from usdgarment.bake import bake, parse_frames

        bake(
            args.input,
            args.output,
            parse_frames(args.frames),
            iterations=args.iterations,
            fabric=args.fabric,
            sketch=args.sketch,
            quiet=args.quiet,
            folds=_folds_options(args),
            workers=(os.cpu_count() or 1) if args.workers == "cores" else args.workers,
            scheduler=args.scheduler,
            chunk=args.chunk,
        )
        return 0
    if args.command == "assemble":
        from usdgarment.bake import assemble, parse_frames

        frames = parse_frames(args.frames) if args.frames else None
        assemble(args.folder, args.output, quiet=args.quiet, frames=frames)
        return 0
    if args.command == "opencue":
        from usdgarment.bake import parse_frames
        from usdgarment.farm import opencue_job
        from usdgarment.progress import Progress

        opencue_job(
            args.scene,
            parse_frames(args.frames),
            args.chunk,
            args.output,
            frames_dir=args.frames_dir,
            command=args.command_prefix,
            name=args.name,
            show=args.show,
            shot=args.shot,
            submit=args.submit,
            progress=Progress(quiet=args.quiet),
        )
        return 0
    if args.command == "fabrics":
        from usdgarment.folds import fabric, fabric_names

        for name in fabric_names():
            fab = fabric(name)
            print(
                f"{fab.name:12s} R0={fab.R0:g} cm  n0={fab.n0}  lambda={fab.lam:.4f}  "
                f"{fab.description}"
            )
        return 0
    if args.command in ("template", "export-svg", "import-svg", "edit"):
        return _run_drawing(args)
    raise AssertionError(args.command)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``usdgarment`` console script."""
    args = _parser().parse_args(argv)
    logging.basicConfig(
        level=logging.WARNING if getattr(args, "quiet", False) else logging.INFO,
        format="%(message)s",
        stream=sys.stderr,
    )
    try:
        status = _run(args)
        sys.stdout.flush()
        return status
    except BrokenPipeError:
        # The reader closed the pipe (`usdgarment inspect X | head`): stop quietly, as Unix
        # tools do on SIGPIPE. stdout goes to /dev/null so that the flush at exit is silent.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
        return 128 + signal.SIGPIPE
    except InputError as error:
        print(f"usdgarment: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except Exception as error:  # an internal error: say so, with the traceback in the log
        log.debug("internal error", exc_info=True)
        print(f"usdgarment: internal error: {type(error).__name__}: {error}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
