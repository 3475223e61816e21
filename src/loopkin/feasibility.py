"""How fast, where, and which corner: the fastest feasible speed in closed form (:func:`fit`), the base placement
that maximises it (:func:`place`) and the corner strategies compared (:func:`compare`).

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

import contextlib
import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from loopkin.dynamics import rnea_torques
from loopkin.errors import InvalidInput
from loopkin.geometry import polyline_distance
from loopkin.inputs import FloatArray
from loopkin.limits import JointLimits
from loopkin.paths.plan import Plan
from loopkin.paths.strategies import compare_names, compare_variants
from loopkin.pipeline import JointJerk, joint_jerk, smooth_breaks, solve_arm
from loopkin.robots import Arm

if TYPE_CHECKING:
    from loopkin.arms.base import ArmSpec
    from loopkin.ik.tasks import Orientation

#: Samples of u along the whole path for the closed-form bounds (more on longer pieces, at least
#: :data:`MIN_PER_PIECE` on each smooth piece, both ends of each piece included from their own side).
FIT_SAMPLES = 1500
#: How :func:`fit` treats jerk impulses (acceleration jumps on a jerk-limited joint).
JERK_IMPULSES = ("infeasible", "ignore")
MIN_PER_PIECE = 40
#: Local minima of the sampled bound within this factor of the smallest are refined between their neighbours.
REFINE_WITHIN = 1.02
#: At most this many of them.
REFINE_MAX = 6
#: Brent's tolerance on u when refining, as a fraction of the bracket (two samples wide). The bound is smooth at its
#: minimum, so an error δu in u moves v by O(δu²): far below 1e-12 relative.
REFINE_XTOL = 1e-9
#: The fitted speed is the exact minimum rounded down by this relative amount, so that ``solve`` — computing the same
#: numbers through a different sequence of floating-point operations — passes at it.
ROUND_DOWN = 1e-10
#: Relative accuracy of the fitted speed: the velocity, acceleration and effort bounds are closed forms of the
#: chain's exact q′, q″ (round-off ~1e-14); a jerk bound inherits the ~1e-8 relative error of the joint-jerk
#: differences (:data:`loopkin.pipeline.JERK_STEP`), i.e. ~3e-9 in v (cube root).
ACCURACY = {"velocity": 1e-12, "acceleration": 1e-12, "effort": 1e-12, "jerk": 1e-8, "position": 0.0}

QUANTITY_ORDER = {"velocity": 1, "acceleration": 2, "jerk": 3, "effort": 2}  # power of v in each quantity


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
    plan: Plan, arm: Arm, t: FloatArray, branch: str | None = None, *, jerk: bool = False, ik: str | None = None,
    orientation: Orientation | str | None = None,
) -> UnitMotion:  # fmt: skip
    """Solve ``arm`` at times ``t`` (N,) [s] of ``plan`` (at its speed v_ref) and rescale to u = v_ref t; ``ik`` and
    ``orientation`` as for :func:`~loopkin.pipeline.solve_arm`."""
    v_ref = float(plan.v_max)
    samples = plan.sample(t)
    solution = solve_arm(plan, samples, arm, branch, validate=False, enforce_limits=False, ik=ik,
                         orientation=orientation)  # fmt: skip
    m = solution.motion
    model, data = arm.model, arm.model.createData()
    zero = np.zeros(m.qd.shape)
    gravity = rnea_torques(model, data, m.q, zero, zero)  # g(q): RNEA at q̇ = q̈ = 0
    if jerk:
        jj = joint_jerk(plan, samples, arm, branch, ik=ik, orientation=orientation)
        dddq = jj.jerk / v_ref**3
    else:
        jj, dddq = None, np.full(m.qd.shape, np.nan)
    return UnitMotion(u=t * v_ref, t_ref=t, v_ref=v_ref, q=m.q, position=solution.joint_positions, dq=m.qd / v_ref,
                      ddq=m.qdd / v_ref**2, dddq=dddq,
                      bias=(solution.tau - gravity) / v_ref**2, gravity=gravity, point=samples.position,
                      condition=solution.condition, jumps=jj, ik=solution.ik,
                      orientation=solution.orientation_mode)  # fmt: skip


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


def _with_limits(arm: Arm, limits: JointLimits | None) -> JointLimits:
    return arm.limits if limits is None else limits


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


@dataclass(frozen=True)
class Binding:
    """The limit that binds the fitted speed: ``joint``, ``quantity``, time ``t`` [s] at that speed, ``u`` = v t [m],
    ``value`` (signed, at that speed) and ``limit`` (the signed bound it reaches), tool ``point`` (3,) [m].
    ``impulse`` is true when it is a jerk impulse at an acceleration jump (``value`` is then the jump in q̈)."""

    joint: str
    quantity: str
    t: float
    u: float
    value: float
    limit: float
    point: FloatArray
    impulse: bool = False
    reason: str = ""

    def record(self) -> dict[str, Any]:
        out: dict[str, Any] = {"joint": self.joint, "quantity": self.quantity, "t": _finite(self.t), "u": self.u,
                               "value": _finite(self.value), "limit": _finite(self.limit),
                               "point": self.point.tolist()}  # fmt: skip
        if self.impulse:
            out["impulse"] = True
        if self.reason:
            out["reason"] = self.reason
        return out


def _finite(x: float) -> float | None:
    """JSON has no inf: unbounded or undefined numbers are null."""
    return float(x) if math.isfinite(x) else None


@dataclass(frozen=True)
class Fit:
    """The fastest feasible speed of one arm on one path.

    ``v_max`` [m/s] (0 when no speed is feasible: ``feasible`` false, ``binding.reason`` says why); ``cycle_time``
    [s] the path's duration at ``v_max`` (inf when infeasible); ``binding`` the limit that binds it;
    ``utilisation`` joint → quantity → peak / limit at ``v_max`` (position: the largest |q − centre| / half-range;
    None where the limit is infinite); ``sampled_v_max`` the minimum over the samples before refinement (the
    refinement found the true minimum between samples, ``sampled_v_max ≥ v_max``); ``accuracy`` the relative
    accuracy of ``v_max``; ``v_max_ignoring_impulses`` the speed the limits allow between the acceleration jumps
    when jerk impulses make the path infeasible (else None); ``notes`` say how jerk was treated; ``ik`` and
    ``orientation`` the IK solver and tool task mode the motion was solved with.
    """

    arm: str
    base: pin.SE3
    v_max: float
    cycle_time: float
    binding: Binding
    utilisation: Mapping[str, Mapping[str, float | None]]
    feasible: bool
    sampled_v_max: float
    accuracy: float
    samples: int
    limits: JointLimits
    v_max_ignoring_impulses: float | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)
    max_condition: float = math.nan
    ik: str = "analytic"
    orientation: str = "free"

    def record(self) -> dict[str, Any]:
        """The ``loopkin fit --json`` document (SI units); other tools read ``v_max``, ``cycle_time``, ``binding``,
        ``utilisation``, ``arm``, ``base``."""
        return {
            "arm": self.arm,
            "base": base_record(self.base),
            "v_max": self.v_max,
            "cycle_time": _finite(self.cycle_time),
            "feasible": self.feasible,
            "binding": self.binding.record(),
            "utilisation": {
                j: {q: None if r is None else _finite(r) for q, r in u.items()} for j, u in self.utilisation.items()
            },
            "sampled_v_max": _finite(self.sampled_v_max),
            "accuracy": self.accuracy,
            "samples": self.samples,
            "v_max_ignoring_impulses": self.v_max_ignoring_impulses,
            "max_condition": _finite(self.max_condition),
            "limits_sources": dict(self.limits.sources),
            "notes": list(self.notes),
            "ik": self.ik,
            "orientation": self.orientation,
        }


def base_record(base: pin.SE3) -> dict[str, Any]:
    """A base as ``xyz`` [m], ``yaw`` [rad] (when it is a turn about z, else None), the ``option`` for ``--base``
    and the 4×4 ``homogeneous`` world_from_base."""
    rotation, xyz = np.asarray(base.rotation), np.asarray(base.translation)
    yaw = math.atan2(rotation[1, 0], rotation[0, 0])
    c, s = math.cos(yaw), math.sin(yaw)
    pure = bool(np.allclose(rotation, [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]], atol=1e-12))
    option = ",".join(f"{x:.6g}" for x in [*xyz, yaw]) if pure else None
    return {"xyz": xyz.tolist(), "yaw": yaw if pure else None, "option": option,
            "homogeneous": np.asarray(base.homogeneous).tolist()}  # fmt: skip


def _utilisation(m: UnitMotion, limits: JointLimits, v: float, impulsive: Any) -> dict[str, dict[str, float | None]]:
    scaled = {"velocity": v * m.dq, "acceleration": v**2 * m.ddq, "jerk": v**3 * m.dddq,
              "effort": v**2 * m.bias + m.gravity}  # fmt: skip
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


class _Evaluator:
    """The smallest speed bound at one u inside a smooth piece (one extra solve per call): Brent's objective."""

    def __init__(self, plan: Plan, arm: Arm, branch: str | None, limits: JointLimits, jerk: bool, task: Any) -> None:
        self.plan, self.arm, self.branch, self.limits, self.jerk, self.task = plan, arm, branch, limits, jerk, task
        self.points: list[UnitMotion] = []

    def motion(self, u: float) -> UnitMotion:
        m = unit_motion(self.plan, self.arm, np.array([u / self.plan.v_max]), self.branch, jerk=self.jerk,
                        **self.task)  # fmt: skip
        self.points.append(m)
        return m

    def __call__(self, u: float) -> float:
        bounds = speed_bounds(self.motion(u), self.limits)
        return float(min(b.min() for b in bounds.values()))


def _concat(parts: Sequence[UnitMotion]) -> UnitMotion:
    first = parts[0]
    names = ("u", "t_ref", "q", "position", "dq", "ddq", "dddq", "bias", "gravity", "point", "condition")
    cat = {name: np.concatenate([getattr(p, name) for p in parts]) for name in names}
    return UnitMotion(v_ref=first.v_ref, jumps=first.jumps, ik=first.ik, orientation=first.orientation, **cat)


def fit(
    plan: Plan,
    arm: Arm,
    branch: str | None = None,
    *,
    limits: JointLimits | None = None,
    samples: int = FIT_SAMPLES,
    refine: bool = True,
    jerk_impulses: str = "infeasible",
    ik: str | None = None,
    orientation: Orientation | str | None = None,
) -> Fit:
    """The fastest feasible speed of ``arm`` along ``plan``'s path (any speed: the geometry is what counts).

    ``limits`` default to the arm's; ``samples`` sets the u-grid (:func:`fit_times`); ``refine`` refines the
    smallest local minima of the sampled bound between their neighbouring samples (scipy's bounded Brent);
    ``jerk_impulses`` is ``"infeasible"`` (a jerk-limited joint whose acceleration jumps makes every speed
    infeasible) or ``"ignore"`` (the jerk limit applies between the jumps only); ``ik`` and ``orientation`` (the
    tool task) as for :func:`~loopkin.pipeline.solve_arm`.
    """
    from scipy.optimize import minimize_scalar

    if jerk_impulses not in JERK_IMPULSES:
        raise InvalidInput("jerk_impulses", f"{jerk_impulses!r}", "'infeasible' or 'ignore'")
    limits = _with_limits(arm, limits)
    jerk = bool(np.isfinite(limits.jerk).any())
    t, piece = fit_times(plan, samples)
    task: dict[str, Any] = {"ik": ik, "orientation": orientation}
    m = unit_motion(plan, arm, t, branch, jerk=jerk, **task)
    v_ref, duration = m.v_ref, plan.duration
    names = limits.names
    notes: list[str] = []

    def infeasible(binding: Binding, ignoring: float | None = None) -> Fit:
        util: dict[str, dict[str, float | None]] = {n: {} for n in names}
        return Fit(arm=arm.name, base=arm.base, v_max=0.0, cycle_time=math.inf, binding=binding, utilisation=util,
                   feasible=False, sampled_v_max=0.0, accuracy=0.0, samples=len(m), limits=limits,
                   v_max_ignoring_impulses=ignoring, notes=tuple(notes), max_condition=float(m.condition.max()),
                   ik=m.ik, orientation=m.orientation)  # fmt: skip

    # Position limits hold at every speed or at none.
    low, high = m.position < limits.lower, m.position > limits.upper
    if (low | high).any():
        i, j = np.argwhere(low | high)[0]
        bound = limits.lower[j] if low[i, j] else limits.upper[j]
        return infeasible(
            Binding(
                names[j],
                "position",
                math.inf,
                float(m.u[i]),
                float(m.position[i, j]),
                float(bound),
                m.point[i],
                reason="a joint leaves its position range: no speed is feasible",
            )
        )
    # Gravity alone.
    heavy = np.abs(m.gravity) > limits.effort
    if heavy.any():
        i, j = np.argwhere(heavy)[0]
        g = float(m.gravity[i, j])
        return infeasible(
            Binding(
                names[j],
                "effort",
                math.inf,
                float(m.u[i]),
                g,
                math.copysign(limits.effort[j], g),
                m.point[i],
                reason="gravity alone exceeds the effort limit: no speed is feasible",
            )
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
                ignoring = fit(plan, arm, branch, limits=limits, samples=samples, refine=refine,
                               jerk_impulses="ignore", **task)  # fmt: skip
                k, j = np.argwhere(impulsive)[0]
                t_jump = float(m.jumps.jump_times[k])
                point = plan.sample(np.array([t_jump])).position[0]
                reason = (
                    "the acceleration jumps here (an impulse in jerk, not a large number) while the joint has a "
                    "jerk limit: no speed is feasible; a corner whose acceleration is continuous avoids it"
                )
                jump = float(m.jumps.jumps[k, j]) / v_ref**2
                return infeasible(Binding(names[j], "jerk", math.inf, t_jump * v_ref, jump, float(limits.jerk[j]),
                                          point, impulse=True, reason=reason + f" (q″ jumps by {jump:.6g} /m²)"),
                                  ignoring=ignoring.v_max)  # fmt: skip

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
        raise InvalidInput("limits", f"no finite limit of {arm.name} grows with speed along this path",
                           "a velocity, acceleration, jerk or effort limit")  # fmt: skip
    sampled = float(per_sample.min())
    parts = [m]
    if refine:
        evaluate = _Evaluator(plan, arm, branch, limits, jerk, task)
        interior = (per_sample[1:-1] <= per_sample[:-2]) & (per_sample[1:-1] <= per_sample[2:])
        candidates = np.concatenate([[0], np.flatnonzero(interior) + 1, [len(m) - 1]])
        candidates = candidates[per_sample[candidates] <= REFINE_WITHIN * sampled]
        candidates = candidates[np.argsort(per_sample[candidates])][:REFINE_MAX]
        for i in candidates:
            lo_i, hi_i = max(i - 1, 0), min(i + 1, len(m) - 1)
            if piece[lo_i] != piece[i]:
                lo_i = i
            if piece[hi_i] != piece[i]:
                hi_i = i
            if hi_i == lo_i:
                continue
            lo, hi = float(m.u[lo_i]), float(m.u[hi_i])
            minimize_scalar(evaluate, bounds=(lo, hi), method="bounded",
                            options={"xatol": REFINE_XTOL * (hi - lo)})  # fmt: skip
        parts += evaluate.points
    every = _concat(parts)
    bounds = speed_bounds(every, limits)
    per_sample, joint, quantity = smallest(bounds)
    i = int(per_sample.argmin())
    v_star = float(per_sample[i])
    v_max = v_star * (1.0 - ROUND_DOWN)
    j, qname = int(joint[i]), list(bounds)[int(quantity[i])]
    value = {"velocity": v_star * every.dq, "acceleration": v_star**2 * every.ddq, "jerk": v_star**3 * every.dddq,
             "effort": v_star**2 * every.bias + every.gravity}[qname][i, j]  # fmt: skip
    binding = Binding(names[j], qname, float(every.u[i]) / v_max, float(every.u[i]), float(value),
                      math.copysign(float(getattr(limits, qname)[j]), value), every.point[i])  # fmt: skip
    return Fit(arm=arm.name, base=arm.base, v_max=v_max, cycle_time=duration * v_ref / v_max, binding=binding,
               utilisation=_utilisation(every, limits, v_max, impulsive if jerk_impulses == "ignore" else None),
               feasible=True, sampled_v_max=sampled, accuracy=max(ACCURACY[qname], ROUND_DOWN), samples=len(m),
               limits=limits, notes=tuple(notes), max_condition=float(every.condition.max()), ik=m.ik,
               orientation=m.orientation)  # fmt: skip


# --- Base placement ---------------------------------------------------------------------------------------------

#: Placements whose position Jacobian's condition number exceeds this anywhere along the path count as singular
#: (objective 0): near a singularity joint speeds blow up and the IK branch is ill-defined.
PLACE_CONDITION_LIMIT = 100.0
#: Samples of the fit inside the search (the best placements are re-fitted with :data:`FIT_SAMPLES` and refinement).
PLACE_SAMPLES = 300
OBJECTIVES = ("vmax", "manipulability")


@dataclass(frozen=True)
class Placement:
    """One base placement: ``xyz`` (3,) [m] and ``yaw`` [rad] (world_from_base = translation · Rz(yaw));
    ``score`` the objective (v_max [m/s] or the smallest manipulability |det J| [m³ or m³/rad…] along the path;
    0 where the path is unreachable, singular or outside the position limits); ``fit`` the full fit at it (None
    when not computed); ``reason`` why the score is 0, if it is."""

    xyz: FloatArray
    yaw: float
    score: float
    fit: Fit | None = None
    min_manipulability: float = math.nan
    reason: str = ""
    at_edge: tuple[str, ...] = ()

    @property
    def option(self) -> str:
        """The ``--base`` value of this placement."""
        return ",".join(f"{x:.6g}" for x in [*self.xyz, self.yaw])

    def record(self) -> dict[str, Any]:
        out: dict[str, Any] = {"xyz": self.xyz.tolist(), "yaw": self.yaw, "option": self.option, "score": self.score,
                               "min_manipulability": _finite(self.min_manipulability)}  # fmt: skip
        if self.fit is not None:
            out["fit"] = self.fit.record()
        if self.reason:
            out["reason"] = self.reason
        if self.at_edge:
            out["at_edge"] = list(self.at_edge)
        return out


@dataclass(frozen=True)
class PlaceResult:
    """What :func:`place` found for ``arm``: ``best`` placements (best first, each re-fitted in full), ``default``
    the arm's default base scored the same way; ``starts`` the local searches' end points (best first) and
    ``agreeing`` how many of them reached the best score to 1e-3 relative — the evidence that it is the best the
    search box holds (a best placement ``at_edge`` of the box says a larger box may hold a better one); ``bounds``
    (4, 2) the box searched (x, y, z [m], yaw [rad]); ``evaluations`` objective calls."""

    arm: str
    objective: str
    best: tuple[Placement, ...]
    default: Placement
    starts: tuple[Placement, ...]
    agreeing: int
    bounds: FloatArray
    evaluations: int

    @property
    def improved(self) -> bool:
        """Whether the best placement beats the default base (by more than 1e-6 relative)."""
        return self.best[0].score > self.default.score * (1 + 1e-6)

    def record(self) -> dict[str, Any]:
        """The ``loopkin place --json`` document."""
        return {"arm": self.arm, "objective": self.objective, "best": [p.record() for p in self.best],
                "default": self.default.record(), "improved": self.improved, "base": self.best[0].option,
                "starts": [p.record() for p in self.starts], "agreeing": self.agreeing,
                "bounds": self.bounds.tolist(), "evaluations": self.evaluations}  # fmt: skip


def min_manipulability(arm: Arm, q: FloatArray) -> float:
    """The smallest manipulability sqrt(det(J Jᵀ)) of the tool's position Jacobian J over configurations q (N, nq)
    [m³ for three revolute joints; units mix with prismatic ones] (Yoshikawa's measure)."""
    from loopkin.joint_motion import position_jacobians

    jac = position_jacobians(arm.model, arm.model.createData(), arm.tool_frame_id, q)
    det = np.linalg.det(jac @ jac.transpose(0, 2, 1))
    return float(np.sqrt(np.maximum(det, 0.0)).min())


def _score(
    plan: Plan, spec: ArmSpec, x: FloatArray, objective: str, *, branch: str | None, limits: Any, samples: int,
    full: bool = False, task: Mapping[str, Any],
) -> Placement:  # fmt: skip
    from loopkin.arms.registry import arm_from_spec
    from loopkin.errors import LoopkinError
    from loopkin.robots import base_pose

    xyz, yaw = np.array(x[:3], dtype=float), float(x[3])
    try:
        arm = arm_from_spec(spec, base_pose(xyz, yaw), limits=limits)
        result = fit(plan, arm, branch, samples=FIT_SAMPLES if full else samples, refine=full, **task)
    except LoopkinError as error:
        return Placement(xyz, yaw, 0.0, reason=str(error))
    if not result.feasible:
        return Placement(xyz, yaw, 0.0, result if full else None, reason=result.binding.reason)
    if result.max_condition > PLACE_CONDITION_LIMIT:
        reason = f"condition number {result.max_condition:.3g} > {PLACE_CONDITION_LIMIT:g}: too near a singularity"
        return Placement(xyz, yaw, 0.0, result if full else None, reason=reason)
    times, _ = fit_times(plan, samples)
    manip = (
        min_manipulability(arm, unit_motion(plan, arm, times, branch, **task).q) if objective != "vmax" or full else 0.0
    )
    score = result.v_max if objective == "vmax" else manip
    return Placement(xyz, yaw, score, result if full else None, min_manipulability=manip if manip else math.nan)


def place(
    plan: Plan,
    name: str | ArmSpec,
    *,
    objective: str = "vmax",
    around: pin.SE3 | None = None,
    reach: float = 0.15,
    yaw_range: float = math.pi / 2,
    branch: str | None = None,
    limits: Any = None,
    samples: int = PLACE_SAMPLES,
    popsize: int = 6,
    maxiter: int = 12,
    starts: int = 3,
    local_evaluations: int = 80,
    top: int = 3,
    seed: int = 0,
    ik: str | None = None,
    orientation: Orientation | str | None = None,
) -> PlaceResult:
    """Search the base of arm ``name`` (x, y, z within ``reach`` [m] of ``around`` — default the arm's default
    base — and yaw within ``yaw_range`` [rad] of its yaw) that maximises ``objective``: ``"vmax"`` (the fastest
    feasible speed, :func:`fit`) or ``"manipulability"`` (the smallest along the path); placements whose path is
    unreachable, leaves the position limits or passes within :data:`PLACE_CONDITION_LIMIT` of a singularity score 0.

    scipy's differential evolution (population ``popsize`` × 4, ``maxiter`` generations, Latin hypercube start with
    the default base as one member, seeded by ``seed``) explores the box; then bounded Nelder-Mead runs from the
    ``starts`` best distinct members (``local_evaluations`` calls each). The ``top`` best end points are re-fitted with
    :data:`FIT_SAMPLES` samples and refinement.

    ``name`` is a registry name or an :class:`~loopkin.arms.base.ArmSpec` (your own URDF, a changed home); ``ik``
    and ``orientation`` set the tool task as for :func:`~loopkin.pipeline.solve_arm`.
    """
    from scipy.optimize import differential_evolution, minimize
    from scipy.stats import qmc

    from loopkin.robots import arm_spec

    if objective not in OBJECTIVES:
        raise InvalidInput("objective", f"{objective!r}", " or ".join(OBJECTIVES))
    for parameter, value in (("reach", reach), ("yaw_range", yaw_range)):
        if not (math.isfinite(value) and value >= 0.0):
            raise InvalidInput(parameter, f"{value!r}", "a finite number >= 0")
    spec = arm_spec(name) if isinstance(name, str) else name
    name = spec.name
    task: dict[str, Any] = {"ik": ik, "orientation": orientation}
    centre_pose = spec.default_base if around is None else around
    centre_rotation = np.asarray(centre_pose.rotation)
    centre = np.array([*np.asarray(centre_pose.translation), math.atan2(centre_rotation[1, 0], centre_rotation[0, 0])])
    half = np.array([reach, reach, reach, yaw_range])
    bounds = np.column_stack([centre - half, centre + half])
    free = half > 0.0
    calls = 0

    def score(x: FloatArray, full: bool = False) -> Placement:
        nonlocal calls
        calls += 1
        return _score(plan, spec, x, objective, branch=branch, limits=limits, samples=samples, full=full, task=task)

    def negative(y: FloatArray) -> float:
        x = centre.copy()
        x[free] = y
        return -score(x).score

    default = score(centre, full=True)
    dims = int(free.sum())
    if dims == 0:
        return PlaceResult(name, objective, (default,), default, (default,), 1, bounds, calls)
    box = bounds[free]
    population = max(popsize * dims, 5)  # scipy needs at least 5 members
    init = qmc.scale(qmc.LatinHypercube(d=dims, seed=seed).random(population), box[:, 0], box[:, 1])
    init[0] = centre[free]
    found = differential_evolution(negative, box, init=init, maxiter=maxiter, seed=seed, polish=False, tol=1e-8)
    order = np.argsort(found.population_energies)
    chosen: list[FloatArray] = []
    for k in order:  # distinct starts: at least 5% of the box apart
        y = found.population[k]
        if found.population_energies[k] < 0 and all(np.abs((y - c) / (box[:, 1] - box[:, 0])).max() > 0.05
                                                    for c in chosen):  # fmt: skip
            chosen.append(y)
        if len(chosen) == starts:
            break
    ends: list[Placement] = []
    for y0 in chosen:
        local = minimize(negative, y0, method="Nelder-Mead", bounds=box,
                         options={"maxfev": local_evaluations, "xatol": 1e-5, "fatol": 1e-9})  # fmt: skip
        x = centre.copy()
        x[free] = local.x
        ends.append(score(x))
    ends.sort(key=lambda p: -p.score)
    if not ends:
        ends = [default]
    best_score = ends[0].score
    agreeing = sum(1 for p in ends if best_score > 0 and p.score >= best_score * (1 - 1e-3))

    def edges(p: Placement) -> tuple[str, ...]:
        x = np.array([*p.xyz, p.yaw])
        near = free & (np.minimum(x - bounds[:, 0], bounds[:, 1] - x) <= 1e-3 * (bounds[:, 1] - bounds[:, 0]))
        return tuple(n for n, e in zip(("x", "y", "z", "yaw"), near, strict=True) if e)

    refitted = (score(np.array([*p.xyz, p.yaw]), full=True) for p in ends[:top])
    best = tuple(sorted((dataclasses.replace(p, at_edge=edges(p)) for p in refitted), key=lambda p: -p.score))
    if default.score >= best[0].score * (1 - 1e-6):  # the default is as good (within 1e-6): keep it, say so
        best = (default, *best)
    return PlaceResult(name, objective, best, default, tuple(ends), agreeing, bounds, calls)


# --- The corner strategies compared -------------------------------------------------------------------------------

#: The corner strategies :func:`corner_plans` builds (issue 11's polylines), from the strategy registry
#: (:func:`loopkin.paths.strategies.compare_names`): the paper's loop, the loop with clothoid transitions
#: (continuous acceleration), a circular blend within a tolerance of the corner, an exact stop.
STRATEGIES = compare_names()


def corner_plans(
    points: Any, strategies: Sequence[str], *, v_max: float, delta: float | None = None,
    radius: float | None = None, tolerance: float | None = None, clothoid_length: float | None = None,
    jerk_max: float | None = None,
) -> tuple[dict[str, Plan], dict[str, str]]:  # fmt: skip
    """The plans of ``strategies`` (:data:`STRATEGIES`) through ``points`` (K ≥ 3, (K, 3) [m]) at ``v_max`` [m/s]:
    loops of Δ ``delta`` or radius ``radius`` (with clothoids of ``clothoid_length`` or peak jerk ``jerk_max`` for
    ``clothoid_loop``), blends within ``tolerance`` of the corner; and the strategies that cannot be planned there,
    with the planner's reason."""
    from loopkin.errors import LoopkinError
    from loopkin.paths.polyline import plan_polyline

    plans: dict[str, Plan] = {}
    missing: dict[str, str] = {}
    given: dict[str, float | None] = {"delta": delta, "radius": radius, "tolerance": tolerance,
                                      "clothoid_length": clothoid_length, "jerk_max": jerk_max}  # fmt: skip
    variants = compare_variants()
    for name in strategies:
        if name not in variants:
            raise InvalidInput("strategies", f"unknown strategy {name!r}", ", ".join(variants))
        corner, variant = variants[name]
        keywords = {k: given[k] for k in variant.keywords}
        try:
            plans[name] = plan_polyline(points, corner.name, v_max=v_max, transition=variant.transition, **keywords)
        except LoopkinError as error:
            missing[name] = str(error)
    return plans, missing


#: Samples over a compared plan (at least :data:`COMPARE_PER_SEGMENT` on its shortest segment).
COMPARE_SAMPLES = 2000
COMPARE_PER_SEGMENT = 20
#: The tool passes through the corner point when it comes this close [m] (round-off of the plan is ~1e-16 m).
PASS_TOL = 1e-9


def _refine_extremum(plan: Plan, t: FloatArray, values: FloatArray, f: Any, sign: float) -> float:
    """The extremum of ``f(t)`` (a scalar function of time) near the sampled extremum of ``values`` (sign +1: min,
    -1: max), refined by bounded Brent between its neighbouring samples."""
    from scipy.optimize import minimize_scalar

    i = int(np.argmin(sign * values))
    lo, hi = t[max(i - 1, 0)], t[min(i + 1, t.size - 1)]
    best = float(values[i])
    if hi > lo:
        found = minimize_scalar(lambda x: sign * f(x), bounds=(lo, hi), method="bounded",
                                options={"xatol": 1e-12 * max(1.0, plan.duration)})  # fmt: skip
        best = min(best, float(found.fun) * sign) if sign > 0 else max(best, float(found.fun) * sign)
    return best


@dataclass(frozen=True)
class Metrics:
    """One strategy on one arm at one speed ``v`` [m/s] (``speed``: "fastest" or "common").

    ``feasible``: within every limit (``violation`` names the first one left otherwise); ``cycle_time`` [s];
    ``corner_distance`` [m] the tool's closest approach to the corner point, ``passes_corner`` whether it passes
    through it (within :data:`PASS_TOL`); ``max_deviation`` [m] the largest distance from the sharp polyline;
    ``tool_acceleration`` / ``tool_jerk`` peaks [m/s², m/s³] between jumps; ``acceleration_jumps`` the largest jump
    of the tool acceleration [m/s²] (each an impulse in jerk) and ``jumps`` their number; per joint (name →)
    ``joint_acceleration``, ``joint_jerk`` peaks between jumps, ``joint_acceleration_jumps`` largest jump,
    ``torque`` peak [SI]; ``energy`` [J] = ∫ max(τ·q̇, 0) dt (motors never recover energy)."""

    arm: str
    strategy: str
    speed: str
    v: float
    feasible: bool
    violation: str
    cycle_time: float
    corner_distance: float
    passes_corner: bool
    max_deviation: float
    tool_acceleration: float
    tool_jerk: float
    acceleration_jumps: float
    jumps: int
    joint_acceleration: Mapping[str, float]
    joint_jerk: Mapping[str, float]
    joint_acceleration_jumps: Mapping[str, float]
    torque: Mapping[str, float]
    energy: float

    def record(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        return {k: (_finite(v) if isinstance(v, float) else v) for k, v in out.items()}


def strategy_metrics(
    plan: Plan, arm: Arm, corner: Any, *, strategy: str, speed: str, branch: str | None = None, ik: str | None = None,
    orientation: Orientation | str | None = None,
) -> Metrics:  # fmt: skip
    """:class:`Metrics` of ``plan`` (at its own speed) on ``arm``; ``corner`` (K, 3) the sharp polyline [m]; ``ik``
    and ``orientation`` as for :func:`~loopkin.pipeline.solve_arm`."""
    from loopkin.errors import JointLimitExceeded
    from loopkin.pipeline import check_limits

    corner = np.asarray(corner, dtype=float)
    duration = plan.duration
    dt = min(float(plan.shortest_segment) / COMPARE_PER_SEGMENT, duration / COMPARE_SAMPLES)
    samples = plan.sample_uniform(dt)
    t = samples.t
    solution = solve_arm(plan, samples, arm, branch, validate=False, enforce_limits=False, ik=ik,
                         orientation=orientation)  # fmt: skip
    jerk = joint_jerk(plan, samples, arm, branch, ik=ik, orientation=orientation)
    violation = ""
    try:
        check_limits(solution, jerk if np.isfinite(arm.limits.jerk).any() else None)
    except JointLimitExceeded as error:
        violation = f"{error.joint} {error.quantity}" + (" impulse" if math.isinf(error.value) else "")
    M = corner[1:-1]

    def to_corner(x: float) -> float:
        p = plan.sample(np.array([x])).position
        return float(np.linalg.norm(p[:, None, :] - M[None], axis=2).min())

    def off_line(x: float) -> float:
        return float(polyline_distance(plan.sample(np.array([x])).position, corner)[0])

    near = np.linalg.norm(samples.position[:, None, :] - M[None], axis=2).min(axis=1)
    corner_distance = _refine_extremum(plan, t, near, to_corner, +1.0)
    # Brent stops at ~1.5e-8 relative in t (scipy's bounded method), ~1e-9 m here; a corner met exactly at a join
    # (the loop's M at t_M1 and t_M2) is found there instead.
    breaks = smooth_breaks(plan)
    corner_distance = min(corner_distance, float(np.linalg.norm(
        plan.sample(breaks).position[:, None, :] - M[None], axis=2).min()))  # fmt: skip
    deviation = _refine_extremum(plan, t, polyline_distance(samples.position, corner), off_line, -1.0)
    jump_times = np.asarray(plan.acceleration_jumps, dtype=float)
    side = 1e-9 * float(plan.shortest_segment)
    if jump_times.size:
        before, after = plan.sample(jump_times), plan.sample(np.minimum(jump_times + side, duration))
        tool_jumps = np.linalg.norm(after.acceleration - before.acceleration, axis=1)
    else:
        tool_jumps = np.zeros(0)
    names = arm.limits.names
    m = solution.motion
    power = np.maximum(np.einsum("nj,nj->n", solution.tau, m.qd), 0.0)
    energy = float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t)))

    def per_joint(values: FloatArray) -> dict[str, float]:
        return {n: float(v) for n, v in zip(names, values, strict=True)}

    return Metrics(
        arm=arm.name, strategy=strategy, speed=speed, v=float(plan.v_max), feasible=not violation,
        violation=violation, cycle_time=duration, corner_distance=corner_distance,
        passes_corner=corner_distance <= PASS_TOL, max_deviation=deviation,
        tool_acceleration=float(np.linalg.norm(samples.acceleration, axis=1).max()),
        tool_jerk=float(np.linalg.norm(samples.jerk, axis=1).max()),
        acceleration_jumps=float(tool_jumps.max()) if tool_jumps.size else 0.0,
        jumps=int((tool_jumps > 1e-9 * max(1.0, float(np.abs(samples.acceleration).max()))).sum()),
        joint_acceleration=per_joint(np.abs(m.qdd).max(axis=0)), joint_jerk=per_joint(np.abs(jerk.jerk).max(axis=0)),
        joint_acceleration_jumps=per_joint(np.abs(jerk.jumps).max(axis=0) if jerk.jumps.size else np.zeros(len(names))),
        torque=per_joint(np.abs(solution.tau).max(axis=0)), energy=energy,
    )  # fmt: skip


@dataclass(frozen=True)
class Comparison:
    """Every strategy on every arm at its own fastest feasible speed (``fits``, ``fastest``) and at the common
    speed ``common_speed`` [m/s] (``common``); ``missing`` strategies that could not be planned, with why."""

    common_speed: float
    fits: Mapping[tuple[str, str], Fit]
    fastest: tuple[Metrics, ...]
    common: tuple[Metrics, ...]
    missing: Mapping[str, str]

    @property
    def rows(self) -> tuple[Metrics, ...]:
        return self.fastest + self.common

    def record(self) -> dict[str, Any]:
        """The ``loopkin compare --json`` document."""
        return {"common_speed": self.common_speed, "rows": [r.record() for r in self.rows],
                "fits": [{"strategy": s, **f.record()} for (s, _), f in self.fits.items()],
                "missing": dict(self.missing)}  # fmt: skip


def compare(
    plans: Mapping[str, Plan], arms: Sequence[Arm], corner: Any, *, common_speed: float, branch: str | None = None,
    samples: int = FIT_SAMPLES, jerk_impulses: str = "infeasible", missing: Mapping[str, str] | None = None,
    ik: str | None = None, orientation: Orientation | str | None = None,
) -> Comparison:  # fmt: skip
    """Compare the corner strategies ``plans`` (name → a plan of that strategy at any speed) on ``arms``: each at
    its own fastest feasible speed (:func:`fit`) and all at ``common_speed`` [m/s]; ``corner`` (K, 3) is the sharp
    polyline [m] the deviations are measured from; ``ik`` and ``orientation`` as for
    :func:`~loopkin.pipeline.solve_arm`."""
    from loopkin.errors import LoopkinError

    if jerk_impulses not in JERK_IMPULSES:  # checked here: a fit's bad input would be a row left out below
        raise InvalidInput("jerk_impulses", f"{jerk_impulses!r}", "'infeasible' or 'ignore'")
    task: dict[str, Any] = {"ik": ik, "orientation": orientation}
    fits: dict[tuple[str, str], Fit] = {}
    fastest: list[Metrics] = []
    common: list[Metrics] = []
    left_out = dict(missing or {})
    for arm in arms:
        for name, plan in plans.items():
            try:  # an arm that cannot follow a strategy (unreachable, singular, branch lost) is a row left out
                result = fit(plan, arm, branch, samples=samples, jerk_impulses=jerk_impulses, **task)
                row = strategy_metrics(plan.with_v_max(common_speed), arm, corner, strategy=name, speed="common",
                                       branch=branch, **task)  # fmt: skip
            except LoopkinError as error:
                left_out[f"{name} on {arm.name}"] = str(error)
                continue
            fits[(name, arm.name)] = result
            common.append(row)
            if result.feasible:
                fastest.append(strategy_metrics(plan.with_v_max(result.v_max), arm, corner, strategy=name,
                                                speed="fastest", branch=branch, **task))  # fmt: skip
    return Comparison(common_speed, fits, tuple(fastest), tuple(common), left_out)


@dataclass(frozen=True)
class RadiusSweep:
    """The fastest feasible speed ``v_max`` (R,) [m/s] and ``cycle_time`` (R,) [s] of ``arm`` against the loop
    radius ``radius`` (R,) [m] (NaN where the loop cannot be planned or no speed is feasible; ``binding`` says)."""

    arm: str
    radius: FloatArray
    v_max: FloatArray
    cycle_time: FloatArray
    binding: tuple[str, ...]

    def record(self) -> dict[str, Any]:
        return {"arm": self.arm, "radius": self.radius.tolist(),
                "v_max": [_finite(v) for v in self.v_max], "cycle_time": [_finite(c) for c in self.cycle_time],
                "binding": list(self.binding)}  # fmt: skip


def radius_sweep(
    plan_with_radius: Callable[[float], Plan], arm: Arm, radii: Any, *, branch: str | None = None, samples: int = 600,
    ik: str | None = None, orientation: Orientation | str | None = None,
) -> RadiusSweep:  # fmt: skip
    """:func:`fit` of ``plan_with_radius(R)`` (a loop of radius R [m]) for each of ``radii`` on ``arm`` (``ik``
    and ``orientation`` as for :func:`~loopkin.pipeline.solve_arm`)."""
    from loopkin.errors import LoopkinError

    radii = np.asarray(radii, dtype=float)
    v, cycle, binding = np.full(radii.size, np.nan), np.full(radii.size, np.nan), []
    for k, radius in enumerate(radii):
        try:
            result = fit(plan_with_radius(float(radius)), arm, branch, samples=samples, ik=ik,
                         orientation=orientation)  # fmt: skip
        except LoopkinError as error:
            binding.append(f"not planned: {error}")
            continue
        if result.feasible:
            v[k], cycle[k] = result.v_max, result.cycle_time
        binding.append(f"{result.binding.joint} {result.binding.quantity}" + ("" if result.feasible else " (any v)"))
    return RadiusSweep(arm.name, radii, v, cycle, tuple(binding))


def check_task(
    plan: Plan, arm: Arm, branch: str | None = None, *, ik: str | None = None,
    orientation: Orientation | str | None = None,
) -> None:  # fmt: skip
    """Refuse a tool task the arm cannot take (``ik`` and ``orientation`` as for :func:`~loopkin.pipeline.solve_arm`:
    a closed form it lacks, more task rows than joints, joints to hold that the task does not leave) with the
    solver's own :class:`InvalidInput`, by solving the path's first sample; a motion that merely fails there
    (:class:`~loopkin.errors.TrajectoryError`) is left to the search or the fit to report."""
    from loopkin.errors import TrajectoryError

    with contextlib.suppress(TrajectoryError):
        solve_arm(plan, plan.sample(np.array([0.0])), arm, branch, validate=False, enforce_limits=False, ik=ik,
                  orientation=orientation)  # fmt: skip
