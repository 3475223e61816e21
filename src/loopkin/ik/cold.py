"""The cold numerical IK (:func:`solve_task_cold`): Levenberg-Marquardt from the nearest seeds of the cold-seed table
(:mod:`loopkin.ik.seeds`), then random restarts, within a wall-time budget."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from loopkin.errors import InvalidInput
from loopkin.ik.kinematics import (
    ADAPTIVE,
    TOL_ORIENTATION,
    TOL_POSITION,
    TaskKinematics,
    damped_solve,
    goal_point,
    start_configuration,
)
from loopkin.ik.seeds import SEED_STARTS, ColdSeeds, cold_seeds, pose_feature, wrap_into_limits
from loopkin.ik.tasks import ToolTask
from loopkin.inputs import FloatArray

#: The cold solver gives up a start after 6 halvings of a step (a local minimum): the next start is cheaper than
#: more halvings (measured on 400 random UR5 poses: 99.5 % solved within 150 evaluations, against 99.0 % with 20).
COLD_MIN_ALPHA = 1.0 / 2**6


def solve_task_cold(
    model: pin.Model,
    data: pin.Data,
    frame_id: int,
    task: ToolTask,
    target: Any,
    q0: Any,
    *,
    budget: float = 5e-3,
    max_iter: int = 30,
    seed: int = 0,
    seeds: ColdSeeds | bool | None = True,
    clock: Callable[[], float] = time.perf_counter,
) -> tuple[FloatArray, bool, int, float, float]:
    """:func:`solve_task` without a good seed, within ``budget`` [s] of wall time (checked at every step): the
    Levenberg-Marquardt solver (``max_iter`` steps per start) from ``q0`` or the seed of ``seeds`` nearest to the
    target pose, whichever is nearer, then the other, then the next :data:`SEED_STARTS` seeds in order of pose
    distance (``seeds`` True: the cached :func:`cold_seeds`; False or None: ``q0`` only), then from random
    configurations (numpy ``seed``; uniform in each joint's position range clipped to ±π; models with continuous
    joints use ``pin.randomConfiguration``), as TRAC-IK restarts. The held joints stay at home. A solution counts
    only within the joint position limits (revolute joints wrapped by 2π into them). Returns as :func:`solve_task`
    (the best attempt when none succeeds; iterations summed over the attempts). The budget starts once the seed
    table is built (the first call for a model and task builds it). ``clock`` [s] measures it: wall time by
    default; ``time.thread_time`` gives a budget of this thread's CPU time, which a loaded machine does not eat."""
    goal = goal_point(target)
    start = start_configuration(model, q0)
    if not (math.isfinite(budget) and budget > 0.0):
        raise InvalidInput("budget", f"{budget!r}", "a finite time > 0 [s]")
    table = cold_seeds(model, frame_id, task) if seeds is True else (seeds or None)
    deadline = clock() + budget  # a table built on this call (once per model and task) is not counted
    kin = TaskKinematics(model, data, frame_id, task)
    info = kin.info
    starts = _ColdStarts(kin, table, goal, start, seed)
    total = 0
    best: tuple[FloatArray, int, float, float] | None = None
    while True:
        q = starts.next()
        q, ok, it, ep, eo = damped_solve(kin, goal, q, TOL_POSITION, TOL_ORIENTATION, max_iter, 0.5, ADAPTIVE, deadline,
                                   COLD_MIN_ALPHA, clock)  # fmt: skip
        total += it
        if ok and info.plain:
            ok = wrap_into_limits(q, info.revolute, info.lower, info.upper)
        elif ok:
            ok = bool(np.all((q >= info.lower) & (q <= info.upper)))
        if ok:
            return q, True, total, ep, eo
        if best is None or ep + eo < best[2] + best[3]:
            best = (q, total, ep, eo)
        if clock() > deadline:
            return best[0], False, total, best[2], best[3]


class _ColdStarts:
    """The starts of :func:`solve_task_cold` in order: the nearer of ``q0`` and the nearest seed, the other, the next
    seeds by pose distance, then random configurations (the ranking and the generator made only when needed)."""

    def __init__(self, kin: TaskKinematics, table: ColdSeeds | None, goal: FloatArray, q0: FloatArray, seed: int):
        self.kin, self.table, self.q0, self.seed = kin, table, q0, seed
        self.queue: list[FloatArray] = [q0]
        self.ranked = False
        self.taken = 0
        self.rng: np.random.Generator | None = None
        if table is not None:
            f = pose_feature(goal, kin.target_R, kin.mode)
            d = table.ranking @ f.astype(np.float32)
            self.d = d
            nearest = int(np.argmin(d))
            kin.hold(q0)
            pin.framesForwardKinematics(kin.model, kin.data, q0)
            f0 = pose_feature(kin.p, kin.R, kin.mode)
            f0[12] = 0.0
            d0 = f0 @ (f0 - 2.0 * f)  # |f0|² - 2 f0·f: the same offset -|f|² as in d
            seed_q = table.q[nearest]
            self.queue = [q0, seed_q] if d0 <= d[nearest] else [seed_q, q0]
            self.nearest = nearest

    def next(self) -> FloatArray:
        if self.queue:
            return np.array(self.queue.pop(0), dtype=float)
        if self.table is not None and not self.ranked:
            self.ranked = True
            count = min(SEED_STARTS + 1, self.d.size)
            best = np.argpartition(self.d, count - 1)[:count]
            best = best[np.argsort(self.d[best])]
            self.queue = [self.table.q[i] for i in best if i != self.nearest][:SEED_STARTS]
            if self.queue:
                return np.array(self.queue.pop(0), dtype=float)
        if self.rng is None:
            self.rng = np.random.default_rng(self.seed)
        info = self.kin.info
        if info.plain:
            return self.rng.uniform(np.maximum(info.lower, -np.pi), np.minimum(info.upper, np.pi))
        return np.asarray(pin.randomConfiguration(self.kin.model), dtype=float)
