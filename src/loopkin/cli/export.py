"""``loopkin export``: one arm's solved motion as a rosbag2 (MCAP), a URScript program (UR arms) or a CSV at a
controller rate.

The arm is first solved at the planning period ``--dt`` with every cross-check and limit check, as ``solve`` does;
nothing is written when a check fails. URScript and CSV then solve the plan again at their own period (exact
resampling, see :mod:`loopkin.output.export`). With ``--speed-law fastest`` the plan is the one the law retimed for
the arm (:mod:`loopkin.api.export`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from loopkin.api.export import check_export
from loopkin.cli.common import Parsers, budget_from_args, solve_request
from loopkin.cli.solve import add_speed_options, in_speed_words, with_speed
from loopkin.params import PARAMS


def parse_start_time(text: str) -> int:
    """Seconds since the epoch (decimal, exact to the nanosecond) as integer nanoseconds (the table's kind)."""
    return PARAMS["start_time"].kind.parse(text)  # type: ignore[no-any-return]


def run(args: argparse.Namespace) -> int:
    """Solve and write by :func:`loopkin.api.export.export_to` (the rules of every front end)."""
    from loopkin.api.export import ChecksFailed, export_to
    from loopkin.cli.common import checked_request, error_message, in_option_words
    from loopkin.errors import InvalidInput

    try:
        check_export(solve_request(args), args.format, rate=args.rate, start_time=args.start_time)
    except InvalidInput as error:
        raise in_option_words(error) from None
    request = with_speed(checked_request(args), args)  # the arm options checked in the CLI's words
    try:
        result = export_to(
            args.out,
            request,
            args.format,
            rate=args.rate,
            start_time=args.start_time,
            lookahead_time=args.lookahead_time,
            gain=args.gain,
            overwrite=args.force,
            budget=budget_from_args(args),
        )
    except ChecksFailed as error:
        print(error_message("export", error), file=sys.stderr)
        return 1
    except InvalidInput as error:
        raise in_speed_words(error) from None
    print(result.summary)
    for note in result.notes:
        print(note)
    return 0


def register(commands: Any, parsers: Parsers) -> None:
    export = commands.add_parser(
        "export", parents=[parsers.plan, parsers.arm], help="one arm's motion for a controller: rosbag2, URScript, CSV"
    )
    group = export.add_argument_group("export")
    PARAMS["format"].add_to(group, required=True)
    group.add_argument("--out", required=True, type=Path, metavar="PATH", help="file (a folder for rosbag) to write")
    group.add_argument("--force", action="store_true", help="overwrite an existing output")
    for name in ("rate", "start_time", "lookahead_time", "gain"):
        PARAMS[name].add_to(group)
    add_speed_options(export)
    export.set_defaults(run=run)
