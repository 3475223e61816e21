"""main's 3-point loop planner as of commit 3530b4a (geometry.py, timing.py, trajectory.py), frozen: the reference
the path-based planner must reproduce byte for byte on random corners (tests/test_regression.py). Do not edit."""

# ruff: noqa
# fmt: off
from __future__ import annotations

import math
from typing import Any

from numpy.typing import NDArray

from loopkin.errors import DegenerateCorner, InvalidInput, TooManySamples
from loopkin.inputs import as_point, as_positive

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import Polynomial

from loopkin.inputs import FloatArray

# Eq. (1) on normalised time u = t / t_f: a(t) = p t_f^7 A(u) with A(u) = −u² (u − ½)³ (u − 1)².
_A = -Polynomial([0.0, 0.0, 1.0]) * Polynomial([-0.5, 1.0]) ** 3 * Polynomial([-1.0, 1.0]) ** 2
_V = _A.integ()  # Eq. (2): v(t) = p t_f^8 V(u), V(0) = 0
_S = _V.integ()  # Eq. (3): s(t) = p t_f^9 S(u), S(0) = 0
_J = _A.deriv()  # jerk(t) = p t_f^6 J(u)
#: (10, 4, 1) coefficients of S, V, A, J by increasing power of u, evaluated together by Horner's scheme.
_COEFFS = np.array([np.pad(poly.coef, (0, 10 - poly.coef.size)) for poly in (_S, _V, _A, _J)]).T[:, :, None]

#: Eq. (6): peak speed p t_f^8 / 6144 at u = ½, full-profile distance p t_f^9 / 10080 at u = 1.
PEAK_SPEED_FACTOR = 6144.0
DISTANCE_FACTOR = 10080.0


@dataclass(frozen=True)
class Poly7Law:
    """The 7th-degree polynomial acceleration profile of Eq. (1) over its whole span [0, t_f].

    ``p`` [m/s⁹] is the polynomial coefficient, ``t_f`` [s] the end of the full profile. The start-up half
    [0, t_f/2] accelerates from rest to the peak speed; the braking half [t_f/2, t_f] brings it back to rest.
    """

    p: float
    t_f: float

    @classmethod
    def for_segment(cls, length: float, v_max: float) -> Poly7Law:
        """The law whose half-profile covers ``length`` [m] and peaks at ``v_max`` [m/s]: Eqs. (7) and (9)."""
        t_half = 105.0 / 64.0 * length / v_max  # Eq. (7)
        p = 315.0 * length / (8.0 * t_half**9)  # Eq. (9)
        return cls(p=p, t_f=2.0 * t_half)

    @property
    def t_half(self) -> float:
        """Duration of one half of the profile [s] (t_BM or t_ME in the paper)."""
        return 0.5 * self.t_f

    def sample(self, t: FloatArray) -> FloatArray:
        """``(4, N)`` array of s, v, a, jerk at times ``t`` (N,) [s] measured from the start of the profile."""
        u = np.asarray(t, dtype=float) / self.t_f
        scale = self.p * self.t_f ** np.array([9.0, 8.0, 7.0, 6.0])
        value = np.broadcast_to(_COEFFS[-1], (4, u.size)).copy()
        for coef in _COEFFS[-2::-1]:  # Horner, all four polynomials at once
            value *= u
            value += coef
        return value * scale[:, None]


@dataclass(frozen=True)
class ConstantSpeedLaw:
    """Motion at constant speed ``v`` [m/s] (Eqs. 8 and 10-11): s = v t."""

    v: float

    def sample(self, t: FloatArray) -> FloatArray:
        """``(4, N)`` array of s, v, a, jerk at times ``t`` (N,) [s]."""
        t = np.asarray(t, dtype=float)
        out = np.zeros((4, t.size))
        out[0], out[1] = self.v * t, self.v
        return out
import math
from dataclasses import dataclass
from typing import Any

import numpy as np


#: Two points closer than this [m] count as coincident.
MIN_SEGMENT_LENGTH = 1e-9
#: A corner whose |â × d̂| (sine of the angle BME) is below this counts as collinear.
MIN_CORNER_SINE = 1e-9


@dataclass(frozen=True)
class CornerGeometry:
    """The loop corner in the world frame. Points are ``(3,)`` arrays [m], angles [rad], lengths [m].

    ``a_hat`` is the unit vector from B to M, ``d_hat`` from E to M, ``b_hat`` the unit bisector (O1 = M + Δ b̂).
    ``T`` is the ``(4, 4)`` transform from the local frame ξηζ to the world frame (Eq. 12): origin O1, ξ̂ = −b̂
    (towards M), η̂ in the corner plane on T1's side, ζ̂ = ξ̂ × η̂. In it the loop is
    Ξ(φ) = (R cos φ, R sin φ, 0) for φ from β_b (T1) to β_b + β (T2).
    """

    B: FloatArray
    M: FloatArray
    E: FloatArray
    O1: FloatArray
    T1: FloatArray
    T2: FloatArray
    a_hat: FloatArray
    d_hat: FloatArray
    b_hat: FloatArray
    T: FloatArray
    R: float
    delta: float
    beta: float
    beta_b: float
    corner_angle: float
    ds_BM: float
    ds_MT1: float
    ds_ME: float

    def __post_init__(self) -> None:
        for name in ("B", "M", "E", "O1", "T1", "T2", "a_hat", "d_hat", "b_hat"):
            if getattr(self, name).shape != (3,):
                raise ValueError(f"CornerGeometry.{name} must have shape (3,)")
        if self.T.shape != (4, 4):
            raise ValueError("CornerGeometry.T must have shape (4, 4)")

    @property
    def ds_T2M(self) -> float:
        """Length of T2→M [m]; equals Δs_MT1 by symmetry."""
        return self.ds_MT1

    @property
    def arc(self) -> float:
        """Arc length T1→T2, βR [m]."""
        return self.beta * self.R

    @property
    def total(self) -> float:
        """Length of the whole path B→M→T1→T2→M→E [m]."""
        return self.ds_BM + self.ds_MT1 + self.arc + self.ds_T2M + self.ds_ME

    @property
    def rotation(self) -> FloatArray:
        """``(3, 3)`` rotation of the local frame: columns ξ̂, η̂, ζ̂ in world coordinates."""
        return self.T[:3, :3]


def corner_geometry(
    B: Any, M: Any, E: Any, *, delta: float | None = None, radius: float | None = None
) -> CornerGeometry:
    """Fit the loop to the corner B→M→E. Give exactly one of ``delta`` (|MO1| [m]) or ``radius`` (R [m]).

    Raises :class:`DegenerateCorner` for coincident or collinear points and :class:`InvalidInput` for anything
    that is not three finite numbers or a finite positive length.
    """
    B, M, E = as_point("B", B), as_point("M", M), as_point("E", E)
    if (delta is None) == (radius is None):
        raise InvalidInput("delta", "give exactly one of delta and radius", "either --delta D or --radius R [m]")
    a, d = M - B, M - E
    len_a, len_d = float(np.linalg.norm(a)), float(np.linalg.norm(d))
    if len_a < MIN_SEGMENT_LENGTH:
        raise DegenerateCorner("B", "B and M coincide", f"B at least {MIN_SEGMENT_LENGTH:g} m from M")
    if len_d < MIN_SEGMENT_LENGTH:
        raise DegenerateCorner("E", "E and M coincide", f"E at least {MIN_SEGMENT_LENGTH:g} m from M")
    a_hat, d_hat = a / len_a, d / len_d
    sine = float(np.linalg.norm(np.cross(a_hat, d_hat)))
    cosine = float(a_hat @ d_hat)
    if sine < MIN_CORNER_SINE:
        problem = (
            "B, M, E are collinear and the path runs straight through M (no corner)"
            if cosine < 0
            else "B, M, E are collinear and E lies back on the line BM (a full reversal)"
        )
        raise DegenerateCorner("E", problem, "E off the line BM, so that B, M, E make a corner")
    corner_angle = math.atan2(sine, cosine)  # angle BME = angle between â and d̂
    half_sine = math.sin(corner_angle / 2)
    if radius is not None:
        R = as_positive("radius", radius, "m")
        delta = R / half_sine
    else:
        delta = as_positive("delta", delta, "m")
        R = delta * half_sine  # distance from O1 to the line BM
    b = a_hat + d_hat
    b_hat = b / np.linalg.norm(b)
    O1 = M + delta * b_hat
    ds_MT1 = delta * math.cos(corner_angle / 2)  # Pythagoras: sqrt(Δ² − R²)
    T1, T2 = M + ds_MT1 * a_hat, M + ds_MT1 * d_hat
    beta = math.pi + corner_angle
    beta_b = math.pi - beta / 2  # Eq. (11)
    xi = -b_hat
    eta = a_hat - (a_hat @ b_hat) * b_hat
    eta /= np.linalg.norm(eta)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = xi, eta, np.cross(xi, eta), O1
    return CornerGeometry(
        B=B, M=M, E=E, O1=O1, T1=T1, T2=T2, a_hat=a_hat, d_hat=d_hat, b_hat=b_hat, T=T,
        R=R, delta=float(delta), beta=beta, beta_b=beta_b, corner_angle=corner_angle,
        ds_BM=len_a, ds_MT1=ds_MT1, ds_ME=len_d,
    )
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray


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
        n = self.t.shape[0]
        if self.t.shape != (n,) or self.segment.shape != (n,) or self.distance.shape != (n,):
            raise ValueError("CartesianSamples.t, .segment and .distance must have shape (N,)")
        for name in ("position", "velocity", "acceleration", "jerk"):
            if getattr(self, name).shape != (n, 3):
                raise ValueError(f"CartesianSamples.{name} must have shape (N, 3) with N = {n}")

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
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if t.ndim != 1:
            raise InvalidInput("t", f"times have shape {t.shape}", "a 1-D array of times [s]")
        t_e = self.timing.t_e
        if not np.all(np.isfinite(t)) or (t.size and (t.min() < 0.0 or t.max() > t_e)):
            raise InvalidInput("t", "times outside the plan", f"finite times in [0, {t_e:.6g}] s")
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
                                jerk=out[3], distance=distance)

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
                                 f"dt >= {t_e / (MAX_SAMPLES - 2):.3g} s (at most {MAX_SAMPLES} samples)")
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
              radius: float | None = None) -> LoopTrajectory:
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
                           "a loop speed and path lengths that give a finite, positive plan")
    timing = LoopTiming(t_BM=t_BM, t_MT1=t_MT1, t_A=t_A, t_T2M=t_T2M, t_ME=t_ME, p_BM=law_BM.p, p_ME=law_ME.p,
                        tau=tau, t_e=t_e)
    return LoopTrajectory(geometry=g, timing=timing, v_max=v_max, law_BM=law_BM, law_ME=law_ME)
