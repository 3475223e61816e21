"""``loopkin solve``: joint motion, torques and cross-checks of one arm or all three."""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from typing import Any

from loopkin import api
from loopkin.cli.common import (
    EXIT_FAILED,
    EXIT_OK,
    Parsers,
    checked_request,
    checks_table,
    emit,
    in_option_words,
    report_failures,
)
from loopkin.errors import InvalidInput, TrajectoryError
from loopkin.params import PARAMS


def failure_record(error: TrajectoryError) -> dict[str, Any]:
    """The JSON entry of an arm whose motion is infeasible: its name, ``passed: false`` and the error's fields
    (:func:`loopkin.api.error_fields`)."""
    return {"arm": getattr(error, "arm", None), "passed": False, "error": api.error_fields(error)}


#: The speed-law options (:mod:`loopkin.api.speed`), shared by solve and fit.
SPEED_OPTIONS = ("speed_law", "corner_speed", "corner_hold", "tool_speed_max", "tool_acc_max")


def add_speed_options(parser: Any) -> None:
    """``--speed-law``, ``--corner-speed``, ``--corner-hold``, ``--tool-speed-max``, ``--tool-acc-max`` from the
    parameter table."""
    group = parser.add_argument_group("speed law (default the paper's; fastest: time-optimal under the limits)")
    for name in SPEED_OPTIONS:
        PARAMS[name].add_to(group)


def speed_request(args: argparse.Namespace) -> api.SpeedRequest:
    """The speed-law options as the service layer's request."""
    return api.SpeedRequest(
        speed_law=args.speed_law,
        corner_speed=args.corner_speed,
        corner_hold=args.corner_hold,
        tool_speed_max=args.tool_speed_max,
        tool_acc_max=args.tool_acc_max,
    )


def in_speed_words(error: InvalidInput) -> InvalidInput:
    """A speed-law refusal (naming one of :data:`SPEED_OPTIONS`) with what would be valid in the CLI's options
    (``corner_speed with speed_law fastest`` → ``--corner-speed with --speed-law fastest``); others unchanged."""
    return in_option_words(error) if error.parameter in SPEED_OPTIONS else error


def with_speed(request: api.SolveRequest, args: argparse.Namespace) -> api.SolveRequest:
    """``request`` (the arm options checked, :func:`loopkin.cli.common.checked_request`) with the speed-law
    options."""
    return replace(request, speed=speed_request(args))


def solve_with_speed(args: argparse.Namespace, *, validate: bool = True) -> api.SolveResult:
    """Plan and solve every arm the options name under the speed law they name (as
    :func:`loopkin.cli.common.solve_all`, whose rules it keeps), a refusal in the CLI's words."""
    from loopkin.cli.common import budget_from_args

    try:
        return api.solve(with_speed(checked_request(args, validate=validate), args), budget=budget_from_args(args))
    except InvalidInput as error:
        raise in_speed_words(error) from None


def run(args: argparse.Namespace) -> int:
    from loopkin.output.files import STDOUT, write_output

    if args.csv == STDOUT and args.json:
        raise InvalidInput("csv", "the CSV and the JSON cannot both go to standard output", "--csv PATH with --json")
    try:
        result = api.solve(replace(checked_request(args), speed=speed_request(args)), keep_going=True)
    except InvalidInput as error:
        raise in_speed_words(error) from None
    solutions = result.solutions
    from loopkin.cli.advice import working_hint

    report_failures("solve", result.failed, lambda error: working_hint("solve", args, error))
    if not solutions and len(result.failed) == 1 and not args.json:  # one arm asked for, and it failed
        return EXIT_FAILED
    where = None
    if args.csv is not None and solutions:
        chunks = result.csv_chunks(solutions[0])
        where = write_output(args.csv, lambda h: h.writelines(chunks), parameter="csv", overwrite=args.force)
    if args.json:
        order = list(api.arm_names())
        entries = [(s.arm.name, record) for s, record in zip(solutions, result.records(), strict=True)]
        entries += [(getattr(e, "arm", ""), failure_record(e)) for e in result.failed]
        entries.sort(key=lambda entry: order.index(entry[0]) if entry[0] in order else len(order))  # request order
        records = [record for _, record in entries]
        emit(json.dumps(records if args.arm == api.ALL_ARMS and args.urdf is None else records[0]))
    elif args.csv != STDOUT and solutions:
        emit(checks_table(solutions))
        for solution, speed in zip(solutions, result.speed, strict=False):
            if speed is not None:
                emit(
                    f"{solution.arm.name}: speed law {speed['name']}, cycle time {speed['duration']:.6g} s, "
                    f"sampled every {speed['dt']:g} s"
                )
        if where is not None:
            emit(f"{len(solutions[0].motion)} samples written to {where}")
    return EXIT_OK if result.passed else EXIT_FAILED


def register(commands: Any, parsers: Parsers) -> None:
    solve = commands.add_parser(
        "solve",
        parents=[parsers.plan, parsers.arm],
        help="joint motion and torques (§4)",
        description="Map the planned tool motion to joint motion and torques of each arm and cross-check it. Exit "
        "status 0: every arm solved and every check passed; 1: an arm's motion is infeasible (its one-line reason "
        "on stderr, the other arms still reported) or a check failed; 2: bad input.",
    )
    solve.add_argument("--json", action="store_true", help="print one JSON object (a list for --arm all)")
    solve.add_argument("--csv", metavar="PATH", help="write q, qd, qdd, tau per sample (one arm); - for stdout")
    solve.add_argument("--force", action="store_true", help="overwrite an existing --csv file")
    add_speed_options(solve)
    solve.set_defaults(run=run)
