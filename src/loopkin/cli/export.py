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
from pathlib import Path
from typing import Any

from loopkin.api.export import check_export
from loopkin.cli.common import Parsers, parse_number, solve_request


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
    """Solve and write by :func:`loopkin.api.export.export_to` (the rules of every front end)."""
    from loopkin.api.export import ChecksFailed, export_to
    from loopkin.cli.common import checked_request, error_message, in_option_words
    from loopkin.errors import InvalidInput

    try:
        check_export(solve_request(args), args.format, rate=args.rate, start_time=args.start_time)
    except InvalidInput as error:
        raise in_option_words(error) from None
    request = checked_request(args)  # the arm options checked in the CLI's words
    try:
        result = export_to(args.out, request, args.format, rate=args.rate, start_time=args.start_time,
                           lookahead_time=args.lookahead_time, gain=args.gain, overwrite=args.force)  # fmt: skip
    except ChecksFailed as error:
        print(error_message("export", error), file=sys.stderr)
        return 1
    print(result.summary)
    for note in result.notes:
        print(note)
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
