"""The joint motion along a path as functions of u = v·t, which do not depend on the speed (:class:`UnitMotion`),
the sample grid of a fit (:func:`fit_times`), the closed-form speed bounds per sample and joint
(:func:`speed_bounds`), and a dry-run solve of a tool task before a search (:func:`dry_run`).

See :mod:`loopkin.feasibility.fit` for the scaling law these rest on.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from loopkin.dynamics import rnea_torques
from loopkin.fit_grid import FIT_SAMPLES
from loopkin.inputs import FloatArray
from loopkin.limits import JointLimits
from loopkin.paths.plan import Plan
from loopkin.pipeline import JointJerk, joint_jerk, smooth_breaks, solve_arm
from loopkin.robots import Arm

if TYPE_CHECKING:
    from loopkin.ik.tasks import Orientation

#: At least this many samples on each smooth piece of the path.
MIN_PER_PIECE = 40


@dataclass(frozen=True)
class UnitMotion:
    """The joint motion along the path as functions of u = v·t [m], which do not depend on the speed v.

    ``u`` (N,) [m]; ``t_ref`` (N,) the times [s] at the reference speed ``v_ref`` [m/s]; ``q`` (N, nq) the
    configurations, ``position`` (N, nv) the joint positions [rad or m] (continuous joints unwrapped); ``dq`` q′
    (N, nv) [rad/m or m/m]; ``ddq`` q″ (N, nv) [rad/m² or 1/m]; ``dddq`` q‴ (N, nv) [rad/m³ or 1/m²], NaN when not
    computed; ``bias`` RNEA(q, q′, q″) − g(q) (N, nv) [N·s² or N·m·s²/m²]; ``gravity`` g(q) (N, nv) [N·m or N];
    ``point`` (N, 3) tool position in the world [m]; ``condition`` (N,) the position Jacobian's condition number;
    ``jumps``: the joint jerk object's acceleration jumps (at ``v_ref``), or None; ``ik`` the solver and
    ``orientation`` the task mode it was solved with.
    """

    u: FloatArray
    t_ref: FloatArray
    v_ref: float
    q: FloatArray
    position: FloatArray
    dq: FloatArray
    ddq: FloatArray
    dddq: FloatArray
    bias: FloatArray
    gravity: FloatArray
    point: FloatArray
    condition: FloatArray
    jumps: JointJerk | None = None
    ik: str = "analytic"
    orientation: str = "free"

    def __len__(self) -> int:
        return int(self.u.shape[0])


def unit_motion(
    plan: Plan,
    arm: Arm,
    t: FloatArray,
    branch: str | None = None,
    *,
    jerk: bool = False,
    ik: str | None = None,
    orientation: Orientation | str | None = None,
) -> UnitMotion:
    """Solve ``arm`` at times ``t`` (N,) [s] of ``plan`` (at its speed v_ref) and rescale to u = v_ref t; ``ik`` and
    ``orientation`` as for :func:`~loopkin.pipeline.solve_arm`."""
    v_ref = float(plan.v_max)
    samples = plan.sample(t)
    solution = solve_arm(
        plan, samples, arm, branch, validate=False, enforce_limits=False, ik=ik, orientation=orientation
    )
    m = solution.motion
    model, data = arm.model, arm.model.createData()
    zero = np.zeros(m.qd.shape)
    gravity = rnea_torques(model, data, m.q, zero, zero)  # g(q): RNEA at q̇ = q̈ = 0
    if jerk:
        jj = joint_jerk(plan, samples, arm, branch, ik=ik, orientation=orientation)
        dddq = jj.jerk / v_ref**3
    else:
        jj, dddq = None, np.full(m.qd.shape, np.nan)
    return UnitMotion(
        u=t * v_ref,
        t_ref=t,
        v_ref=v_ref,
        q=m.q,
        position=solution.joint_positions,
        dq=m.qd / v_ref,
        ddq=m.qdd / v_ref**2,
        dddq=dddq,
        bias=(solution.tau - gravity) / v_ref**2,
        gravity=gravity,
        point=samples.position,
        condition=solution.condition,
        jumps=jj,
        ik=solution.ik,
        orientation=solution.orientation_mode,
    )


def fit_times(plan: Plan, n: int = FIT_SAMPLES) -> tuple[FloatArray, FloatArray]:
    """``(N,)`` sample times [s] over ``plan`` and ``(N,)`` the index of the smooth piece each belongs to: uniform on
    each piece between :func:`~loopkin.pipeline.smooth_breaks`, both ends included, the start of a piece taken just
    inside it (1e-9 of the piece) so that both one-sided values at a join are seen."""
    breaks = smooth_breaks(plan)
    total = breaks[-1] - breaks[0]
    times, pieces = [], []
    for k in range(breaks.size - 1):
        lo, hi = breaks[k], breaks[k + 1]
        count = max(MIN_PER_PIECE, math.ceil(n * (hi - lo) / total))
        tk = np.linspace(lo, hi, count)
        if k > 0:
            tk[0] = lo + 1e-9 * (hi - lo)
        times.append(tk)
        pieces.append(np.full(count, k))
    return np.concatenate(times), np.concatenate(pieces)


def speed_bounds(m: UnitMotion, limits: JointLimits) -> dict[str, FloatArray]:
    """Per quantity, ``(N, nv)`` the largest speed [m/s] at which each sample and joint stays within its limit
    (``inf`` where the quantity does not grow with speed; 0 for effort where gravity alone exceeds the limit)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        bounds = {
            "velocity": limits.velocity / np.abs(m.dq),
            "acceleration": np.sqrt(limits.acceleration / np.abs(m.ddq)),
        }
        if np.isfinite(limits.jerk).any():
            bounds["jerk"] = np.cbrt(limits.jerk / np.abs(m.dddq))
        b, g = m.bias, m.gravity
        room = limits.effort - np.sign(b) * g  # |v² b + g| ≤ τ_max on the side v² b pushes towards
        effort = np.sqrt(np.maximum(room, 0.0) / np.abs(b))
        effort[np.abs(g) > limits.effort] = 0.0
    for value in bounds.values():
        value[np.isnan(value)] = np.inf  # 0/0: q′ = 0 with an infinite limit
    effort[np.isnan(effort)] = np.inf
    bounds["effort"] = effort
    return bounds


def dry_run(
    plan: Plan,
    arm: Arm,
    branch: str | None = None,
    *,
    ik: str | None = None,
    orientation: Orientation | str | None = None,
) -> None:
    """A dry run of the tool task: solve ``plan``'s first sample on ``arm`` and let the solver refuse a task the arm
    cannot take, before a fit or a search spends its time on it.

    Parameters
    ----------
    plan : Plan
        The path (any speed).
    arm : Arm
        The arm on its base.
    branch, ik, orientation
        As for :func:`~loopkin.pipeline.solve_arm`.

    Raises
    ------
    InvalidInput
        The solver's own refusal: a closed form the arm lacks, more task rows than joints, joints to hold that the
        task does not leave. A motion that merely fails at the first sample
        (:class:`~loopkin.errors.TrajectoryError`) is not raised: the fit or the search reports it.

    Examples
    --------
    >>> from loopkin.robots import load_arm
    >>> from loopkin.trajectory import plan_loop
    >>> dry_run(plan_loop((0.5, 0.5, 1), (0.54, 0.53, 1), (0.54, 0.5, 1), vmax=0.25, delta=0.02),
    ...         load_arm("scara"))  # nothing raised: the SCARA takes the free-orientation task
    """
    from loopkin.errors import TrajectoryError

    with contextlib.suppress(TrajectoryError):
        solve_arm(
            plan,
            plan.sample(np.array([0.0])),
            arm,
            branch,
            validate=False,
            enforce_limits=False,
            ik=ik,
            orientation=orientation,
        )
