"""``loopkin plan``: plan the loop trajectory and print or write it."""

from __future__ import annotations

import argparse
import json
from typing import Any

from loopkin import api
from loopkin.cli.common import Parsers, budget_from_args, emit, plan_request
from loopkin.paths.plan import Plan


def plan_summary(plan: Plan) -> str:
    """The ``loopkin plan`` text (:meth:`loopkin.paths.plan.Plan.summary`)."""
    return plan.summary()


def run(args: argparse.Namespace) -> int:
    from loopkin.errors import InvalidInput
    from loopkin.output.files import STDOUT, write_output

    if args.csv == STDOUT and args.json:
        raise InvalidInput("csv", "the CSV and the JSON cannot both go to standard output", "--csv PATH with --json")
    result = api.plan(plan_request(args), budget=budget_from_args(args))
    where = None
    if args.csv is not None:
        where = write_output(args.csv, lambda h: h.writelines(result.csv_chunks()), parameter="csv",
                             overwrite=args.force)  # fmt: skip
    if args.json:
        emit(json.dumps(result.record()))
    elif args.csv != STDOUT:  # the CSV on stdout is the whole output
        emit(plan_summary(result.trajectory))
        emit(f"  {len(result.times)} samples at dt {args.dt:g} s" + (f", written to {where}" if where else ""))
    return 0


def register(commands: Any, parsers: Parsers) -> None:
    plan = commands.add_parser("plan", parents=[parsers.plan], help="plan the loop trajectory (paper §2)")
    plan.add_argument("--json", action="store_true", help="print one JSON object (SI units) on stdout")
    plan.add_argument("--csv", metavar="PATH", help="write one row per sample to PATH (- for stdout)")
    plan.add_argument("--force", action="store_true", help="overwrite an existing --csv file")
    plan.set_defaults(run=run)
