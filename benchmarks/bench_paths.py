"""Benchmark 6: the path sampler (issue 11) against main's hand-written 3-point sampler it replaced.

``LoopTrajectory.sample`` (a :class:`loopkin.paths.Path` of five pieces and one chain rule) against the frozen copy
of main's sampler (tests/legacy_loop.py, five hard-wired branches) on the paper's corner, and a 5-corner 3-D
polyline (loop, blend, stop, loop, blend with clothoids, 22 pieces) against the 3-point plan, per sample.
"""

from __future__ import annotations

import sys
from pathlib import Path

from common import PAPER_CORNER, Row, paper_plan, ratio, time_interleaved
from loopkin.paths.polyline import plan_polyline

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import legacy_loop

FIVE = [
    (0.45, 0.35, 0.95),
    (0.55, 0.4, 1.0),
    (0.5, 0.55, 1.05),
    (0.4, 0.5, 1.0),
    (0.45, 0.42, 0.95),
    (0.55, 0.5, 1.0),
    (0.6, 0.45, 1.05),
]


def run(quick: bool) -> list[Row]:
    new = paper_plan()
    old = legacy_loop.plan_loop(*PAPER_CORNER, v_max=0.25, delta=0.02)
    five = plan_polyline(FIVE, ["loop", "blend", "stop", "loop", "blend"], vmax=0.1, radius=0.01, transition="clothoid")
    rows: list[Row] = []
    for n, repeats in ((1_000, 21 if quick else 101), (100_000, 3 if quick else 11)):
        t_old, t_five = old.times(old.timing.t_e / (n - 1)), five.times(five.duration / (n - 1))
        base = f"main's 3-point sampler (N={t_old.size})"
        subjects = {
            base: lambda t=t_old: old.sample(t),
            f"Path sampler, 3-point loop (N={t_old.size})": lambda t=t_old: new.sample(t),
            f"Path sampler, 5-corner clothoid polyline (N={t_five.size})": lambda t=t_five: five.sample(t),
        }
        timings = time_interleaved(subjects, t_old.size, repeats)
        rows.append(Row("paths", base, None, timings[base].best_us, None, timings[base].median_us, t_old.size))
        for name in list(subjects)[1:]:
            best = timings[name].best_us
            rows.append(
                Row("paths", name, base, best, ratio(best, timings[base].best_us), timings[name].median_us, t_old.size)
            )
    return rows
