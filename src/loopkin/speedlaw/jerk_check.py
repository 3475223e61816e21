"""Joint jerk along a timed path, and the limit check of a jerk-limited law (:mod:`loopkin.speedlaw.jerk`).

q‴ = dq″/ds by central differences of the chain's exact q″ (one-sided at piece ends), and
q⃛ = q′ s⃛ + 3 q″ ṡ s̈ + q‴ ṡ³.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from loopkin.inputs import FloatArray
from loopkin.limits import JointLimits
from loopkin.robots import Arm
from loopkin.speedlaw.joint_path import JointPathSamples, PathPlan, joint_path
from loopkin.speedlaw.law import Active
from loopkin.speedlaw.smooth import SmoothLaw

#: Finite-difference step for q‴ = dq″/ds, as a fraction of the interval [-].
FD_STEP = 1e-3
#: Check points per interval after the solve.
VERIFY = 24


@dataclass(frozen=True)
class JerkRows:
    """Per point (N,) of the grid: the joint path, q‴ (N, nv) [rad/m³ or 1/m²]."""

    path: JointPathSamples
    dddq: FloatArray


def jerk_path(
    plan: PathPlan, arm: Arm, piece: NDArray[np.intp], sigma: FloatArray, step: FloatArray, options: dict[str, Any]
) -> JerkRows:
    """The joint path at ``sigma`` (N,) with q‴ by central differences of q″ (±``step``, one-sided at piece ends)."""
    path = plan.path
    lo, hi = path.starts[piece], path.starts[piece + 1]
    minus, plus = np.maximum(sigma - step, lo), np.minimum(sigma + step, hi)
    all_s = np.concatenate([sigma, minus, plus])
    all_p = np.concatenate([piece, piece, piece])
    order = np.argsort(all_s, kind="stable")
    jp = joint_path(plan, arm, all_p[order], all_s[order], **options)
    back = np.empty_like(order)
    back[order] = np.arange(order.size)
    n = sigma.size
    take = back[:n], back[n : 2 * n], back[2 * n :]
    ddq_minus, ddq_plus = jp.ddq[take[1]], jp.ddq[take[2]]
    dddq = (ddq_plus - ddq_minus) / (plus - minus)[:, None]
    fields = {
        name: getattr(jp, name)[take[0]] for name in ("q", "dq", "ddq", "a", "b", "c", "point", "tangent", "curvature")
    }
    return JerkRows(path=JointPathSamples(s=sigma, piece=piece, **fields), dddq=dddq)


def neighbour_path(
    plan: PathPlan, arm: Arm, piece: NDArray[np.intp], sigma: FloatArray, options: dict[str, Any]
) -> JerkRows | None:
    """The joint path at ``sigma`` (N,), sorted and dense (as the final check's samples, :data:`VERIFY` per
    interval), with q‴ by second-order differences of q″ between the samples themselves (non-uniform spacing;
    one-sided at each piece's first and last sample): one IK solve per sample instead of three. None where a
    piece has fewer than 3 samples or two at the same arc length (then :func:`jerk_path` is used)."""
    cuts = np.flatnonzero(np.diff(piece) != 0) + 1
    groups = np.split(np.arange(sigma.size), cuts)
    if any(g.size < 3 or np.any(np.diff(sigma[g]) <= 0.0) for g in groups):
        return None
    jp = joint_path(plan, arm, piece, sigma, **options)
    dddq = np.concatenate([np.gradient(jp.ddq[g], sigma[g], axis=0, edge_order=2) for g in groups])
    return JerkRows(path=jp, dddq=dddq)


def check_times(law: SmoothLaw) -> FloatArray:
    """VERIFY points per interval, uniform in time."""
    nodes = law.times
    f = np.arange(VERIFY + 1) / VERIFY
    return np.unique(np.clip((nodes[:-1, None] + f * np.diff(nodes)[:, None]).ravel(), 0.0, law.duration))


@dataclass(frozen=True)
class JerkUse:
    """Per quantity (velocity, acceleration, jerk, effort; ``tool speed`` and ``tool acceleration`` (1,) where a
    tool bound was given), ``ratio`` (nv,) the largest |value| / limit; ``path`` the joint path at the checked
    samples (their arc lengths), reusable for the same law scaled in x; ``per`` the same quantities per sample
    (N, nv) (0 where not limited), ``interval`` (N,) the law's grid interval of each sample and ``s`` (N,) its arc
    length [m] (where the limits are active: :func:`binding`)."""

    ratio: dict[str, FloatArray]
    path: JerkRows | None = None
    per: dict[str, FloatArray] = field(default_factory=dict)
    interval: NDArray[np.intp] = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    s: FloatArray = field(default_factory=lambda: np.zeros(0))

    @property
    def worst(self) -> float:
        return max(float(np.max(r, initial=0.0)) for r in self.ratio.values())


def jerk_use(
    plan: PathPlan,
    arm: Arm,
    law: SmoothLaw,
    t: FloatArray,
    limits: JointLimits | None = None,
    options: dict[str, Any] | None = None,
    peaks: bool = False,
    path: JerkRows | None = None,
    tool_speed_max: float | None = None,
    stencil: bool = True,
    tool_acc_max: float | None = None,
    ends: bool = False,
) -> JerkUse:
    """Joint velocity, acceleration, jerk (q⃛ = q′ s⃛ + 3 q″ ṡ s̈ + q‴ ṡ³, q‴ by differences of q″) and effort of
    ``law`` at times ``t`` (sorted) [s], against ``limits`` (default the arm's); with ``peaks``, also at the vertex
    of the parabola through every local maximum above 0.99 of its limit and its two neighbours. ``path``: the
    joint path of an earlier check (:attr:`JerkUse.path`), used where ``law`` reaches the same arc lengths at
    ``t`` (1e-12 of the path's length, same pieces) — a law scaled in x at its own check times — else solved anew.
    ``tool_speed_max`` [m/s]: the tool speed |p′| ṡ is checked against it too, ``tool_acc_max`` [m/s²]: the tool
    acceleration |p′ s̈ + p″ ṡ²| (the true norm, not the law's inscribed polygon). ``stencil`` False: q‴ at ``t`` by
    differences between the samples themselves (:func:`neighbour_path`, for dense samples: the final check of
    :func:`~loopkin.speedlaw.fastest_jerk`), else by the ±step stencil of :func:`jerk_path` (the peaks always).
    ``ends`` (a :class:`~loopkin.speedlaw.smooth.SmoothLaw`): also every inner node of the law as the end of the
    interval before it (``law.sample(before=True)``, by the stencil): s⃛ steps at the nodes, and a sample at a node
    is the interval after it, so the jerk's limit from the left is reached by no sample (it is where the jerk
    peaks when it rises through an interval); those values count in ``ratio`` only, not in ``per``."""
    use, stacked = _use(plan, arm, law, t, limits, options, path, tool_speed_max, stencil, tool_acc_max)
    if ends:
        nodes = law.times[1:-1]
        if nodes.size:
            last, _ = _use(plan, arm, law, nodes, limits, options, None, tool_speed_max, True, tool_acc_max, True)
            use = dataclasses.replace(use, ratio={q: np.maximum(use.ratio[q], last.ratio[q]) for q in use.ratio})
    if not peaks or t.size < 3:
        return use
    mid = stacked[1:-1]
    local = (mid >= stacked[:-2]) & (mid >= stacked[2:]) & (mid > 0.99)
    k, _ = np.nonzero(local)
    k = np.unique(k) + 1
    if k.size == 0:
        return use
    t0, t1, t2 = t[k - 1], t[k], t[k + 1]
    v0, v1, v2 = stacked[k - 1], stacked[k], stacked[k + 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = (t0 - t1)[:, None] * (t0 - t2)[:, None] * (t1 - t2)[:, None]
        a = (t2[:, None] * (v1 - v0) + t1[:, None] * (v0 - v2) + t0[:, None] * (v2 - v1)) / denom
        b = (t2[:, None] ** 2 * (v0 - v1) + t1[:, None] ** 2 * (v2 - v0) + t0[:, None] ** 2 * (v1 - v2)) / denom
        vertex = np.clip(-b / (2 * a), t0[:, None], t2[:, None])
    extra = np.unique(vertex[np.isfinite(vertex) & (a < 0)])
    if extra.size == 0:
        return use
    more, _ = _use(plan, arm, law, extra, limits, options, None, tool_speed_max, True, tool_acc_max)
    return JerkUse(
        ratio={q: np.maximum(use.ratio[q], more.ratio[q]) for q in use.ratio},
        path=use.path,
        per={q: np.concatenate([use.per[q], more.per[q]]) for q in use.per},
        interval=np.concatenate([use.interval, more.interval]),
        s=np.concatenate([use.s, more.s]),
    )


def _use(
    plan: PathPlan,
    arm: Arm,
    law: SmoothLaw,
    t: FloatArray,
    limits: JointLimits | None,
    options: dict[str, Any] | None,
    path: JerkRows | None,
    tool_speed_max: float | None,
    stencil: bool,
    tool_acc_max: float | None = None,
    before: bool = False,
) -> tuple[JerkUse, FloatArray]:
    """:func:`jerk_use` at ``t`` and the (N, K) ratios per sample (every quantity's columns side by side); with
    ``before``, a time at a node is the end of the interval before it (:meth:`SmoothLaw.sample`)."""
    table = arm.limits if limits is None else limits
    at = law.sample(t, before=True) if before else law.sample(t)
    step = FD_STEP * float(np.median(np.diff(law.s)))
    same = (
        path is not None
        and path.path.s.shape == at.s.shape
        and np.array_equal(path.path.piece, at.piece)
        and bool(np.all(np.abs(path.path.s - at.s) <= 1e-12 * float(law.s[-1])))
    )
    if path is not None and same:
        jr = path
    else:
        found = None if stencil else neighbour_path(plan, arm, at.piece, at.s, options or {})
        if found is None:
            found = jerk_path(plan, arm, at.piece, at.s, np.full(at.s.size, step), options or {})
        jr = found
    p = jr.path
    sd, sdd, sddd = at.sd[:, None], at.sdd[:, None], at.sddd[:, None]
    values = {
        "velocity": p.dq * sd,
        "acceleration": p.dq * sdd + p.ddq * sd**2,
        "jerk": p.dq * sddd + 3.0 * p.ddq * sd * sdd + jr.dddq * sd**3,
        "effort": p.a * sdd + p.b * sd**2 + p.c,
    }
    per = {}
    for name, value in values.items():
        bound = table.bounds(name)[1]
        with np.errstate(divide="ignore", invalid="ignore"):
            per[name] = np.where(np.isfinite(bound), np.abs(value) / bound, 0.0)
    if tool_speed_max is not None:
        per["tool speed"] = (np.linalg.norm(p.tangent, axis=1) * at.sd / tool_speed_max)[:, None]
    if tool_acc_max is not None:  # p̈ = p′ s̈ + p″ ṡ²
        tool_acc = p.tangent * at.sdd[:, None] + p.curvature * (at.sd**2)[:, None]
        per["tool acceleration"] = (np.linalg.norm(tool_acc, axis=1) / tool_acc_max)[:, None]
    ratio = {name: np.asarray(r.max(axis=0)) for name, r in per.items()}
    use = JerkUse(ratio=ratio, path=jr, per=per, interval=np.asarray(at.interval, dtype=np.intp), s=at.s)
    return use, np.concatenate(list(per.values()), axis=1)


#: How each checked quantity scales with x (a uniform slow-down x → k x scales it by k^(1/power)).
POWERS = {
    "velocity": 2.0,
    "acceleration": 1.0,
    "jerk": 2.0 / 3.0,
    "effort": 1.0,
    "tool speed": 2.0,
    "tool acceleration": 1.0,
}
#: A limit is active (:func:`binding`) where its use is within this fraction of the highest the law reaches: the
#: jerk rows hold √x frozen at √((1 + RHO_END) x_k), so where jerk binds it runs up to 1 − 1/√(1 + RHO_END) ≈
#: 0.5 % below its limit; the second-order limits bind at the LP's points to ~1e-6 (SAFETY).
ACTIVE = 1e-2


def binding(
    law: SmoothLaw,
    use: JerkUse,
    table: JointLimits,
    tool_speed_max: float | None = None,
    tool_acc_max: float | None = None,
) -> tuple[Active, ...]:
    """Where each limit of the jerk-limited ``law`` is active, measured: per limit, the stretches of grid
    intervals (merged where adjacent) with a sample of ``use`` (the law's final check, :func:`jerk_use` per
    sample) whose use is at least (1 − :data:`ACTIVE`) × the highest the law reaches, ``law.scale`` ^ (1/p) (1
    without a final slow-down; p of :data:`POWERS`). A sample at a node counts for both intervals beside it, but
    for jerk (x″ steps at the nodes). In the order velocity, acceleration, jerk, effort (joint by joint), tool
    speed, tool acceleration: the second-order law's record (:class:`~loopkin.speedlaw.law.Active`)."""
    out = []
    # Samples at a node (1e-12 of the path's length) count for the interval before it too (continuous quantities).
    i = use.interval
    at_node = (i > 0) & (np.abs(use.s - law.s[i]) <= 1e-12 * float(law.s[-1]))
    at_end = (i < law.s.size - 2) & (np.abs(use.s - law.s[i + 1]) <= 1e-12 * float(law.s[-1]))
    tools = {"tool speed": tool_speed_max, "tool acceleration": tool_acc_max}
    limits: dict[str, list[float | None]] = {
        q: [tools[q]] if q in tools else [float(v) for v in table.bounds(q)[1]] for q in use.per
    }
    for quantity, per in use.per.items():
        level = (1.0 - ACTIVE) * law.scale ** (1.0 / POWERS[quantity])
        for j, limit in enumerate(limits[quantity]):
            if limit is None or not np.isfinite(limit):
                continue
            near = per[:, j] >= level
            on = i[near]
            if quantity != "jerk":
                on = np.concatenate([on, i[near & at_node] - 1, i[near & at_end] + 1])
            on = np.unique(on)
            if on.size == 0:
                continue
            cuts = np.flatnonzero(np.diff(on) > 1) + 1
            stretches = tuple((float(law.s[g[0]]), float(law.s[g[-1] + 1])) for g in np.split(on, cuts))
            joint = "tool" if quantity.startswith("tool") else table.names[j]
            out.append(Active(joint, quantity, float(limit), stretches))
    return tuple(out)
