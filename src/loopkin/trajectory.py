"""The piecewise loop trajectory B→M→T1→T2→M→E (paper §2.3-§2.5) and its vectorised sampling."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from loopkin.errors import InvalidInput, TooManySamples
from loopkin.geometry import CornerGeometry, corner_geometry
from loopkin.inputs import FloatArray, as_positive, as_times, require_shape
from loopkin.timing import ConstantSpeedLaw, Poly7Law

#: Segment names in path order; ``CartesianSamples.segment`` holds indices into this tuple.
SEGMENTS = ("BM", "MT1", "arc", "T2M", "ME")
#: The most samples one call may produce (10 million, ≈ 1.2 GB of float64 samples).
MAX_SAMPLES = 10_000_000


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
class CartesianSamples:
    """Tool motion at N sample times, in the world frame.

    ``t``: (N,) [s]; ``segment``: (N,) index into :data:`SEGMENTS`; ``position``: (N, 3) [m]; ``velocity``:
    (N, 3) [m/s]; ``acceleration``: (N, 3) [m/s²]; ``jerk``: (N, 3) [m/s³]; ``distance``: (N,) path length
    travelled since B [m]. A sample on a join belongs to the segment that ends there (t = 0 belongs to BM).
    """

    t: FloatArray
    segment: NDArray[np.int8]
    position: FloatArray
    velocity: FloatArray
    acceleration: FloatArray
    jerk: FloatArray
    distance: FloatArray

    def __post_init__(self) -> None:
        require_shape("CartesianSamples.t", self.t, (None,))
        n = self.t.shape[0]
        for name in ("segment", "distance"):
            require_shape(f"CartesianSamples.{name}", getattr(self, name), (n,))
        for name in ("position", "velocity", "acceleration", "jerk"):
            require_shape(f"CartesianSamples.{name}", getattr(self, name), (n, 3))

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def segment_names(self) -> list[str]:
        return [SEGMENTS[i] for i in self.segment]


def _segment_selectors(t: FloatArray, segment: NDArray[np.int8], bounds: FloatArray) -> list[Any]:
    """For each of the five segments, what selects its samples: a slice when ``t`` is sorted (the usual case, and
    much cheaper to index with), else a boolean mask."""
    if t.size < 2 or bool(np.all(t[1:] >= t[:-1])):
        edges = [0, *np.searchsorted(t, bounds[1:-1], side="right").tolist(), t.size]
        return [slice(edges[k], edges[k + 1]) for k in range(5)]
    return [segment == k for k in range(5)]


@dataclass(frozen=True)
class LoopTrajectory:
    """The whole plan: geometry, timing and the laws of its five segments. Build it with :func:`plan_loop`."""

    geometry: CornerGeometry
    timing: LoopTiming
    v_max: float
    law_BM: Poly7Law
    law_ME: Poly7Law

    def sample(self, t: Any) -> CartesianSamples:
        """Sample position, velocity, acceleration and jerk at times ``t`` (N,) in [0, t_e] [s]."""
        t_e = self.timing.t_e
        t = as_times("t", t, within=(0.0, t_e))
        g, bounds = self.geometry, self.timing.boundaries
        segment = np.searchsorted(bounds[1:-1], t, side="left").astype(np.int8)
        out = np.empty((4, t.size, 3))  # s, v, a, jerk stacked on the first axis
        distance = np.empty(t.size)
        starts = np.cumsum([0.0, g.ds_BM, g.ds_MT1, g.arc, g.ds_T2M])  # path length at each segment start [m]
        constant = ConstantSpeedLaw(self.v_max)
        mirror = np.array([1.0, -1.0, 1.0, -1.0])[:, None, None]  # d^k/dt^k of f(t_e - t)
        for k, part in enumerate(_segment_selectors(t, segment, bounds)):
            tk = t[part] - bounds[k]
            if tk.size == 0:
                continue
            if k == 0:  # start-up half of Eq. (1) on B→M
                law = self.law_BM.sample(tk)
                out[:, part] = law[:, :, None] * g.a_hat
                out[0, part] += g.B
                distance[part] = law[0]
            elif k == 2:  # the arc, Eqs. (11)-(12)
                out[:, part] = self._arc(tk)
                distance[part] = starts[k] + self.v_max * tk
            elif k in (1, 3):  # constant v_max from M along â (Eq. 8), from T2 back to M along −d̂
                origin, direction = (g.M, g.a_hat) if k == 1 else (g.T2, -g.d_hat)
                out[:, part] = constant.sample(tk)[:, :, None] * direction
                out[0, part] += origin
                distance[part] = starts[k] + self.v_max * tk
            else:
                # Braking half of Eq. (1) on M→E. The profile is antisymmetric in a about t_f/2, so the braking
                # half at t − τ equals the start-up half run backwards from E at t_e − t; this form is exact at E.
                law = self.law_ME.sample(t_e - t[part])
                out[:, part] = mirror * law[:, :, None] * g.d_hat
                out[0, part] += g.E
                distance[part] = g.total - law[0]
        return CartesianSamples(t=t, segment=segment, position=out[0], velocity=out[1], acceleration=out[2],
                                jerk=out[3], distance=distance)  # fmt: skip

    def _arc(self, tk: FloatArray) -> FloatArray:
        """``(4, n, 3)`` motion on the arc, ``tk`` [s] measured from T1."""
        g = self.geometry
        omega = self.v_max / g.R  # [rad/s]
        phi = g.beta_b + omega * tk  # Eq. (11)
        c, s = np.cos(phi), np.sin(phi)
        local = np.zeros((4, tk.size, 3))
        for order, (x, y) in enumerate([(c, s), (-s, c), (-c, -s), (s, -c)]):
            local[order, :, 0] = g.R * omega**order * x
            local[order, :, 1] = g.R * omega**order * y
        world = local @ g.rotation.T  # Eq. (12)
        world[0] += g.O1
        return world

    def times(self, dt: Any) -> FloatArray:
        """Uniform sample times 0, dt, 2 dt, … ending exactly at t_e [s]."""
        dt = as_positive("dt", dt, "s")
        t_e = self.timing.t_e
        steps = t_e / dt
        if steps + 2 > MAX_SAMPLES:
            raise TooManySamples("dt", f"dt={dt:g} s gives {steps + 1:.3g} samples over {t_e:.6g} s",
                                 f"dt >= {t_e / (MAX_SAMPLES - 2):.3g} s (at most {MAX_SAMPLES} samples)")  # fmt: skip
        n = math.floor(steps + 1e-9)
        t: FloatArray = np.arange(n + 1) * dt
        if t_e - t[-1] > 1e-9 * dt:
            t = np.append(t, t_e)
        t[-1] = t_e
        return t

    def sample_uniform(self, dt: Any) -> CartesianSamples:
        """:meth:`sample` at :meth:`times` ``(dt)``."""
        return self.sample(self.times(dt))


def plan_loop(B: Any, M: Any, E: Any, *, v_max: float, delta: float | None = None,
              radius: float | None = None) -> LoopTrajectory:  # fmt: skip
    """Plan the loop trajectory through the corner B→M→E at loop speed ``v_max`` [m/s] (paper §2)."""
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
    return LoopTrajectory(geometry=g, timing=timing, v_max=v_max, law_BM=law_BM, law_ME=law_ME)
