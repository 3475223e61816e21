"""Timing laws along a straight segment (paper §1, §2.3).

Every law has the same call, ``law.sample(t)``, returning the distance travelled and its first three time
derivatives as a ``(4, N)`` array: s [m], v [m/s], a [m/s²], jerk [m/s³].
"""

from __future__ import annotations

import functools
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

    @functools.cached_property
    def _scale(self) -> FloatArray:
        """``(4, 1)`` p t_f⁹, p t_f⁸, p t_f⁷, p t_f⁶: the units of S, V, A, J."""
        scale: FloatArray = self.p * self.t_f ** np.array([9.0, 8.0, 7.0, 6.0])
        return scale[:, None]

    def sample(self, t: FloatArray) -> FloatArray:
        """``(4, N)`` array of s, v, a, jerk at times ``t`` (N,) [s] measured from the start of the profile."""
        u = np.asarray(t, dtype=float) / self.t_f
        value = np.empty((4, u.size))
        value[...] = _COEFFS[-1]
        for coef in _COEFFS[-2::-1]:  # Horner, all four polynomials at once
            value *= u
            value += coef
        return value * self._scale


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
