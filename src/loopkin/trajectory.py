"""The paper's loop trajectory B→M→T1→T2→M→E (§2.3-§2.5): a polyline of three waypoints with one loop corner,
with the paper's timing, geometry and segment names kept as its view (:class:`PaperLoop`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from loopkin.errors import InvalidInput
from loopkin.geometry import CornerGeometry, corner_geometry
from loopkin.inputs import FloatArray, as_positive, renamed_keyword
from loopkin.paths.path import MAX_SAMPLES, CartesianSamples, CornerMark
from loopkin.paths.plan import Plan, PlanView, SampledMotion
from loopkin.paths.polyline import Naming, build_plan, plan_polyline
from loopkin.paths.strategies import PolylineOptions
from loopkin.timing import Poly7Law

__all__ = [
    "MAX_SAMPLES",
    "SEGMENTS",
    "CartesianSamples",
    "LoopTiming",
    "LoopTrajectory",
    "PaperLoop",
    "loop_record",
    "plan_loop",
]

#: Segment names in path order; ``CartesianSamples.segment`` holds indices into this tuple.
SEGMENTS = ("BM", "MT1", "arc", "T2M", "ME")


@dataclass(frozen=True)
class LoopTiming:
    """Times [s] and polynomial coefficients [m/s⁹] of the plan, named as in the paper.

    ``tau`` is the time shift of the M→E profile (Eq. 13), ``t_e`` the total time (Eq. 14), ``t_M1`` and ``t_M2``
    the two passes through M.
    """

    t_BM: float
    t_MT1: float
    t_A: float
    t_T2M: float
    t_ME: float
    p_BM: float
    p_ME: float
    tau: float
    t_e: float

    @property
    def t_M1(self) -> float:
        return self.t_BM

    @property
    def t_M2(self) -> float:
        return self.t_BM + self.t_MT1 + self.t_A + self.t_T2M

    @property
    def shortest_segment(self) -> float:
        """Duration of the shortest of the five segments [s]."""
        return min(self.t_BM, self.t_MT1, self.t_A, self.t_T2M, self.t_ME)

    @property
    def boundaries(self) -> FloatArray:
        """``(6,)`` start of each segment and the end time: 0, t_M1, t_T1, t_T2, t_M2, t_e [s]."""
        return np.cumsum([0.0, self.t_BM, self.t_MT1, self.t_A, self.t_T2M, self.t_ME])


@dataclass(frozen=True)
class PaperLoop(PlanView):
    """The paper's view of its three-point plan (a :class:`~loopkin.paths.plan.Plan` through B, M, E with one
    loop corner, pieces BM, MT1, arc, T2M, ME): its ``geometry``, its ``timing`` named as in §2.3-§2.5, the laws
    ``law_BM`` and ``law_ME`` of its two halves, and how the loop size was given (``size``: ("delta", Δ) or
    ("radius", R) [m], for :meth:`with_vmax`). The path's own numbers (duration, boundaries, jumps) equal
    ``timing``'s bit for bit."""

    geometry: CornerGeometry
    loop_timing: LoopTiming
    law_BM: Poly7Law
    law_ME: Poly7Law
    size: tuple[str, float] = ("delta", 0.0)

    title = "the paper's loop corner"

    def corner_geometry(self) -> CornerGeometry:
        return self.geometry

    def frame_corner(self, plan: SampledMotion) -> tuple[FloatArray, FloatArray, FloatArray]:
        g = self.geometry
        return g.B, g.M, g.E

    def loop_delta(self) -> float:
        return self.geometry.delta

    def clothoid_companion(self, plan: Plan) -> Plan:
        g = self.geometry
        return plan_polyline([g.B, g.M, g.E], "loop", vmax=plan.v_max, radius=g.R, transition="clothoid")

    def timing(self, plan: Plan) -> LoopTiming:
        return self.loop_timing

    def markers(self, plan: Plan) -> dict[str, FloatArray]:
        """Named points for figures and the replay: B, M, E, T1, T2, O1."""
        g = self.geometry
        return {"B": g.B, "M": g.M, "E": g.E, "T1": g.T1, "T2": g.T2, "O1": g.O1}

    def marks(self, plan: Plan) -> tuple[CornerMark, ...]:
        """The loop period M→T1→T2→M and the two passes through M, as the paper's figures show them."""
        tm = self.loop_timing
        return (CornerMark("loop M→T1→T2→M", (tm.t_M1, tm.t_M2), (("$t_{M1}$", tm.t_M1), ("$t_{M2}$", tm.t_M2))),)

    def jump_labels(self, plan: Plan) -> tuple[str | None, ...]:
        """T1 and T2, where the centripetal acceleration v_max²/R switches on and off."""
        count = len(plan.acceleration_jumps)
        return ("$T_1$", "$T_2$") if count == 2 else (None,) * count

    def record(self, plan: Plan) -> dict[str, Any]:
        """The ``loopkin plan --json`` document: geometry, timing and lengths in SI units (m, s, rad)."""
        return loop_record(self.geometry, self.loop_timing)

    def summary(self, plan: Plan) -> str:
        """The ``loopkin plan`` text summary of the paper's corner."""
        g, tm = self.geometry, self.loop_timing
        lines = [
            "loop-corner plan",
            f"  B {_vec(g.B)}  M {_vec(g.M)}  E {_vec(g.E)} m",
            f"  O1 {_vec(g.O1)}  T1 {_vec(g.T1)}  T2 {_vec(g.T2)} m",
            f"  R {g.R:.6g} m  delta {g.delta:.6g} m  beta {g.beta:.6g} rad  beta_b {g.beta_b:.6g} rad",
            f"  lengths [m]: BM {g.ds_BM:.6g}  MT1 {g.ds_MT1:.6g}  arc {g.arc:.6g}  T2M {g.ds_T2M:.6g}"
            f"  ME {g.ds_ME:.6g}  total {g.total:.6g}",
            f"  times [s]: t_BM {tm.t_BM:.6g}  t_MT1 {tm.t_MT1:.6g}  t_A {tm.t_A:.6g}  t_T2M {tm.t_T2M:.6g}"
            f"  t_ME {tm.t_ME:.6g}",
            f"  p_BM {tm.p_BM:.6g} m/s^9  p_ME {tm.p_ME:.6g} m/s^9  tau {tm.tau:.6g} s",
            f"  t_e {tm.t_e:.6g} s; passes through M at t_M1 {tm.t_M1:.6g} s and t_M2 {tm.t_M2:.6g} s",
            f"  v_max {plan.v_max:.6g} m/s",
        ]
        return "\n".join(lines)

    def with_vmax(self, plan: Plan, vmax: float) -> Plan:
        """The same corner and loop planned at another loop speed [m/s]."""
        g = self.geometry
        kind, size = self.size
        return plan_loop(g.B, g.M, g.E, vmax=vmax, **{kind: size})


def loop_record(g: CornerGeometry, tm: LoopTiming) -> dict[str, Any]:
    """The paper's ``loopkin plan --json`` document of corner ``g`` timed by ``tm``: geometry, timing and lengths
    in SI units (m, s, rad)."""
    return {
        "geometry": {
            "B": g.B.tolist(),
            "M": g.M.tolist(),
            "E": g.E.tolist(),
            "O1": g.O1.tolist(),
            "T1": g.T1.tolist(),
            "T2": g.T2.tolist(),
            "R": g.R,
            "delta": g.delta,
            "beta": g.beta,
            "beta_b": g.beta_b,
        },
        "timing": {
            "t_BM": tm.t_BM,
            "t_MT1": tm.t_MT1,
            "t_A": tm.t_A,
            "t_T2M": tm.t_T2M,
            "t_ME": tm.t_ME,
            "p_BM": tm.p_BM,
            "p_ME": tm.p_ME,
            "tau": tm.tau,
            "t_e": tm.t_e,
            "t_M1": tm.t_M1,
            "t_M2": tm.t_M2,
        },
        "lengths": {"BM": g.ds_BM, "MT1": g.ds_MT1, "arc": g.arc, "T2M": g.ds_T2M, "ME": g.ds_ME, "total": g.total},
    }


def _vec(p: Any) -> str:
    return "(" + ", ".join(f"{c:.6g}" for c in p) + ")"


#: The paper's plan type: every plan is a :class:`~loopkin.paths.plan.Plan` (this name is kept for the README's API).
LoopTrajectory = Plan
#: Piece names of the paper's plan: legs BM and ME, the loop's pieces unprefixed.
PAPER_NAMING = Naming(legs=("BM", "ME"), prefixed=False, last_leg_backwards=True)


@renamed_keyword("v_max", "vmax")
def plan_loop(B: Any, M: Any, E: Any, *, vmax: float, delta: float | None = None, radius: float | None = None) -> Plan:
    """Plan the loop trajectory through the corner B→M→E at loop speed ``vmax`` (paper §2).

    The tool starts at rest at B, accelerates along B→M with the paper's 7th-degree law (Eqs. 1–9), runs on past
    M to T1, round the loop to T2 and back through M at constant speed ``vmax`` (Eqs. 8, 10), and brakes along
    M→E to rest at E (Eq. 13). Acceleration and jerk are zero at B, at both passes through M and at E.

    Parameters
    ----------
    B, M, E : array_like, shape (3,)
        Start point, corner point and end point [m], world frame. They must make a corner (not collinear,
        not coincident).
    vmax : float
        Loop speed v_max [m/s], > 0: the peak speed on B→M and M→E and the constant speed on the loop (``v_max=``,
        its old spelling, still works for one release with a :class:`DeprecationWarning`).
    delta : float, optional
        Distance |MO1| from the corner to the loop centre [m], > 0. Give exactly one of ``delta`` and ``radius``.
    radius : float, optional
        Loop radius R [m], > 0, instead of ``delta`` (then Δ = R / sin(φ/2), φ the angle BME).

    Returns
    -------
    Plan
        The plan: the polyline B, M, E with one loop corner, seen through :class:`PaperLoop`; ``geometry``
        (:class:`CornerGeometry`), ``timing`` (:class:`LoopTiming`), and ``sample(t)`` / ``sample_uniform(dt)``
        giving :class:`CartesianSamples` with (N, 3) arrays.

    Raises
    ------
    DegenerateCorner
        B, M, E coincide or are collinear (no corner to loop around).
    InvalidInput
        A point is not three finite numbers, a length or speed is not finite and positive, both or neither of
        ``delta`` and ``radius`` are given, or the speed gives times beyond the float range.

    Examples
    --------
    The paper's example (Table 1):

    >>> import loopkin
    >>> plan = loopkin.plan_loop((0.5, 0.5, 1), (0.54, 0.53, 1), (0.54, 0.5, 1), vmax=0.25, delta=0.02)
    >>> round(plan.geometry.R, 6), round(plan.timing.t_BM, 6), round(plan.timing.t_e, 5)
    (0.008944, 0.328125, 0.81368)
    >>> plan.sample_uniform(0.001).position.shape
    (815, 3)
    """
    v_max = as_positive("vmax", vmax, "m/s")
    g = corner_geometry(B, M, E, delta=delta, radius=radius)
    try:
        law_BM = Poly7Law.for_segment(g.ds_BM, v_max)
        law_ME = Poly7Law.for_segment(g.ds_ME, v_max)
    except (OverflowError, ZeroDivisionError):  # t_BM⁹ beyond the float range: absurdly slow or fast for the path
        problem = f"vmax={v_max:g} m/s gives a plan that cannot be computed"
        raise InvalidInput("vmax", problem, "a loop speed that keeps t_BM⁹ within the float range") from None
    t_BM, t_ME = law_BM.t_half, law_ME.t_half
    t_MT1 = g.ds_MT1 / v_max  # Eq. (8)
    t_A = g.arc / v_max  # Eq. (10)
    t_T2M = t_MT1
    tau = t_BM + t_MT1 + t_A + t_T2M - t_ME  # Eq. (13)
    t_e = t_BM + t_MT1 + t_A + t_T2M + t_ME  # Eq. (14)
    if not (math.isfinite(t_e) and 0.0 < law_BM.p < math.inf and 0.0 < law_ME.p < math.inf):
        raise InvalidInput(
            "vmax",
            f"vmax={v_max:g} m/s gives a plan of {t_e:.3g} s that cannot be computed",
            "a loop speed and path lengths that give a finite, positive plan",
        )
    timing = LoopTiming(
        t_BM=t_BM, t_MT1=t_MT1, t_A=t_A, t_T2M=t_T2M, t_ME=t_ME, p_BM=law_BM.p, p_ME=law_ME.p, tau=tau, t_e=t_e
    )
    size = ("delta", float(delta)) if delta is not None else ("radius", float(radius))  # type: ignore[arg-type]
    view = PaperLoop(geometry=g, loop_timing=timing, law_BM=law_BM, law_ME=law_ME, size=size)
    options = PolylineOptions(corners=("loop",), v_max=v_max, delta=delta, radius=radius)
    points = np.array([g.B, g.M, g.E])
    return build_plan(points, options, None, PAPER_NAMING, view, (g,))
