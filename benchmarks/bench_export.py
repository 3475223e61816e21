"""Benchmark 5: what exporting costs next to solving: ``write_rosbag`` (build, serialise and write the three topics)
and the controller-rate CSV against the solve they export (``solve_arm`` without the cross-checks), per sample.

The paper's path at 1 ms (815 samples) and at 0.1 ms (8 138 samples), anthropomorphic arm. Each bag goes to a new
folder in a temporary directory (the writer refuses existing paths), removed at the end.
"""

from __future__ import annotations

import itertools
import tempfile
from functools import partial
from pathlib import Path

from common import Row, paper_plan, ratio, time_interleaved
from loopkin.output.export.rate_csv import write_rate_csv
from loopkin.output.export.rosbag import write_rosbag
from loopkin.pipeline import solve_arm
from loopkin.robots import load_arm


def run(quick: bool) -> list[Row]:
    plan = paper_plan()
    arm = load_arm("anthropomorphic")
    rows: list[Row] = []
    with tempfile.TemporaryDirectory(prefix="loopkin-bench-export-") as folder:
        counter = itertools.count()

        def fresh(suffix: str) -> Path:
            return Path(folder) / f"{next(counter)}{suffix}"

        for dt, repeats in ((1e-3, 5 if quick else 21), (1e-4, 3 if quick else 7)):
            samples = plan.sample_uniform(dt)
            n = len(samples)
            solution = solve_arm(plan, samples, arm, validate=False)
            solve = f"solve_arm, no checks (anthropomorphic, N={n})"
            subjects = {
                solve: partial(solve_arm, plan, samples, arm, validate=False),
                f"write_rosbag (N={n})": lambda s=solution: write_rosbag(fresh(""), s),
                f"write_rate_csv (N={n})": lambda s=solution: write_rate_csv(fresh(".csv"), s),
            }
            timings = time_interleaved(subjects, n, repeats)
            rows.append(Row("export", solve, None, timings[solve].best_us, None, timings[solve].median_us, n))
            for name in list(subjects)[1:]:
                best = timings[name].best_us
                rows.append(
                    Row("export", name, solve, best, ratio(best, timings[solve].best_us), timings[name].median_us, n)
                )
    return rows
