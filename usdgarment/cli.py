"""The ``usdgarment`` command line: process, inspect, mannequin, folds-demo.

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
        help="input stage, or the scene.usda of a process run (default: bundled skirt)",
    )
    p.add_argument("--frames", required=True, help="time code range, e.g. 1-24")
    p.add_argument("-o", "--output", type=Path, required=True, help="folder of frames")
    p.add_argument("--iterations", type=int, default=None)
    p.add_argument("--fabric", default=None)
    p.add_argument("--sketch", default=None)
    p.add_argument("-q", "--quiet", action="store_true")
    _folds_arguments(p)

    p = sub.add_parser("assemble", help="join baked frames into value clips (folds.usda)")
    p.add_argument("folder", type=Path, help="folder written by bake")
    p.add_argument("-o", "--output", type=Path, default=None, help="default FOLDER/folds.usda")
    p.add_argument("-q", "--quiet", action="store_true")

    sub.add_parser("fabrics", help="list the fabric library")
    return parser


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
    from usdgarment.output import FOLDS_OPTIONS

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
        from usdgarment.pipeline import process

        process(
            args.input,
            args.output,
            iterations=args.iterations,
            fabric=args.fabric,
            sketch=args.sketch,
            quiet=args.quiet,
            folds=_folds_options(args),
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
        from usdgarment.folds import folds_demo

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
        )
        return 0
    if args.command == "assemble":
        from usdgarment.bake import assemble

        assemble(args.folder, args.output, quiet=args.quiet)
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
