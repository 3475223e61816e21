"""The piecewise loop trajectory B→M→T1→T2→M→E (paper §2.3-§2.5) and its vectorised sampling."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from loopkin.errors import InvalidInput
from loopkin.geometry import CornerGeometry, corner_geometry
from loopkin.inputs import FloatArray, as_positive
from loopkin.paths import corners
from loopkin.paths.path import MAX_SAMPLES, CartesianSamples, CornerMark, OnPath, Path, Piece
from loopkin.paths.segments import Line
from loopkin.paths.timing import Braking, StartUp
from loopkin.timing import Poly7Law

__all__ = ["MAX_SAMPLES", "SEGMENTS", "CartesianSamples", "LoopTiming", "LoopTrajectory", "plan_loop"]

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
class LoopTrajectory(OnPath):
    """The paper's plan: geometry, timing and the laws of its five segments, sampled as a :class:`Path` of pieces
    BM (start-up half), MT1, arc, T2M (constant v_max) and ME (braking half). Build it with :func:`plan_loop`.
    Sampling, duration (t_e), length, shortest segment and acceleration jumps (T1, T2) come from the path
    (:class:`~loopkin.paths.path.OnPath`): the same numbers as ``timing`` and ``geometry`` give, bit for bit."""

    geometry: CornerGeometry
    timing: LoopTiming
    v_max: float
    law_BM: Poly7Law
    law_ME: Poly7Law
    path: Path
    #: How the loop size was given: ("delta", Δ) or ("radius", R), for :meth:`with_v_max`.
    size: tuple[str, float] = ("delta", 0.0)

    @property
    def markers(self) -> dict[str, FloatArray]:
        """Named points for figures and the replay: B, M, E, T1, T2, O1."""
        return {name: getattr(self.geometry, name) for name in ("B", "M", "E", "T1", "T2", "O1")}

    @property
    def marks(self) -> tuple[CornerMark, ...]:
        """The loop period M→T1→T2→M and the two passes through M, as the paper's figures show them."""
        tm = self.timing
        return (CornerMark("loop M→T1→T2→M", (tm.t_M1, tm.t_M2), (("$t_{M1}$", tm.t_M1), ("$t_{M2}$", tm.t_M2))),)

    def with_v_max(self, v_max: float) -> LoopTrajectory:
        """The same corner and loop planned at another loop speed [m/s]."""
        g = self.geometry
        kind, size = self.size
        return plan_loop(g.B, g.M, g.E, v_max=v_max, **{kind: size})


def plan_loop(B: Any, M: Any, E: Any, *, v_max: float, delta: float | None = None,
              radius: float | None = None) -> LoopTrajectory:  # fmt: skip
    """Plan the loop trajectory through the corner B→M→E at loop speed ``v_max`` (paper §2).

    The tool starts at rest at B, accelerates along B→M with the paper's 7th-degree law (Eqs. 1–9), runs on past
    M to T1, round the loop to T2 and back through M at constant speed ``v_max`` (Eqs. 8, 10), and brakes along
    M→E to rest at E (Eq. 13). Acceleration and jerk are zero at B, at both passes through M and at E.

    Parameters
    ----------
    B, M, E : array_like, shape (3,)
        Start point, corner point and end point [m], world frame. They must make a corner (not collinear,
        not coincident).
    v_max : float
        Loop speed [m/s], > 0: the peak speed on B→M and M→E and the constant speed on the loop.
    delta : float, optional
        Distance |MO1| from the corner to the loop centre [m], > 0. Give exactly one of ``delta`` and ``radius``.
    radius : float, optional
        Loop radius R [m], > 0, instead of ``delta`` (then Δ = R / sin(φ/2), φ the angle BME).

    Returns
    -------
    LoopTrajectory
        The plan: ``geometry`` (:class:`CornerGeometry`), ``timing`` (:class:`LoopTiming`), and
        ``sample(t)`` / ``sample_uniform(dt)`` giving :class:`CartesianSamples` with (N, 3) arrays.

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
    >>> plan = loopkin.plan_loop((0.5, 0.5, 1), (0.54, 0.53, 1), (0.54, 0.5, 1), v_max=0.25, delta=0.02)
    >>> round(plan.geometry.R, 6), round(plan.timing.t_BM, 6), round(plan.timing.t_e, 5)
    (0.008944, 0.328125, 0.81368)
    >>> plan.sample_uniform(0.001).position.shape
    (815, 3)
    """
    v_max = as_positive("vmax", v_max, "m/s")
    g = corner_geometry(B, M, E, delta=delta, radius=radius)
    try:
        law_BM = Poly7Law.for_segment(g.ds_BM, v_max)
        law_ME = Poly7Law.for_segment(g.ds_ME, v_max)
    except (OverflowError, ZeroDivisionError):  # t_BM⁹ beyond the float range: absurdly slow or fast for the path
        problem = f"v_max={v_max:g} m/s gives a plan that cannot be computed"
        raise InvalidInput("vmax", problem, "a loop speed that keeps t_BM⁹ within the float range") from None
    t_BM, t_ME = law_BM.t_half, law_ME.t_half
    t_MT1 = g.ds_MT1 / v_max  # Eq. (8)
    t_A = g.arc / v_max  # Eq. (10)
    t_T2M = t_MT1
    tau = t_BM + t_MT1 + t_A + t_T2M - t_ME  # Eq. (13)
    t_e = t_BM + t_MT1 + t_A + t_T2M + t_ME  # Eq. (14)
    if not (math.isfinite(t_e) and 0.0 < law_BM.p < math.inf and 0.0 < law_ME.p < math.inf):
        raise InvalidInput("vmax", f"v_max={v_max:g} m/s gives a plan of {t_e:.3g} s that cannot be computed",
                           "a loop speed and path lengths that give a finite, positive plan")  # fmt: skip
    timing = LoopTiming(t_BM=t_BM, t_MT1=t_MT1, t_A=t_A, t_T2M=t_T2M, t_ME=t_ME, p_BM=law_BM.p, p_ME=law_ME.p,
                        tau=tau, t_e=t_e)  # fmt: skip
    path = Path(pieces=loop_pieces(g, law_BM, law_ME, v_max), v_max=v_max)
    size = ("delta", float(delta)) if delta is not None else ("radius", float(radius))  # type: ignore[arg-type]
    return LoopTrajectory(geometry=g, timing=timing, v_max=v_max, law_BM=law_BM, law_ME=law_ME, path=path, size=size)


def loop_pieces(g: CornerGeometry, law_BM: Poly7Law, law_ME: Poly7Law, v_max: float) -> tuple[Piece, ...]:
    """The five pieces of the paper's plan: B→M start-up half, the loop M→T1→T2→M at v_max, M→E braking half."""
    return (
        Piece("BM", Line.between(g.B, g.M, g.a_hat, g.ds_BM), StartUp(law_BM)),
        *corners.loop_pieces(g, v_max),
        Piece("ME", Line.between(g.M, g.E, -g.d_hat, g.ds_ME), Braking(law_ME)),
    )
