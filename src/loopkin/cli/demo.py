"""``loopkin demo``: the main job — plan, solve and check the three arms, write every output."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from loopkin.cli.common import DEFAULT_DT, PAPER_B, PAPER_DELTA, PAPER_E, PAPER_M, PAPER_VMAX, Parsers, checks_table
from loopkin.trajectory import plan_loop


def run(args: argparse.Namespace) -> int:
    from loopkin.output.demo import write_demo
    from loopkin.pipeline import solve_arm
    from loopkin.robots import ARM_NAMES, load_arm

    plan = plan_loop(PAPER_B, PAPER_M, PAPER_E, v_max=PAPER_VMAX, delta=PAPER_DELTA)
    samples = plan.sample_uniform(DEFAULT_DT)
    solutions = [solve_arm(plan, samples, load_arm(name)) for name in ARM_NAMES]
    out = write_demo(args.out, plan, solutions, force=args.force)
    print(checks_table(solutions))
    print(f"\nwrote {len(out.files)} files to {out.folder.resolve()}/ (open index.html)")
    return 0 if all(s.passed for s in solutions) else 1


def register(commands: Any, parsers: Parsers) -> None:
    demo = commands.add_parser("demo", help="the main job: plan, solve, validate, write every output")
    demo.add_argument("--out", type=Path, default=Path("loopkin-demo"), metavar="DIR",
                      help="output folder (default ./loopkin-demo)")  # fmt: skip
    demo.add_argument("--force", action="store_true", help="write into a non-empty folder loopkin did not make")
    demo.set_defaults(run=run)
