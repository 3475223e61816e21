"""``loopkin demo``: the main job — plan, solve and check the three arms, write every output."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from loopkin import api
from loopkin.cli.common import Parsers, checks_table, plan_request


def run(args: argparse.Namespace) -> int:
    from loopkin.output.demo import write_demo

    result = api.solve(api.SolveRequest(path=plan_request(args)))  # default: the paper's example, every arm
    out = write_demo(args.out, result.trajectory, list(result.solutions), force=args.force)
    print(checks_table(result.solutions))
    print(f"\nwrote {len(out.files)} files to {out.folder.resolve()}/ (open index.html)")
    return 0 if result.passed else 1


def register(commands: Any, parsers: Parsers) -> None:
    demo = commands.add_parser("demo", parents=[parsers.plan],
                               help="the main job: plan, solve, validate, write every output")  # fmt: skip
    demo.add_argument("--out", type=Path, default=Path("loopkin-demo"), metavar="DIR",
                      help="output folder (default ./loopkin-demo)")  # fmt: skip
    demo.add_argument("--force", action="store_true", help="write into a non-empty folder loopkin did not make")
    demo.set_defaults(run=run)
