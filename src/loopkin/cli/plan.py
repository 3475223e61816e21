"""``loopkin plan``: plan the loop trajectory and print or write it."""

from __future__ import annotations

import argparse
import json
from typing import Any

from loopkin import api
from loopkin.cli.common import Parsers, budget_from_args, emit, in_option_words, plan_request
from loopkin.cli.solve import add_speed_options, in_speed_words, speed_request
from loopkin.params import PARAMS
from loopkin.paths.plan import Plan


def plan_summary(plan: Plan) -> str:
    """The ``loopkin plan`` text (:meth:`loopkin.paths.plan.Plan.summary`)."""
    return plan.summary()


def run(args: argparse.Namespace) -> int:
    from loopkin.errors import InvalidInput
    from loopkin.output.files import STDOUT, write_output

    if args.csv == STDOUT and args.json:
        raise InvalidInput("csv", "the CSV and the JSON cannot both go to standard output", "--csv PATH with --json")
    try:
        result = api.plan(plan_request(args), budget=budget_from_args(args), speed=speed_request(args), arm=args.arm)
    except InvalidInput as error:  # the speed law's and the arm's words as the CLI's options
        raise (in_option_words(error) if error.parameter == "arm" else in_speed_words(error)) from None
    where = None
    if args.csv is not None:
        where = write_output(
            args.csv, lambda h: h.writelines(result.csv_chunks()), parameter="csv", overwrite=args.force
        )
    if args.json:
        emit(json.dumps(result.record()))
    elif args.csv != STDOUT and result.speed is not None:  # the plan timed by the law for the arm
        assert result.planned is not None
        speed = result.speed
        emit(plan_summary(result.planned))
        emit(f"  speed law {speed['name']} for {args.arm}: cycle time {speed['duration']:.6g} s")
        emit(f"  {len(result.times)} samples at dt {speed['dt']:g} s" + (f", written to {where}" if where else ""))
    elif args.csv != STDOUT:  # the CSV on stdout is the whole output
        emit(plan_summary(result.trajectory))
        emit(f"  {len(result.times)} samples at dt {args.dt:g} s" + (f", written to {where}" if where else ""))
    return 0


def register(commands: Any, parsers: Parsers) -> None:
    plan = commands.add_parser("plan", parents=[parsers.plan], help="plan the loop trajectory (paper §2)")
    plan.add_argument("--json", action="store_true", help="print one JSON object (SI units) on stdout")
    plan.add_argument("--csv", metavar="PATH", help="write one row per sample to PATH (- for stdout)")
    plan.add_argument("--force", action="store_true", help="overwrite an existing --csv file")
    add_speed_options(plan)
    PARAMS["arm"].add_to(
        plan.add_argument_group(
            "arm (--speed-law fastest: the one arm it times the path for, on its default base with its own limits)"
        )
    )
    plan.set_defaults(run=run)
