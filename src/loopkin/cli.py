"""``loopkin`` command line: plan, solve, replay, demo.

Every expected failure (bad input, unreachable path, existing output) is printed as one line on stderr and the
process exits with status 2; no traceback.
"""

from __future__ import annotations

import argparse
import json
import os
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
ARM_CHOICES = ("anthropomorphic", "scara", "cartesian", "all")
#: Solving needs at least this many samples on every segment (the joint-limit and finite-difference checks run on
#: samples; a loop shorter than dt would go unseen).
SAMPLES_PER_SEGMENT = 4


class _Parser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line on stderr and exit status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def _numbers(text: str, counts: tuple[int, ...], expected: str) -> tuple[float, ...]:
    """Comma-separated floats, as many as one of ``counts``; else an argparse error naming what was ``expected``."""
    try:
        values = tuple(float(p) for p in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not numbers; expected {expected}") from None
    if len(values) not in counts:
        raise argparse.ArgumentTypeError(f"{text!r} has {len(values)} values; expected {expected}")
    return values


def _point(text: str) -> tuple[float, ...]:
    return _numbers(text, (3,), "three numbers X,Y,Z in metres")


def _base(text: str) -> tuple[float, ...]:
    return _numbers(text, (3, 4), "X,Y,Z or X,Y,Z,YAW (m, rad)")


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


def _arm_options() -> _Parser:
    """The options every command that solves arms shares."""
    options = _Parser(add_help=False)
    group = options.add_argument_group("arms")
    group.add_argument("--arm", choices=ARM_CHOICES, default="all", help="which arm (default: all, side by side)")
    group.add_argument("--branch", metavar="NAME", help="IK branch to keep along the path (default: the paper's)")
    group.add_argument("--base", type=_base, metavar="X,Y,Z[,YAW]", help="base position [m] and turn about z [rad]"
                       " (one arm; default: the arm's default base)")  # fmt: skip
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


def _solve_all(args: argparse.Namespace) -> tuple[LoopTrajectory, list[Any]]:
    """Plan, then solve every arm ``--arm`` names (one, or all three)."""
    from loopkin.errors import InvalidInput
    from loopkin.pipeline import solve_arm
    from loopkin.robots import ARM_NAMES, base_pose, load_arm

    names = list(ARM_NAMES) if args.arm == "all" else [args.arm]
    if args.branch is not None and len(names) > 1:
        raise InvalidInput("branch", "the arms have different branches", "--branch together with a single --arm")
    if args.base is not None and len(names) > 1:
        raise InvalidInput("base", "each arm stands on its own base", "--base together with a single --arm")
    base = None if args.base is None else base_pose(args.base[:3], args.base[3] if len(args.base) == 4 else 0.0)
    if getattr(args, "csv", None) is not None and len(names) > 1:
        raise InvalidInput("csv", "one CSV file holds one arm", "--csv together with a single --arm")
    plan = plan_from_args(args)
    resolving = plan.timing.shortest_segment / SAMPLES_PER_SEGMENT
    if args.dt > resolving:  # peaks and limits are checked on the samples: every segment must have some
        raise InvalidInput("dt", f"dt={args.dt:g} s would leave the shortest segment "
                           f"({plan.timing.shortest_segment:.3g} s) with fewer than {SAMPLES_PER_SEGMENT} samples",
                           f"dt <= {resolving:.3g} s")  # fmt: skip
    samples = plan.sample_uniform(args.dt)
    return plan, [solve_arm(plan, samples, load_arm(name, base), args.branch) for name in names]


def checks_table(solutions: Sequence[Any]) -> str:
    """Plain-text tables of every check and of the peaks of each arm against its limits."""
    from loopkin.output.records import CHECK_COLUMNS, PEAK_COLUMNS, check_rows, peak_rows, text_table

    return text_table(CHECK_COLUMNS, check_rows(solutions)) + "\n\n" + text_table(PEAK_COLUMNS, peak_rows(solutions))


def _cmd_solve(args: argparse.Namespace) -> int:
    from loopkin.output.files import atomic_write
    from loopkin.output.records import solve_record, write_solve_csv

    _, solutions = _solve_all(args)
    if args.csv is not None:
        atomic_write(args.csv, lambda h: write_solve_csv(h, solutions[0]), parameter="csv", overwrite=args.force)
    if args.json:
        records = [solve_record(sol) for sol in solutions]
        print(json.dumps(records if args.arm == "all" else records[0]))
    else:
        print(checks_table(solutions))
        if args.csv is not None:
            print(f"{len(solutions[0].motion)} samples written to {args.csv}")
    return 0 if all(sol.passed for sol in solutions) else 1


def _cmd_replay(args: argparse.Namespace) -> int:
    from loopkin.errors import InvalidInput
    from loopkin.output.demo import replay_arms
    from loopkin.output.replay import serve_live, write_replay_html

    if args.html is None and args.force:
        raise InvalidInput("force", "--force only applies to --html", "--force together with --html PATH")
    plan, solutions = _solve_all(args)
    arms = replay_arms(plan, solutions)
    t = solutions[0].samples.t
    if args.html is not None:
        path = write_replay_html(arms, t, args.html, speed=args.speed, overwrite=args.force)
        print(f"replay written to {path}")
    else:
        serve_live(arms, t, speed=args.speed, zmq_url=args.zmq_url)
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from loopkin.output.demo import write_demo
    from loopkin.pipeline import solve_arm
    from loopkin.robots import ARM_NAMES, load_arm

    plan = plan_loop(PAPER_B, PAPER_M, PAPER_E, v_max=PAPER_VMAX, delta=PAPER_DELTA)
    samples = plan.sample_uniform(DEFAULT_DT)
    solutions = [solve_arm(plan, samples, load_arm(name)) for name in ARM_NAMES]
    out = write_demo(args.out, plan, solutions, force=args.force)
    print(checks_table(solutions))
    print(f"\nwrote {len(out.files)} files to {out.folder.resolve()}/ (open index.html)")
    return 0 if all(s.passed for s in solutions) else 1


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="loopkin", description=__doc__.splitlines()[0] if __doc__ else None)
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser, metavar="COMMAND")
    plan_options = _plan_options()

    plan = commands.add_parser("plan", parents=[plan_options], help="plan the loop trajectory (paper §2)")
    plan.add_argument("--json", action="store_true", help="print one JSON object (SI units) on stdout")
    plan.add_argument("--csv", type=Path, metavar="PATH", help="write one row per sample to PATH")
    plan.add_argument("--force", action="store_true", help="overwrite an existing --csv file")
    plan.set_defaults(run=_cmd_plan)

    arm_options = _arm_options()
    solve = commands.add_parser("solve", parents=[plan_options, arm_options], help="joint motion and torques (§4)")
    solve.add_argument("--json", action="store_true", help="print one JSON object (a list for --arm all)")
    solve.add_argument("--csv", type=Path, metavar="PATH", help="write q, qd, qdd, tau per sample (one arm)")
    solve.add_argument("--force", action="store_true", help="overwrite an existing --csv file")
    solve.set_defaults(run=_cmd_solve)

    replay = commands.add_parser("replay", parents=[plan_options, arm_options], help="replay the motion in meshcat")
    replay.add_argument("--html", type=Path, metavar="PATH", help="write a self-contained HTML file instead")
    replay.add_argument("--speed", type=_number, default=1.0, metavar="K", help="play K times slower (default 1)")
    replay.add_argument("--zmq-url", metavar="URL", help="use a running meshcat server (tcp://127.0.0.1:6000)")
    replay.add_argument("--force", action="store_true", help="overwrite an existing --html file")
    replay.set_defaults(run=_cmd_replay)

    demo = commands.add_parser("demo", help="the main job: plan, solve, validate, write every output")
    demo.add_argument("--out", type=Path, default=Path("loopkin-demo"), metavar="DIR",
                      help="output folder (default ./loopkin-demo)")  # fmt: skip
    demo.add_argument("--force", action="store_true", help="write into a non-empty folder loopkin did not make")
    demo.set_defaults(run=_cmd_demo)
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
    except BrokenPipeError:  # the reader went away (`loopkin solve | head`): stop quietly, as other tools do
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except KeyboardInterrupt:
        print(f"loopkin {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
