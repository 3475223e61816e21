"""How fast: the fastest feasible speed of an arm on a path in closed form (:func:`fit`), the limit that binds it
and each joint's utilisation at it. What it returns (:class:`~loopkin.feasibility.fit_result.Fit`, its
:class:`~loopkin.feasibility.fit_result.Binding`, their records) is in :mod:`~loopkin.feasibility.fit_result`; the
refinement of the sampled minimum between the samples in :mod:`~loopkin.feasibility.refine`.

**The scaling law.** For a fixed path geometry every segment time scales as 1/v_max (Eqs. 7-14: t_BM = 105 Δs /
(64 v_max), p ∝ v_max⁹, ω = v_max/R), so the tool position at speed v and time t is x(u) with u = v t fixed. Then
the joint positions q(u) do not depend on v, q̇ = v q′(u), q̈ = v² q″(u), q‴ = v³ q‴(u) (primes: d/du) and

    τ = v² (M(q) q″ + C(q, q′) q′) + g(q) = v² (RNEA(q, q′, q″) − g(q)) + g(q),

quadratic in v per sample and joint. So the largest v for which every joint stays within its limits is a minimum
over samples and joints of closed-form bounds:

    velocity      v ≤ q̇_max / |q′|             acceleration  v ≤ sqrt(q̈_max / |q″|)
    jerk          v ≤ cbrt(q‴_max / |q‴|)      effort        v ≤ sqrt((τ_max − sign(b) g) / |b|),  b = RNEA − g

(the effort bound solves the quadratic |v² b + g| ≤ τ_max; where |g| > τ_max gravity alone breaks the limit and no
speed is feasible). Position limits do not depend on v: they hold at every speed or at none. Where the path's
acceleration jumps (T1 and T2 of the paper's loop) a joint's q̈ jumps too and its jerk is an impulse: with a finite
jerk limit that joint is infeasible at any speed, however slow (``jerk_impulses="infeasible"``, the default); with
``jerk_impulses="ignore"`` the jerk limit is applied between the jumps only, and the result says so.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from loopkin.errors import InvalidInput
from loopkin.feasibility.fit_result import Binding, Fit
from loopkin.feasibility.motion import UnitMotion, fit_times, speed_bounds, unit_motion
from loopkin.feasibility.refine import concat_motions, refined_motions
from loopkin.fit_grid import DEFAULT_JERK_IMPULSES, FIT_SAMPLES, JERK_IMPULSES
from loopkin.inputs import FloatArray, renamed_keyword
from loopkin.limits import JointLimits
from loopkin.paths.plan import Plan
from loopkin.robots import Arm

if TYPE_CHECKING:
    from loopkin.ik.tasks import Orientation

#: The fitted speed is the exact minimum rounded down by this relative amount, so that ``solve`` — computing the same
#: numbers through a different sequence of floating-point operations — passes at it.
ROUND_DOWN = 1e-10
#: Relative accuracy of the fitted speed: the velocity, acceleration and effort bounds are closed forms of the
#: chain's exact q′, q″ (round-off ~1e-14); a jerk bound inherits the ~1e-8 relative error of the joint-jerk
#: differences (:data:`loopkin.pipeline.JERK_STEP`), i.e. ~3e-9 in v (cube root).
ACCURACY = {"velocity": 1e-12, "acceleration": 1e-12, "effort": 1e-12, "jerk": 1e-8, "position": 0.0}

QUANTITY_ORDER = {"velocity": 1, "acceleration": 2, "jerk": 3, "effort": 2}  # power of v in each quantity


def _with_limits(arm: Arm, limits: JointLimits | None) -> JointLimits:
    return arm.limits if limits is None else limits


def _utilisation(m: UnitMotion, limits: JointLimits, v: float, impulsive: Any) -> dict[str, dict[str, float | None]]:
    scaled = {
        "velocity": v * m.dq,
        "acceleration": v**2 * m.ddq,
        "jerk": v**3 * m.dddq,
        "effort": v**2 * m.bias + m.gravity,
    }
    finite = np.isfinite(limits.upper) & np.isfinite(limits.lower)
    upper, lower = np.where(finite, limits.upper, 1.0), np.where(finite, limits.lower, -1.0)
    centre, half = (upper + lower) / 2, np.where(finite, (upper - lower) / 2, np.inf)
    out: dict[str, dict[str, float | None]] = {}
    for j, name in enumerate(limits.names):
        row: dict[str, float | None] = {}
        row["position"] = float(np.abs(m.position[:, j] - centre[j]).max() / half[j]) if np.isfinite(half[j]) else None
        for quantity, values in scaled.items():
            limit = float(getattr(limits, quantity)[j])
            column = values[:, j]
            if quantity == "jerk" and (np.isnan(column).all() or not math.isfinite(limit)):
                row[quantity] = None
            elif quantity == "jerk" and impulsive is not None and bool(impulsive[:, j].any()):
                row[quantity] = math.inf  # an impulse
            else:
                row[quantity] = float(np.nanmax(np.abs(column)) / limit) if math.isfinite(limit) else None
        out[name] = row
    return out


def check_jerk_impulses(jerk_impulses: str) -> None:
    """:class:`InvalidInput` naming ``jerk_impulses`` unless it is one of :data:`JERK_IMPULSES`."""
    if jerk_impulses not in JERK_IMPULSES:
        raise InvalidInput("jerk_impulses", f"{jerk_impulses!r}", "'infeasible' or 'ignore'")


@renamed_keyword("samples", "fit_samples")
def fit(
    plan: Plan,
    arm: Arm,
    branch: str | None = None,
    *,
    limits: JointLimits | None = None,
    fit_samples: int = FIT_SAMPLES,
    refine: bool = True,
    jerk_impulses: str = DEFAULT_JERK_IMPULSES,
    ik: str | None = None,
    orientation: Orientation | str | None = None,
) -> Fit:
    """The fastest feasible speed of ``arm`` along ``plan``'s path (any speed: the geometry is what counts).

    Parameters
    ----------
    plan : Plan
        The corner or polyline, planned at any speed.
    arm : Arm
        From :func:`~loopkin.robots.load_arm` or :func:`~loopkin.arms.urdf.load_urdf_arm`.
    branch : str, optional
        IK branch, as for :func:`~loopkin.pipeline.solve_arm`.
    limits : JointLimits, optional
        Default the arm's (velocity [rad/s or m/s], acceleration, jerk, effort [N·m or N]).
    fit_samples : int
        Size of the u-grid (:func:`fit_times`, default 1500; ``samples``: its old name, deprecated).
    refine : bool
        Refine the smallest local minima of the sampled bound between their neighbouring samples (scipy's
        bounded Brent).
    jerk_impulses : str
        ``"infeasible"`` (a jerk-limited joint whose acceleration jumps makes every speed infeasible) or
        ``"ignore"`` (the jerk limit applies between the jumps only).
    ik, orientation
        The IK and the tool task, as for :func:`~loopkin.pipeline.solve_arm`.

    Returns
    -------
    Fit
        ``v_max`` [m/s] (None when no speed is feasible), ``cycle_time`` [s], ``binding`` (joint, quantity, time,
        value, limit) and the ``utilisation`` of every limit at ``v_max``.

    Raises
    ------
    InvalidInput
        An unknown ``jerk_impulses`` value, too few samples, or an IK the arm does not have for the task.
    UnreachablePoint, SingularConfiguration, BranchLost
        As :func:`~loopkin.pipeline.solve_arm`: the path itself is out of reach or singular.

    Examples
    --------
    >>> import loopkin
    >>> from loopkin.feasibility import fit
    >>> from loopkin.robots import load_arm
    >>> plan = loopkin.plan_loop((0.5, 0.5, 1), (0.54, 0.53, 1), (0.54, 0.5, 1), vmax=0.25, delta=0.02)
    >>> fastest = fit(plan, load_arm("scara"))
    >>> round(fastest.v_max, 5), fastest.binding.joint, fastest.binding.quantity
    (0.77431, 'theta1', 'effort')
    """
    check_jerk_impulses(jerk_impulses)
    limits = _with_limits(arm, limits)
    jerk = bool(np.isfinite(limits.jerk).any())
    t, piece = fit_times(plan, fit_samples)
    task: dict[str, Any] = {"ik": ik, "orientation": orientation}
    m = unit_motion(plan, arm, t, branch, jerk=jerk, **task)
    v_ref, duration = m.v_ref, plan.duration
    names = limits.names
    notes: list[str] = []

    def infeasible(binding: Binding, ignoring: float | None = None) -> Fit:
        util: dict[str, dict[str, float | None]] = {n: {} for n in names}
        return Fit(
            arm=arm.name,
            base=arm.base,
            v_max=0.0,
            cycle_time=math.inf,
            binding=binding,
            utilisation=util,
            feasible=False,
            sampled_v_max=0.0,
            accuracy=0.0,
            samples=len(m),
            limits=limits,
            v_max_ignoring_impulses=ignoring,
            notes=tuple(notes),
            max_condition=float(m.condition.max()),
            ik=m.ik,
            orientation=m.orientation,
        )

    def at_no_speed(out: Any, quantity: str, value: FloatArray, bound: FloatArray, reason: str) -> Fit:
        """No speed is feasible: the first sample and joint where ``out`` (N, nv) holds, its ``value`` against the
        signed ``bound`` (N, nv)."""
        i, j = np.argwhere(out)[0]
        return infeasible(
            Binding(
                names[j],
                quantity,
                math.inf,
                float(m.u[i]),
                float(value[i, j]),
                float(bound[i, j]),
                m.point[i],
                reason=reason,
            )
        )

    # Position limits hold at every speed or at none.
    low, high = m.position < limits.lower, m.position > limits.upper
    if (low | high).any():
        return at_no_speed(
            low | high,
            "position",
            m.position,
            np.where(low, limits.lower, limits.upper),
            "a joint leaves its position range: no speed is feasible",
        )
    # Gravity alone.
    heavy = np.abs(m.gravity) > limits.effort
    if heavy.any():
        return at_no_speed(
            heavy,
            "effort",
            m.gravity,
            np.copysign(limits.effort, m.gravity),
            "gravity alone exceeds the effort limit: no speed is feasible",
        )
    impulsive = None
    if jerk and m.jumps is not None:
        impulsive = m.jumps.impulsive & np.isfinite(limits.jerk)[None, :]
        if impulsive.any():
            if jerk_impulses == "ignore":
                notes.append(
                    "jerk limit applied between the acceleration jumps only (jerk_impulses='ignore'); at "
                    f"t_ref = {np.round(m.jumps.jump_times, 6).tolist()} s the jerk is an impulse"
                )
            else:
                ignoring = fit(
                    plan,
                    arm,
                    branch,
                    limits=limits,
                    fit_samples=fit_samples,
                    refine=refine,
                    jerk_impulses="ignore",
                    **task,
                )
                k, j = np.argwhere(impulsive)[0]
                t_jump = float(m.jumps.jump_times[k])
                point = plan.sample(np.array([t_jump])).position[0]
                reason = (
                    "the acceleration jumps here (an impulse in jerk, not a large number) while the joint has a "
                    "jerk limit: no speed is feasible; a corner whose acceleration is continuous avoids it"
                )
                jump = float(m.jumps.jumps[k, j]) / v_ref**2
                return infeasible(
                    Binding(
                        names[j],
                        "jerk",
                        math.inf,
                        t_jump * v_ref,
                        jump,
                        float(limits.jerk[j]),
                        point,
                        impulse=True,
                        reason=reason + f" (q″ jumps by {jump:.6g} /m²)",
                    ),
                    ignoring=ignoring.v_max,
                )

    def smallest(bounds: Mapping[str, FloatArray]) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(N,) smallest bound per sample, (N,) its joint, (N,) its quantity index."""
        keys = list(bounds)
        stack = np.stack([bounds[k] for k in keys])  # (Q, N, nv)
        flat = stack.transpose(1, 0, 2).reshape(stack.shape[1], -1)
        which = flat.argmin(axis=1)
        return flat.min(axis=1), which % stack.shape[2], which // stack.shape[2]

    bounds = speed_bounds(m, limits)
    per_sample, _, _ = smallest(bounds)
    if not np.isfinite(per_sample).any():
        raise InvalidInput(
            "limits",
            f"no finite limit of {arm.name} grows with speed along this path",
            "a velocity, acceleration, jerk or effort limit",
        )
    sampled = float(per_sample.min())
    parts = [m]
    if refine:
        parts += refined_motions(plan, arm, branch, limits, jerk, task, m, piece, per_sample)
    every = concat_motions(parts)
    bounds = speed_bounds(every, limits)
    per_sample, joint, quantity = smallest(bounds)
    i = int(per_sample.argmin())
    v_star = float(per_sample[i])
    v_max = v_star * (1.0 - ROUND_DOWN)
    j, qname = int(joint[i]), list(bounds)[int(quantity[i])]
    value = {
        "velocity": v_star * every.dq,
        "acceleration": v_star**2 * every.ddq,
        "jerk": v_star**3 * every.dddq,
        "effort": v_star**2 * every.bias + every.gravity,
    }[qname][i, j]
    binding = Binding(
        names[j],
        qname,
        float(every.u[i]) / v_max,
        float(every.u[i]),
        float(value),
        math.copysign(float(getattr(limits, qname)[j]), value),
        every.point[i],
    )
    return Fit(
        arm=arm.name,
        base=arm.base,
        v_max=v_max,
        cycle_time=duration * v_ref / v_max,
        binding=binding,
        utilisation=_utilisation(every, limits, v_max, impulsive if jerk_impulses == "ignore" else None),
        feasible=True,
        sampled_v_max=sampled,
        accuracy=max(ACCURACY[qname], ROUND_DOWN),
        samples=len(m),
        limits=limits,
        notes=tuple(notes),
        max_condition=float(every.condition.max()),
        ik=m.ik,
        orientation=m.orientation,
    )
