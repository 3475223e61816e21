"""Benchmark 3: RNEA over a trajectory: loopkin's torque stage against a plain per-sample ``pin.rnea`` loop and
against ``pin.rneaInParallel`` on 1 and on 2 threads.

Inputs are the chain's own q, q̇, q̈ on the paper's path (815 samples) and on the same path sampled 100× finer
(81 371 samples). The baselines get everything prepared outside the timing: rows split into lists for the loop,
the ``ModelPool`` and the output array for ``rneaInParallel``. loopkin's ``rnea_torques`` builds its pool and
output inside the call, as it must.
"""

from __future__ import annotations

from functools import partial
from typing import Any

import numpy as np
import pinocchio as pin

from common import Row, paper_plan, ratio, time_interleaved
from loopkin.dynamics import rnea_torques
from loopkin.pipeline import solve_arm
from loopkin.robots import ARM_NAMES, load_arm


def _loop(model: pin.Model, data: pin.Data, q: list[Any], qd: list[Any], qdd: list[Any]) -> list[Any]:
    rnea = pin.rnea
    return [rnea(model, data, qi, vi, ai) for qi, vi, ai in zip(q, qd, qdd, strict=True)]


def _parallel(threads: int, pool: Any, q: Any, qd: Any, qdd: Any, tau: Any) -> Any:
    pin.rneaInParallel(threads, pool, q, qd, qdd, tau)
    return tau


def run(quick: bool) -> list[Row]:
    plan = paper_plan()
    rows: list[Row] = []
    for dt, repeats in ((1e-3, 9 if quick else 51), (1e-5, 3 if quick else 11)):
        samples = plan.sample_uniform(dt)
        n = len(samples)
        for name in ARM_NAMES:
            arm = load_arm(name)
            m = solve_arm(plan, samples, arm, validate=False).motion
            model, data = arm.model, arm.model.createData()
            q_cols, qd_cols, qdd_cols = (np.asfortranarray(x.T) for x in (m.q, m.qd, m.qdd))  # (nv, N) columns
            subjects = {
                f"loopkin rnea_torques ({name}, N={n})": partial(rnea_torques, model, data, m.q, m.qd, m.qdd),
                f"pin.rnea loop ({name}, N={n})": partial(_loop, model, data, list(m.q), list(m.qd), list(m.qdd)),
            }
            for threads in (1, 2):
                label = f"pin.rneaInParallel {threads} thread{'s' if threads > 1 else ''} ({name}, N={n})"
                tau = np.empty((3, n), order="F")  # Eigen's column-major layout: no conversion
                pool = pin.ModelPool(model, threads)
                subjects[label] = partial(_parallel, threads, pool, q_cols, qd_cols, qdd_cols, tau)
            timings = time_interleaved(subjects, n, repeats)
            ours, *baselines = subjects
            for baseline in baselines:
                rows.append(
                    Row("RNEA", baseline, None, timings[baseline].best_us, None, timings[baseline].median_us, n)
                )
            reference = timings[ours].result
            for baseline in baselines:
                result = timings[baseline].result
                result = np.array(result) if isinstance(result, list) else np.asarray(result).T
                assert np.array_equal(result, reference), f"{baseline} disagrees with rnea_torques"
                best = timings[ours].best_us
                rows.append(
                    Row(
                        "RNEA", ours, baseline, best, ratio(best, timings[baseline].best_us), timings[ours].median_us, n
                    )
                )
    return rows
