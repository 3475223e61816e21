"""``loopkin export``: one arm's solved motion as a rosbag2 (MCAP), a URScript program (UR arms) or a CSV at a
controller rate.

The arm is first solved at the planning period ``--dt`` with every cross-check and limit check, as ``solve`` does;
nothing is written when a check fails. URScript and CSV then solve the plan again at their own period (exact
resampling, see :mod:`loopkin.output.export`).
"""

from __future__ import annotations

import argparse
import sys
from decimal import Decimal, InvalidOperation
from math import inf
from pathlib import Path
from typing import Any

from loopkin.cli.common import Parsers, budget_from_args, parse_number, solve_all


def parse_start_time(text: str) -> int:
    """Seconds since the epoch (decimal, exact to the nanosecond) as integer nanoseconds."""
    try:
        seconds = Decimal(text)
    except InvalidOperation:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not seconds.is_finite():
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number of seconds")
    return int((seconds * 1_000_000_000).to_integral_value())


def run(args: argparse.Namespace) -> int:
    from loopkin.errors import InvalidInput
    from loopkin.output.export import resample, same_solver
    from loopkin.output.export.urscript import SERVO_PERIOD, UR_DH, check_ur_conventions

    if args.arm == "all":
        raise InvalidInput("arm", "an export holds one arm", "--arm NAME")
    if args.rate is not None and args.format != "csv":
        raise InvalidInput("rate", f"--rate does not apply to {args.format}", "--rate together with --format csv")
    if args.format == "csv" and args.rate is None:
        raise InvalidInput("rate", "the CSV needs a controller rate", "--rate HZ with --format csv")
    if args.start_time is not None and args.format != "rosbag":
        raise InvalidInput("start_time", f"--start-time does not apply to {args.format}",
                           "--start-time together with --format rosbag")  # fmt: skip
    if args.format == "urscript" and args.arm not in UR_DH:
        raise InvalidInput("arm", f"URScript runs on UR arms only, not {args.arm}", f"--arm one of {', '.join(UR_DH)}")
    result = solve_all(args)
    plan, [solution] = result.trajectory, result.solutions
    arm = solution.arm
    if not solution.passed:
        failed = ", ".join(c.name for c in solution.checks if not c.passed)
        print(f"loopkin export: error: {arm.name} failed the checks {failed} (see loopkin solve); nothing written",
              file=sys.stderr)  # fmt: skip
        return 1
    solve = same_solver(plan, solution)

    if args.format == "rosbag":
        from loopkin.output.export.rosbag import DEFAULT_START_NS, write_rosbag

        start_ns = DEFAULT_START_NS if args.start_time is None else args.start_time
        path = write_rosbag(args.out, solution, start_ns=start_ns, overwrite=args.force)
        n = len(solution.motion)
        print(f"rosbag2 (MCAP) written to {path}/: 1 JointTrajectory ({n} points), 1 Path ({n} poses), {n} "
              f"JointState; plan time 0 at {start_ns} ns")  # fmt: skip
    elif args.format == "urscript":
        from loopkin.output.export.urscript import ServoParameters, write_urscript

        check_ur_conventions(arm.name, arm.model, arm.joint_names, arm.name)  # before the second solve
        servo = ServoParameters(lookahead_time=args.lookahead_time, gain=args.gain)
        resampled = resample(plan, solve, SERVO_PERIOD)
        path = write_urscript(args.out, resampled, ur=arm.name, servo=servo, overwrite=args.force)
        print(f"URScript written to {path}: movej to the start, {len(resampled.motion) - 1} servoj targets every "
              f"{SERVO_PERIOD:g} s (lookahead_time {servo.lookahead_time:g} s, gain {servo.gain:g})")  # fmt: skip
        unknown = [name for name, a in zip(arm.limits.names, arm.limits.acceleration, strict=True) if a == inf]
        if unknown:
            print(f"note: no acceleration limit is known for {', '.join(unknown)} (not checked; give one with "
                  "--limits FILE)")  # fmt: skip
    else:
        from loopkin.output.export.rate_csv import rate_period, write_rate_csv

        resampled = resample(plan, solve, rate_period(args.rate), joints=int(arm.model.nv),
                             budget=budget_from_args(args))  # fmt: skip
        path = write_rate_csv(args.out, resampled, overwrite=args.force)
        print(f"{len(resampled.motion)} samples at {args.rate:g} Hz written to {path}")
    return 0


def register(commands: Any, parsers: Parsers) -> None:
    from loopkin.output.export import FORMATS
    from loopkin.output.export.urscript import GAIN, LOOKAHEAD_TIME

    export = commands.add_parser("export", parents=[parsers.plan, parsers.arm],
                                 help="one arm's motion for a controller: rosbag2, URScript, CSV")  # fmt: skip
    group = export.add_argument_group("export")
    group.add_argument("--format", required=True, choices=FORMATS, help="rosbag: rosbag2 folder (MCAP) for ROS 2; "
                       "urscript: servoj program for UR arms; csv: the solve CSV at --rate")  # fmt: skip
    group.add_argument("--out", required=True, type=Path, metavar="PATH", help="file (a folder for rosbag) to write")
    group.add_argument("--force", action="store_true", help="overwrite an existing output")
    group.add_argument("--rate", type=parse_number, metavar="HZ", help="csv: controller rate [Hz], solved exactly")
    group.add_argument("--start-time", type=parse_start_time, metavar="S",
                       help="rosbag: plan time 0 as seconds since the epoch (default 1)")  # fmt: skip
    group.add_argument("--lookahead-time", type=parse_number, default=LOOKAHEAD_TIME, metavar="S",
                       help=f"urscript: servoj lookahead_time [s] (default {LOOKAHEAD_TIME})")  # fmt: skip
    group.add_argument("--gain", type=parse_number, default=GAIN, metavar="K",
                       help=f"urscript: servoj gain (default {GAIN:g}, UR allows 100-2000)")  # fmt: skip
    export.set_defaults(run=run)
