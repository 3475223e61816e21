"""One evaluation of the tracking study: plan the loop, build the reference, simulate, measure.

A :class:`StudyPoint` holds only parameters (arm name, loop radius, speed, stiffness factor), so it can be sent to
any worker; :func:`evaluate` builds (and caches per process) what it needs and returns one flat table row. The path
is the parameter set :class:`StudySettings` (B, M, E; the paper's Table 1 by default), shared by a whole sweep.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from loopkin.errors import LoopkinError
from loopkin.paper import PAPER_B, PAPER_E, PAPER_M
from loopkin.paths.plan import Plan
from loopkin.pipeline import solve_arm
from loopkin.robots import Arm, load_arm
from loopkin.study.measures import TrackingMeasures, measure
from loopkin.study.model import BANDWIDTH_HZ, DriveParameters, MotorPD, default_drives, link_inertias
from loopkin.study.simulate import (
    H_MAX,
    Motion,
    Reference,
    acceleration_jumps,
    build_reference,
    make_grid,
    simulate,
    stable_step,
)
from loopkin.trajectory import plan_loop

#: Columns of a result row, in table order: the point, then what was computed.
POINT_COLUMNS = ("arm", "radius", "vmax", "stiffness")
RESULT_COLUMNS = (
    "status",
    "t_e",
    "h",
    "steps",
    "f_joint_min",
    "path_max",
    "path_rms",
    "same_time_max",
    "miss_M1",
    "miss_M2",
    "loop_contour",
    "torque_ratio",
    "torque_joint",
)
COLUMNS = POINT_COLUMNS + RESULT_COLUMNS


@dataclass(frozen=True)
class StudySettings:
    """What every point of a sweep shares: the path corner ``B``, ``M``, ``E`` [m] (world frame), the largest RK4
    step ``h_max`` [s] and the motor loop's bandwidth ``f_c`` [Hz]."""

    B: tuple[float, float, float] = PAPER_B
    M: tuple[float, float, float] = PAPER_M
    E: tuple[float, float, float] = PAPER_E
    h_max: float = H_MAX
    f_c: float = BANDWIDTH_HZ

    def record(self) -> dict[str, Any]:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


@dataclass(frozen=True)
class StudyPoint:
    """One simulation: ``arm`` (a registry name), loop ``radius`` [m], loop speed ``vmax`` [m/s], ``stiffness``
    factor on the arm's default drive stiffness (``inf``: the rigid reference)."""

    arm: str
    radius: float
    vmax: float
    stiffness: float

    @property
    def key(self) -> str:
        """A stable name for the point (table rows, Dask keys, resume): exact floats by ``repr``."""
        return f"{self.arm}|{self.radius!r}|{self.vmax!r}|{self.stiffness!r}"


@dataclass(frozen=True)
class Run:
    """Everything one evaluation computed."""

    point: StudyPoint
    plan: Plan
    arm: Arm
    drives: DriveParameters
    pd: MotorPD
    reference: Reference
    motion: Motion
    measures: TrackingMeasures


@functools.cache
def cached_arm(name: str) -> Arm:
    """The arm ``name`` at its default base, loaded once per process (simulations never modify it)."""
    return load_arm(name)


def start_configuration(plan: Plan, arm: Arm) -> Any:
    """(nq,) the arm's configuration at the start of the plan (the pipeline's IK at t = 0)."""
    samples = plan.sample(np.array([0.0]))
    return solve_arm(plan, samples, arm, validate=False, enforce_limits=False).motion.q[0]


def run_point(point: StudyPoint, settings: StudySettings = StudySettings()) -> Run:
    """Plan, simulate and measure ``point`` (raises the pipeline's errors, e.g. an unreachable loop)."""
    plan = plan_loop(settings.B, settings.M, settings.E, vmax=point.vmax, radius=point.radius)
    arm = cached_arm(point.arm)
    q0 = start_configuration(plan, arm)
    drives = default_drives(arm, q0)
    drives = drives.scaled(point.stiffness) if point.stiffness != 1.0 else drives
    pd = MotorPD.bandwidth(drives.B, settings.f_c)
    h = stable_step(arm, drives, pd, q0, settings.h_max)
    grid = make_grid(plan.timing.t_e, acceleration_jumps(plan), h)
    reference = build_reference(plan, arm, grid)
    motion = simulate(reference, arm.model, drives, pd)
    return Run(point, plan, arm, drives, pd, reference, motion, measure(plan, arm, reference, motion))


def evaluate(point: StudyPoint, settings: StudySettings = StudySettings()) -> dict[str, Any]:
    """One table row for ``point``: its parameters and measures (``status`` "ok"), or ``status`` the error's message
    and NaN measures when the pipeline refuses the point (e.g. a loop the arm cannot reach)."""
    row: dict[str, Any] = {name: getattr(point, name) for name in POINT_COLUMNS}
    try:
        run = run_point(point, settings)
    except LoopkinError as error:
        row.update({name: math.nan for name in RESULT_COLUMNS})
        row.update(status=f"error: {error}", steps=0, torque_joint="")
        return row
    m, g = run.measures, run.reference.grid
    inertia = link_inertias(run.arm, run.reference.q_d[0])
    f_min = math.inf if run.drives.rigid else float(run.drives.frequencies(inertia).min() / (2 * math.pi))
    row.update(status="ok", t_e=float(run.plan.timing.t_e), h=g.h_max, steps=int(sum(g.steps)), f_joint_min=f_min)
    row.update(asdict(m))
    return row
