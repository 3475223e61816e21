"""What the ``loopkin`` commands share: the parser class, option parsers, the plan and arm options, and the
steps from parsed options to a plan and solved arms."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NoReturn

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


class Parser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line on stderr and exit status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def parse_numbers(text: str, counts: tuple[int, ...], expected: str) -> tuple[float, ...]:
    """Comma-separated floats, as many as one of ``counts``; else an argparse error naming what was ``expected``."""
    try:
        values = tuple(float(p) for p in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not numbers; expected {expected}") from None
    if len(values) not in counts:
        raise argparse.ArgumentTypeError(f"{text!r} has {len(values)} values; expected {expected}")
    return values


def parse_point(text: str) -> tuple[float, ...]:
    return parse_numbers(text, (3,), "three numbers X,Y,Z in metres")


def parse_base(text: str) -> tuple[float, ...]:
    return parse_numbers(text, (3, 4), "X,Y,Z or X,Y,Z,YAW (m, rad)")


def parse_number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def plan_options() -> Parser:
    """The options every command that plans a path shares (``parents=`` of each sub-parser)."""
    options = Parser(add_help=False)
    group = options.add_argument_group("plan (defaults: the paper's example, Table 1)")
    group.add_argument("--B", type=parse_point, default=PAPER_B, metavar="X,Y,Z", help="start point B [m]")
    group.add_argument("--M", type=parse_point, default=PAPER_M, metavar="X,Y,Z", help="corner point M [m]")
    group.add_argument("--E", type=parse_point, default=PAPER_E, metavar="X,Y,Z", help="end point E [m]")
    size = group.add_mutually_exclusive_group()
    size.add_argument(
        "--delta", type=parse_number, metavar="D", help=f"distance M to loop centre O1 [m] (default {PAPER_DELTA})"
    )
    size.add_argument("--radius", type=parse_number, metavar="R", help="loop radius [m], instead of --delta")
    group.add_argument("--vmax", type=parse_number, default=PAPER_VMAX, metavar="V", help="loop speed v_max [m/s]")
    group.add_argument("--dt", type=parse_number, default=DEFAULT_DT, metavar="DT", help="sample period [s]")
    return options


def arm_options() -> Parser:
    """The options every command that solves arms shares."""
    options = Parser(add_help=False)
    group = options.add_argument_group("arms")
    group.add_argument("--arm", choices=ARM_CHOICES, default="all", help="which arm (default: all, side by side)")
    group.add_argument("--branch", metavar="NAME", help="IK branch to keep along the path (default: the paper's)")
    group.add_argument("--base", type=parse_base, metavar="X,Y,Z[,YAW]", help="base position [m] and turn about z [rad]"
                       " (one arm; default: the arm's default base)")  # fmt: skip
    return options


def plan_from_args(args: argparse.Namespace) -> LoopTrajectory:
    """Plan the trajectory the plan options describe."""
    delta = PAPER_DELTA if args.delta is None and args.radius is None else args.delta
    return plan_loop(args.B, args.M, args.E, v_max=args.vmax, delta=delta, radius=args.radius)


def solve_all(args: argparse.Namespace) -> tuple[LoopTrajectory, list[Any]]:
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


@dataclass(frozen=True)
class Parsers:
    """The parent parsers a command can take its options from (``parents=[parsers.plan, parsers.arm]``)."""

    plan: Parser
    arm: Parser
