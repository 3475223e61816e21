"""A speed law with continuous acceleration: x = ṡ² piecewise quadratic in s (C¹), for jerk-limited motion.

On an inner interval i of length Δ, with d = dx/ds at the nodes, x(τ) = x_i + d_i τ + (d_{i+1} − d_i) τ²/(2Δ)
(τ = s − s_i), so s̈ = x′/2 is continuous and s⃛ = (x″/2) ṡ is bounded; the nodes satisfy
x_{i+1} = x_i + (d_i + d_{i+1}) Δ/2. Next to a node at rest (the path's ends, and every curvature step of the path
when jerk is limited: there q̈ = q′ s̈ + q″ ṡ² could not stay continuous at ṡ > 0) the interval is a constant-jerk
ramp, x = x_f w^{4/3} from the rest node (as the second-order law's end ramps, :mod:`loopkin.speedlaw.law`), whose
slope at the far node is (4/3) x_f/Δ.

Time on an inner interval is ∫ dσ/√x(σ) by 16-point Gauss–Legendre quadrature (x > 0 there); s(t) is found by
Newton's method on that integral (dt/ds = 1/√x), so ``law(t, order)`` answers s, ṡ, s̈, s⃛ at any t.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from loopkin.inputs import FloatArray, as_times, require_shape
from loopkin.speedlaw.law import Active, LawSamples, SampledLaw

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(16)
_NEWTON = 30


@dataclass(frozen=True, eq=False)
class SmoothLaw(SampledLaw):
    """``s``, ``x``, ``d`` (I + 1,) nodes [m], ṡ² [m²/s²] and dx/ds [m/s²·2]; ``ramp`` (I,) +1 where the interval
    leaves a rest node, −1 where it arrives at one, 0 for an inner (quadratic) interval; ``piece`` (I,) the path
    piece of each interval; ``binding`` where each limit is active; ``scale`` the final uniform slow-down factor on x
    (1: none was needed)."""

    s: FloatArray
    x: FloatArray
    d: FloatArray
    ramp: NDArray[np.intp]
    piece: NDArray[np.intp]
    binding: tuple[Active, ...] = ()
    scale: float = 1.0
    iterations: int = 0

    def __post_init__(self) -> None:
        require_shape("SmoothLaw.s", self.s, (None,))
        for name in ("x", "d"):
            require_shape(f"SmoothLaw.{name}", getattr(self, name), self.s.shape)
        require_shape("SmoothLaw.ramp", self.ramp, (self.s.size - 1,))

    def _x(self, i: NDArray[np.intp], tau: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """x, x′, x″ on inner intervals ``i`` at τ [m] from their start."""
        delta = self.s[i + 1] - self.s[i]
        curv = (self.d[i + 1] - self.d[i]) / delta
        return self.x[i] + self.d[i] * tau + 0.5 * curv * tau**2, self.d[i] + curv * tau, curv

    def _elapsed(self, i: NDArray[np.intp], tau: FloatArray) -> FloatArray:
        """∫_0^τ dσ/√x(σ) on inner intervals ``i`` [s]."""
        sigma = 0.5 * tau[:, None] * (_NODES[None, :] + 1.0)
        x, _, _ = self._x(np.repeat(i[:, None], _NODES.size, axis=1), sigma)
        return np.asarray(0.5 * tau * (_WEIGHTS / np.sqrt(np.maximum(x, 1e-300))).sum(axis=1))

    @functools.cached_property
    def times(self) -> FloatArray:
        """(I + 1,) time at each node [s]."""
        delta = np.diff(self.s)
        dt = np.empty(delta.size)
        inner = np.flatnonzero(self.ramp == 0)
        dt[inner] = self._elapsed(inner, delta[inner])
        up, down = np.flatnonzero(self.ramp > 0), np.flatnonzero(self.ramp < 0)
        dt[up] = 3.0 * delta[up] / np.sqrt(self.x[up + 1])
        dt[down] = 3.0 * delta[down] / np.sqrt(self.x[down])
        return np.concatenate([[0.0], np.cumsum(dt)])

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    @property
    def acceleration_jumps(self) -> FloatArray:
        """None: s̈ is continuous (x is C¹, and the ramps start and end at rest with s̈ = 0)."""
        return np.zeros(0)

    def sample(self, t: Any, before: bool = False) -> LawSamples:
        """s, ṡ, s̈, s⃛ at times ``t`` (N,) in [0, duration] [s]. A time at a node belongs to the interval after it,
        or with ``before`` to the one before it: its limit from the left (s⃛ steps at the nodes, x″ does)."""
        t = as_times("t", t, within=(0.0, self.duration))
        nodes = self.times
        i = np.clip(np.searchsorted(nodes, t, side="left" if before else "right") - 1, 0, self.ramp.size - 1)
        delta = np.diff(self.s)[i]
        s, sd, sdd, sddd = (np.zeros(t.size) for _ in range(4))
        kind = self.ramp[i]
        for sign in (1, -1):
            on = kind == sign
            if not on.any():
                continue
            k = i[on]
            v = np.sqrt(self.x[k + 1] if sign > 0 else self.x[k])
            clock = t[on] - nodes[k] if sign > 0 else nodes[k + 1] - t[on]
            w = np.clip(clock * v / (3.0 * delta[on]), 0.0, 1.0) ** 3
            s[on] = np.where(sign > 0, self.s[k] + delta[on] * w, self.s[k + 1] - delta[on] * w)
            sd[on] = v * np.cbrt(w) ** 2
            sdd[on] = sign * (2.0 / 3.0) * v**2 / delta[on] * np.cbrt(w)
            sddd[on] = (2.0 / 9.0) * v**3 / delta[on] ** 2
        on = kind == 0
        if on.any():
            k = i[on]
            target = t[on] - nodes[k]
            x0 = self.x[k]
            tau = np.clip(target * np.sqrt(x0), 0.0, delta[on])
            for _ in range(_NEWTON):
                x, _, _ = self._x(k, tau)
                step = (self._elapsed(k, tau) - target) * np.sqrt(np.maximum(x, 1e-300))
                tau = np.clip(tau - step, 0.0, delta[on])
                if np.all(np.abs(step) <= 1e-15 * np.maximum(delta[on], 1e-300)):
                    break
            x, dx, ddx = self._x(k, tau)
            s[on] = self.s[k] + tau
            sd[on] = np.sqrt(np.maximum(x, 0.0))
            sdd[on] = 0.5 * dx
            sddd[on] = 0.5 * ddx * sd[on]
        return LawSamples(t=t, s=s, sd=sd, sdd=sdd, sddd=sddd, interval=i, piece=self.piece[i])
