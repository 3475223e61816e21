"""``loopkin solve``: joint motion, torques and cross-checks of one arm or all three."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from loopkin import api
from loopkin.cli.common import Parsers, checks_table, solve_all


def run(args: argparse.Namespace) -> int:
    from loopkin.output.files import atomic_write

    result = solve_all(args)
    solutions = result.solutions
    if args.csv is not None:
        chunks = result.csv_chunks(solutions[0])
        atomic_write(args.csv, lambda h: h.writelines(chunks), parameter="csv", overwrite=args.force)
    if args.json:
        records = result.records()
        print(json.dumps(records if args.arm == api.ALL_ARMS and args.urdf is None else records[0]))
    else:
        print(checks_table(solutions))
        if args.csv is not None:
            print(f"{len(solutions[0].motion)} samples written to {args.csv}")
    return 0 if result.passed else 1


def register(commands: Any, parsers: Parsers) -> None:
    solve = commands.add_parser("solve", parents=[parsers.plan, parsers.arm], help="joint motion and torques (§4)")
    solve.add_argument("--json", action="store_true", help="print one JSON object (a list for --arm all)")
    solve.add_argument("--csv", type=Path, metavar="PATH", help="write q, qd, qdd, tau per sample (one arm)")
    solve.add_argument("--force", action="store_true", help="overwrite an existing --csv file")
    solve.set_defaults(run=run)
