"""``loopkin study tracking``: how loop size affects tracking on arms with elastic joints, swept on Dask."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from loopkin.cli.common import Parsers, budget_from_args, parse_number, parse_whole
from loopkin.errors import InvalidInput
from loopkin.params import PARAMS, parse_swept

#: The default sweep: loop radius 4-24 mm (the paper's is 9 mm), speed 0.15-0.45 m/s (the paper's 0.25),
#: stiffness ×0.25, ×1, ×4 the default drives'.
DEFAULT_RADIUS = "0.004:0.024:6"
DEFAULT_VMAX = "0.15:0.45:4"
DEFAULT_STIFFNESS = "0.25,1,4"


def _positive_values(text: str) -> tuple[float, ...]:
    """A swept option's values (:func:`loopkin.params.parse_swept`: ``a,b,c`` or ``start:stop:count``), each a
    finite number > 0."""
    values = parse_swept(text, "A,B,C or START:STOP:COUNT (COUNT ≥ 2 values from START to STOP) or one number")
    if not all(math.isfinite(v) and v > 0 for v in values):
        raise argparse.ArgumentTypeError(f"{text!r} gives {values}: expected positive finite values")
    return values


def _factors(text: str) -> tuple[float, ...]:
    """Stiffness factors, in the same list syntax as every swept option: each > 0 (inf: rigid), distinct."""
    values = parse_swept(text, "K1,K2,… or START:STOP:COUNT (inf for rigid)")
    if not all(v > 0 and not math.isnan(v) for v in values) or len(set(values)) != len(values):
        raise argparse.ArgumentTypeError(f"{text!r}: expected distinct stiffness factors > 0 (inf for rigid)")
    return values


def _positive_int(text: str) -> int:
    return parse_whole(text, 1, noun="an integer", below=": expected")


def run(args: argparse.Namespace) -> int:
    from loopkin.robots import ARM_NAMES
    from loopkin.study.evaluate import StudySettings
    from loopkin.study.figures import write_figures
    from loopkin.study.folder import check_budget
    from loopkin.study.sweep import grid_points, read_table, run_sweep

    for name, value in (("step", args.step), ("bandwidth", args.bandwidth), ("tolerance", args.tolerance)):
        if not (value > 0 and math.isfinite(value)):
            raise InvalidInput(name, f"{value!r}", "a finite number > 0")
    if args.step > 1e-4:
        raise InvalidInput("step", f"{args.step:g} s", "a largest RK4 step ≤ 1e-4 s (0.1 ms)")
    arms = ARM_NAMES if args.arm == "all" else (args.arm,)
    settings = StudySettings(B=tuple(args.B), M=tuple(args.M), E=tuple(args.E), h_max=args.step, f_c=args.bandwidth)
    budget = budget_from_args(args)
    check_budget(
        arms,
        args.radius,
        args.vmax,
        len(args.stiffness),
        settings,
        workers=args.workers,
        scheduler=args.scheduler,
        budget=budget,
    )  # before the grid is made
    points = grid_points(arms, args.radius, args.vmax, args.stiffness)
    where = f"the cluster at {args.scheduler}" if args.scheduler else "a LocalCluster on this machine"

    def banner(todo: int) -> None:  # once every check passed: an error is never preceded by it
        print(f"{len(points)} simulations on {where}, writing to {args.out}/", file=sys.stderr)

    try:
        result = run_sweep(
            points,
            args.out,
            settings,
            scheduler=args.scheduler,
            workers=args.workers,
            resume=args.resume,
            progress=not args.quiet,
            budget=budget,
            on_start=banner,
        )
    except KeyboardInterrupt:
        kept = len(read_table(args.out))
        print(
            f"loopkin study tracking: interrupted; {kept} of {len(points)} rows kept in {args.out}/ "
            "(rerun with --resume to finish)",
            file=sys.stderr,
        )
        return 130
    files = write_figures(args.out, result.rows, args.tolerance)
    failed = sum(1 for row in result.rows if row["status"] != "ok")
    print((args.out / "summary.md").read_text())
    print(
        f"{result.evaluated} evaluated, {result.skipped} already done, {failed} refused by the pipeline; "
        f"{result.seconds:.1f} s; wrote table.parquet, table.csv and {len(files)} figures/summaries "
        f"to {Path(args.out).resolve()}/"
    )
    return 0


def register(commands: Any, parsers: Parsers) -> None:
    study = commands.add_parser("study", help="studies built on the pipeline (tracking with elastic joints)")
    kinds = study.add_subparsers(dest="study", required=True, metavar="STUDY", parser_class=type(study))
    tracking = kinds.add_parser(
        "tracking",
        help="sweep loop radius × speed × joint stiffness on Dask: tracking error with elastic joints",
        description="Simulate the loop on arms with elastic joints (Spong's model, feedforward + motor PD) over "
        "loop radius × speed × stiffness, on a Dask LocalCluster or an existing cluster (--scheduler).",
    )
    PARAMS["arm"].add_to(tracking, help="arm to sweep (all: the paper's three arms)")
    tracking.add_argument(
        "--radius",
        type=_positive_values,
        default=_positive_values(DEFAULT_RADIUS),
        metavar="A,B,…|A:B:N",
        help=f"loop radii [m]: a list, or N values from A to B (default {DEFAULT_RADIUS})",
    )
    tracking.add_argument(
        "--vmax",
        type=_positive_values,
        default=_positive_values(DEFAULT_VMAX),
        metavar="A,B,…|A:B:N",
        help=f"loop speeds [m/s], as --radius (default {DEFAULT_VMAX})",
    )
    tracking.add_argument(
        "--stiffness",
        type=_factors,
        default=_factors(DEFAULT_STIFFNESS),
        metavar="K1,K2,…|A:B:N",
        help=f"factors on each arm's default drive stiffness, inf = rigid reference (default {DEFAULT_STIFFNESS})",
    )
    for name in ("B", "M", "E"):
        PARAMS[name].add_to(tracking)
    tracking.add_argument(
        "--out",
        type=Path,
        default=Path("loopkin-study"),
        metavar="DIR",
        help="output folder (default ./loopkin-study; new or empty unless --resume)",
    )
    tracking.add_argument(
        "--scheduler", metavar="ADDRESS", help="a running dask scheduler (tcp://host:port); default: a LocalCluster"
    )
    tracking.add_argument(
        "--workers", type=_positive_int, metavar="N", help="LocalCluster worker processes (default: one per core)"
    )
    tracking.add_argument("--resume", action="store_true", help="continue the sweep in --out, skipping done rows")
    tracking.add_argument(
        "--step",
        type=parse_number,
        default=1e-4,
        metavar="H",
        help="largest RK4 step [s] (default 1e-4; smaller where a joint mode needs it)",
    )
    tracking.add_argument(
        "--bandwidth",
        type=parse_number,
        default=20.0,
        metavar="HZ",
        help="motor position loop bandwidth [Hz] (default 20)",
    )
    tracking.add_argument(
        "--tolerance",
        type=parse_number,
        default=5e-5,
        metavar="M",
        help="path-error tolerance of the summary [m] (default 5e-5)",
    )
    tracking.add_argument("--quiet", action="store_true", help="no progress bar")
    PARAMS["max_memory"].add_to(tracking)
    tracking.set_defaults(run=run)
