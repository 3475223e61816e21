"""``loopkin`` command line: plan, solve, replay, demo.

Every expected failure (bad input, unreachable path, existing output) is printed as one line on stderr and the
process exits with status 2; no traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

from loopkin.errors import LoopkinError
from loopkin.trajectory import LoopTrajectory, plan_loop

#: The paper's example (Table 1, §3).
PAPER_B = (0.5, 0.5, 1.0)
PAPER_M = (0.54, 0.53, 1.0)
PAPER_E = (0.54, 0.5, 1.0)
PAPER_DELTA = 0.02  # [m]
PAPER_VMAX = 0.25  # [m/s]
DEFAULT_DT = 0.001  # [s]

EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line on stderr and exit status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def _point(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not three numbers; expected X,Y,Z in metres") from None
    if len(values) != 3:
        raise argparse.ArgumentTypeError(f"{text!r} has {len(values)} values; expected three numbers X,Y,Z in metres")
    return values[0], values[1], values[2]


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def _plan_options() -> _Parser:
    """The options every command that plans a path shares (``parents=`` of each sub-parser)."""
    options = _Parser(add_help=False)
    group = options.add_argument_group("plan (defaults: the paper's example, Table 1)")
    group.add_argument("--B", type=_point, default=PAPER_B, metavar="X,Y,Z", help="start point B [m]")
    group.add_argument("--M", type=_point, default=PAPER_M, metavar="X,Y,Z", help="corner point M [m]")
    group.add_argument("--E", type=_point, default=PAPER_E, metavar="X,Y,Z", help="end point E [m]")
    size = group.add_mutually_exclusive_group()
    size.add_argument(
        "--delta", type=_number, metavar="D", help=f"distance M to loop centre O1 [m] (default {PAPER_DELTA})"
    )
    size.add_argument("--radius", type=_number, metavar="R", help="loop radius [m], instead of --delta")
    group.add_argument("--vmax", type=_number, default=PAPER_VMAX, metavar="V", help="loop speed v_max [m/s]")
    group.add_argument("--dt", type=_number, default=DEFAULT_DT, metavar="DT", help="sample period [s]")
    return options


def plan_from_args(args: argparse.Namespace) -> LoopTrajectory:
    """Plan the trajectory the plan options describe."""
    delta = PAPER_DELTA if args.delta is None and args.radius is None else args.delta
    return plan_loop(args.B, args.M, args.E, v_max=args.vmax, delta=delta, radius=args.radius)


def _plan_summary(plan: LoopTrajectory) -> str:
    g, tm = plan.geometry, plan.timing

    def vec(p: Any) -> str:
        return "(" + ", ".join(f"{c:.6g}" for c in p) + ")"

    lines = [
        "loop-corner plan",
        f"  B {vec(g.B)}  M {vec(g.M)}  E {vec(g.E)} m",
        f"  O1 {vec(g.O1)}  T1 {vec(g.T1)}  T2 {vec(g.T2)} m",
        f"  R {g.R:.6g} m  delta {g.delta:.6g} m  beta {g.beta:.6g} rad  beta_b {g.beta_b:.6g} rad",
        f"  lengths [m]: BM {g.ds_BM:.6g}  MT1 {g.ds_MT1:.6g}  arc {g.arc:.6g}  T2M {g.ds_T2M:.6g}"
        f"  ME {g.ds_ME:.6g}  total {g.total:.6g}",
        f"  times [s]: t_BM {tm.t_BM:.6g}  t_MT1 {tm.t_MT1:.6g}  t_A {tm.t_A:.6g}  t_T2M {tm.t_T2M:.6g}"
        f"  t_ME {tm.t_ME:.6g}",
        f"  p_BM {tm.p_BM:.6g} m/s^9  p_ME {tm.p_ME:.6g} m/s^9  tau {tm.tau:.6g} s",
        f"  t_e {tm.t_e:.6g} s; passes through M at t_M1 {tm.t_M1:.6g} s and t_M2 {tm.t_M2:.6g} s",
        f"  v_max {plan.v_max:.6g} m/s",
    ]
    return "\n".join(lines)


def _cmd_plan(args: argparse.Namespace) -> int:
    from loopkin.output.files import atomic_write
    from loopkin.output.records import plan_record, write_plan_csv

    plan = plan_from_args(args)
    samples = plan.sample_uniform(args.dt)
    if args.csv is not None:
        atomic_write(args.csv, lambda h: write_plan_csv(h, samples), parameter="csv", overwrite=args.force)
    if args.json:
        print(json.dumps(plan_record(plan)))
    else:
        print(_plan_summary(plan))
        print(f"  {len(samples)} samples at dt {args.dt:g} s" + (f", written to {args.csv}" if args.csv else ""))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="loopkin", description=__doc__.splitlines()[0] if __doc__ else None)
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser, metavar="COMMAND")
    plan_options = _plan_options()

    plan = commands.add_parser("plan", parents=[plan_options], help="plan the loop trajectory (paper §2)")
    plan.add_argument("--json", action="store_true", help="print one JSON object (SI units) on stdout")
    plan.add_argument("--csv", type=Path, metavar="PATH", help="write one row per sample to PATH")
    plan.add_argument("--force", action="store_true", help="overwrite an existing --csv file")
    plan.set_defaults(run=_cmd_plan)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    run: Callable[[argparse.Namespace], int] = args.run
    try:
        return run(args)
    except LoopkinError as error:
        print(f"loopkin {args.command}: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"loopkin {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
