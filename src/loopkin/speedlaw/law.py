"""A speed law s(t) along a whole path: nodes s_i [m] with x_i = ṡ_i², constant s̈ on each interval.

``law(t, order)`` / ``law.sample(t)`` answer s, ṡ, s̈, s⃛ at any times (STYLE.md: one call for every time-parametrised
thing); :func:`cartesian` composes it with the plan's geometry into :class:`~loopkin.paths.path.CartesianSamples`
whose positions are the segments' own p(s) (so FK of the solved joints is on the planned path).

On an inner interval i, with ṡ_i = √x_i and u_i = (x_{i+1} − x_i)/(2 Δs_i): duration Δt_i = 2 Δs_i/(ṡ_i + ṡ_{i+1})
and, at τ = t − t_i, s = s_i + ṡ_i τ + u_i τ²/2, ṡ = ṡ_i + u_i τ, s̈ = u_i, s⃛ = 0 (exact: x is linear in s there).

The first and last intervals are constant-jerk ramps, so that the law starts and ends at rest with zero
acceleration (as the paper's law does): from rest, s − s_0 = j τ³/6 gives x = x_1 w^{4/3} with w = (s − s_0)/Δ,
s̈ = (2/3)(x_1/Δ) w^{1/3}, duration 3Δ/ṡ_1 and s⃛ = (2/9) ṡ_1³/Δ²; the last interval is its mirror image. The grid
makes those two intervals short (:mod:`loopkin.speedlaw.grid`), so the ramps cost little time.

On every interval, s̈ and x at the fraction w are linear in the two node values (:func:`coefficients`), which is what
makes the limits linear constraints on the nodes at any point of an interval (:mod:`loopkin.speedlaw.reachability`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from loopkin.errors import InvalidInput
from loopkin.inputs import FloatArray, as_times, require_shape
from loopkin.paths.path import CartesianSamples
from loopkin.speedlaw.joint_path import PathPlan, geometric_samples


@dataclass(frozen=True)
class LawSamples:
    """The law at N times: ``t`` (N,) [s], ``s`` [m], ``sd`` ṡ [m/s], ``sdd`` s̈ [m/s²], ``sddd`` s⃛ [m/s³],
    ``interval`` (N,) the grid interval and ``piece`` (N,) the path piece each sample lies on."""

    t: FloatArray
    s: FloatArray
    sd: FloatArray
    sdd: FloatArray
    sddd: FloatArray
    interval: NDArray[np.intp]
    piece: NDArray[np.intp]


class TimeLaw(Protocol):
    """What :func:`cartesian` and :mod:`loopkin.speedlaw.verify` read of a speed law (:class:`NodeLaw`, and the
    jerk-limited :class:`~loopkin.speedlaw.smooth.SmoothLaw`)."""

    @property
    def duration(self) -> float: ...

    @property
    def times(self) -> FloatArray: ...

    @property
    def acceleration_jumps(self) -> FloatArray: ...

    def sample(self, t: Any) -> LawSamples: ...


@dataclass(frozen=True)
class Active:
    """Where one limit binds: ``joint`` (or ``tool``), ``quantity``, ``limit`` (its value, SI units), and
    ``stretches`` ((start, end) [m] of arc length, merged over adjacent grid intervals)."""

    joint: str
    quantity: str
    limit: float
    stretches: tuple[tuple[float, float], ...]

    def record(self) -> dict[str, Any]:
        return {
            "joint": self.joint,
            "quantity": self.quantity,
            "limit": self.limit,
            "stretches": [list(s) for s in self.stretches],
        }


@dataclass(frozen=True)
class Coefficients:
    """s̈ = ``u0`` x_i + ``u1`` x_{i+1} and x = ``x0`` x_i + ``x1`` x_{i+1} at fractions w of each interval (I, P)."""

    u0: FloatArray
    u1: FloatArray
    x0: FloatArray
    x1: FloatArray


def coefficients(delta: FloatArray, w: FloatArray, index: NDArray[np.intp] | None = None) -> Coefficients:
    """The :class:`Coefficients` at fractions ``w`` (K, P) (NaN allowed: padding) of the intervals ``index`` (K,)
    (default all: K = I) of a grid with interval lengths ``delta`` (I,) [m]; the first and the last interval of
    the grid are the end ramps (module docstring)."""
    at = np.arange(delta.size) if index is None else index
    d = delta[at][:, None]
    u1 = np.broadcast_to(1.0 / (2.0 * d), w.shape).copy()
    u0, x0, x1 = -u1, 1.0 - w, w.copy()
    head, tail = at == 0, at == delta.size - 1
    wf, wl = w[head], 1.0 - w[tail]
    u0[head], u1[head], x0[head], x1[head] = 0.0, (2.0 / 3.0) * np.cbrt(wf) / delta[0], 0.0, wf ** (4.0 / 3.0)
    u0[tail], u1[tail], x0[tail], x1[tail] = -(2.0 / 3.0) * np.cbrt(wl) / delta[-1], 0.0, wl ** (4.0 / 3.0), 0.0
    return Coefficients(u0=u0, u1=u1, x0=x0, x1=x1)


class SampledLaw:
    """The calls every speed law answers from its own ``sample(t)`` and ``duration`` (one call for every
    time-parametrised thing: ``law(t, order)``, as a path's ``path(s, order)``)."""

    @property
    def duration(self) -> float:
        raise NotImplementedError

    def sample(self, t: Any) -> LawSamples:
        raise NotImplementedError

    def __call__(self, t: Any, order: int = 0) -> FloatArray:
        """(N,) d^order s / dt^order at times ``t`` [s] (order 0..3: m, m/s, m/s², m/s³)."""
        at = self.sample(t)
        return (at.s, at.sd, at.sdd, at.sddd)[order]

    def times_uniform(self, dt: float) -> FloatArray:
        """Times 0, dt, 2 dt, … ending exactly at the end [s]."""
        n = int(np.floor(self.duration / dt + 1e-9))
        t: FloatArray = np.arange(n + 1, dtype=np.float64) * float(dt)
        if self.duration - t[-1] > 1e-9 * dt:
            t = np.append(t, self.duration)
        t[-1] = self.duration
        return t


@dataclass(frozen=True, eq=False)
class NodeLaw(SampledLaw):
    """The law on a grid: ``s`` (I + 1,) nodes [m], ``x`` (I + 1,) ṡ² there [m²/s²], ``piece`` (I,) the path piece of
    each interval; ``binding`` where each limit is active; ``refinements`` how many rounds of interior points the
    solver added."""

    s: FloatArray
    x: FloatArray
    piece: NDArray[np.intp]
    binding: tuple[Active, ...] = ()
    refinements: int = 0

    def __post_init__(self) -> None:
        require_shape("NodeLaw.s", self.s, (None,))
        require_shape("NodeLaw.x", self.x, self.s.shape)
        require_shape("NodeLaw.piece", self.piece, (self.s.size - 1,))
        speed = np.sqrt(np.maximum(self.x, 0.0))
        if np.any(speed[:-1] + speed[1:] <= 0.0):
            k = int(np.flatnonzero(speed[:-1] + speed[1:] <= 0.0)[0])
            raise InvalidInput(
                "x",
                f"the law stops between s = {self.s[k]:.6g} and {self.s[k + 1]:.6g} m",
                "a positive speed inside the path",
            )

    @functools.cached_property
    def speed(self) -> FloatArray:
        """(I + 1,) ṡ at the nodes [m/s]."""
        return np.sqrt(np.maximum(self.x, 0.0))

    @property
    def u(self) -> FloatArray:
        """(I,) s̈ on each inner interval [m/s²] (the ramps' entries are their s̈ at the inner node)."""
        delta = np.diff(self.s)
        u = (self.x[1:] - self.x[:-1]) / (2.0 * delta)
        u[0] = (2.0 / 3.0) * self.x[1] / delta[0]
        u[-1] = -(2.0 / 3.0) * self.x[-2] / delta[-1]
        return np.asarray(u)

    @functools.cached_property
    def times(self) -> FloatArray:
        """(I + 1,) time at each node [s]."""
        speed = self.speed
        delta = np.diff(self.s)
        dt = 2.0 * delta / (speed[:-1] + speed[1:])
        dt[0] = 3.0 * delta[0] / speed[1]
        dt[-1] = 3.0 * delta[-1] / speed[-2]
        return np.concatenate([[0.0], np.cumsum(dt)])

    @property
    def duration(self) -> float:
        """Total time [s]."""
        return float(self.times[-1])

    @property
    def acceleration_jumps(self) -> FloatArray:
        """Times [s] where s̈ steps: every node (s̈ is constant on each interval)."""
        return self.times

    def sample(self, t: Any) -> LawSamples:
        """s, ṡ, s̈, s⃛ at times ``t`` (N,) in [0, duration] [s]."""
        t = as_times("t", t, within=(0.0, self.duration))
        nodes = self.times
        i = np.clip(np.searchsorted(nodes, t, side="right") - 1, 0, self.piece.size - 1)
        tau = t - nodes[i]
        u = self.u[i]
        sd = self.speed[i] + u * tau
        s = np.clip(self.s[i] + self.speed[i] * tau + 0.5 * u * tau**2, self.s[i], self.s[i + 1])
        sdd, sddd = u.copy(), np.zeros(t.size)
        delta = np.diff(self.s)
        for k, node, edge, sign in ((0, 1, 0, 1.0), (delta.size - 1, -2, -1, -1.0)):
            on = i == k
            if not on.any():
                continue
            v, d = self.speed[node], delta[k]
            clock = tau[on] if sign > 0 else nodes[-1] - t[on]  # time since the start or until the end
            w = np.clip(clock * v / (3.0 * d), 0.0, 1.0) ** 3
            s[on] = self.s[edge] + sign * d * w
            sd[on] = v * np.cbrt(w) ** 2
            sdd[on] = sign * (2.0 / 3.0) * v**2 / d * np.cbrt(w)
            sddd[on] = (2.0 / 9.0) * v**3 / d**2
        return LawSamples(t=t, s=s, sd=np.maximum(sd, 0.0), sdd=sdd, sddd=sddd, interval=i, piece=self.piece[i])


def cartesian(plan: PathPlan, law: TimeLaw, t: Any) -> CartesianSamples:
    """The tool motion of ``plan`` timed by ``law`` at times ``t`` (N,) [s]."""
    at = law.sample(t)
    rates = np.stack([at.s, at.sd, at.sdd, at.sddd])
    return geometric_samples(plan, at.piece, at.s, rates, at.t)
