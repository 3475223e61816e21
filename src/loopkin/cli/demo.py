"""``loopkin demo``: the main job — plan, solve and check the three arms, write every output."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from loopkin import api
from loopkin.cli.common import (
    EXIT_FAILED,
    EXIT_OK,
    Parsers,
    budget_from_args,
    checks_table,
    emit,
    plan_request,
    report_failures,
)


def run(args: argparse.Namespace) -> int:
    from loopkin.demo_run import feasibility_report
    from loopkin.output.demo import prepare_folder, write_demo

    request = api.SolveRequest(path=plan_request(args))
    result = api.solve(request, keep_going=True, budget=budget_from_args(args))  # every arm
    if not result.solutions:  # nothing to show: the first arm's reason is the error
        raise result.failed[0]
    failures = [str(error) for error in result.failed]
    prepare_folder(args.out, force=args.force)  # refuse a user's folder before the feasibility section's minute
    feasibility = feasibility_report(request, result)
    out = write_demo(
        args.out,
        result.trajectory,
        list(result.solutions),
        force=args.force,
        failures=failures,
        study=_study,
        feasibility=feasibility,
    )
    report_failures("demo", result.failed)
    emit(checks_table(result.solutions))
    emit(f"\nwrote {len(out.files)} files to {out.folder.resolve()}/ (open index.html)")
    return EXIT_OK if result.passed else EXIT_FAILED


def _study(folder: Path) -> list[Path]:
    """The tracking study's small instance (issue 13), skipped with a note when the study extra is missing."""
    try:
        import pyarrow  # noqa: F401 (the study's table needs it)

        from loopkin.study.instance import write_small_instance
    except ImportError:
        print("note: the tracking study needs the study extra (pip install 'loopkin[study]'); skipped", file=sys.stderr)
        return []
    return write_small_instance(folder)


def register(commands: Any, parsers: Parsers) -> None:
    demo = commands.add_parser(
        "demo",
        parents=[parsers.plan],
        help="the main job: plan, solve, validate, write every output",
        description="Plan the corner (default: the paper's example), solve and cross-check the three arms, and "
        "write the JSON, CSV, figures, replay and index.html into one folder.",
    )
    demo.add_argument("--out", type=Path, default=Path("loopkin-demo"), metavar="DIR", help="output folder")
    demo.add_argument("--force", action="store_true", help="write into a non-empty folder loopkin did not make")
    demo.set_defaults(run=run)
