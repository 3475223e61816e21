"""Speed laws along one segment: how far along it the tool is at each time, and the first three derivatives.

A leg between two corners starts and ends at rest (a stop, or the path's ends) or at v_max (a loop or blend):

- 0 → v_max: :class:`StartUp`, the start-up half of the paper's 7th-degree profile (Eqs. 1-3, 7, 9);
- v_max → 0: :class:`Braking`, its braking half, evaluated backwards from the end (exact at the stop, as §2.5's
  shift τ of Eq. 13 gives the same motion);
- 0 → 0: the full rest-to-rest profile, i.e. a start-up half on the first half of the leg and a braking half on the
  second (the profile is antisymmetric about t_f/2, where a = jerk = 0);
- v_max → v_max and every loop or blend: :class:`Constant` (Eqs. 8, 10).

Every law answers ``law.sample(elapsed, remaining, scale)`` for times measured from the segment's start
(``elapsed``) and to its end (``remaining``) [s]; ``scale`` ρ [m] is the segment's canonical scale (1 for lines),
so that the rates come out in the segment's canonical parameter (rad/s on an arc: ω = v / R).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Self

import numpy as np

from loopkin.inputs import FloatArray
from loopkin.timing import Poly7Law

#: A rate: a float when it is the same at every sample (a constant speed), else an (n,) array.
Rate = float | FloatArray


@dataclass(frozen=True)
class LawSample:
    """One law at n times. ``distance``: (n,) [m] from the law's anchor (the segment start, or its end for a law
    that counts the distance still to go); ``coordinate``: the same in canonical units (distance / ρ);
    ``rate1..3``: first to third time derivatives of the forward canonical coordinate [1/s, 1/s², 1/s³]·(m/ρ)."""

    distance: FloatArray
    coordinate: FloatArray
    rate1: Rate
    rate2: Rate
    rate3: Rate


@dataclass(frozen=True)
class SpeedLaw:
    """Base class: a law lasting ``duration`` [s] with speeds ``v_start`` and ``v_end`` [m/s] at its ends."""

    #: Whether :meth:`sample` measures the distance from the segment's end instead of its start.
    from_end: ClassVar[bool] = False

    @property
    def duration(self) -> float:
        raise NotImplementedError

    @property
    def v_start(self) -> float:
        raise NotImplementedError

    @property
    def v_end(self) -> float:
        raise NotImplementedError

    def sample(self, elapsed: FloatArray, remaining: FloatArray, scale: float) -> LawSample:
        raise NotImplementedError

    def record(self) -> dict[str, float | str]:
        return {"law": type(self).__name__.lower(), "duration": self.duration}


@dataclass(frozen=True)
class Constant(SpeedLaw):
    """Constant speed ``v`` [m/s] over ``length`` [m] (Eqs. 8, 10): s = v t, duration length / v."""

    v: float
    length: float

    @property
    def duration(self) -> float:
        return self.length / self.v

    @property
    def v_start(self) -> float:
        return self.v

    @property
    def v_end(self) -> float:
        return self.v

    def sample(self, elapsed: FloatArray, remaining: FloatArray, scale: float) -> LawSample:
        rate = self.v / scale  # ω = v / R on an arc (Eq. 11), v on a line
        return LawSample(self.v * elapsed, rate * elapsed, rate, 0.0, 0.0)


@dataclass(frozen=True)
class HalfProfile(SpeedLaw):
    """Base of the two halves of the 7th-degree ``profile``: each lasts t_f/2 and runs between rest and the
    profile's peak speed."""

    profile: Poly7Law

    @classmethod
    def over(cls, length: float, v_max: float) -> Self:
        """The half that covers ``length`` [m] and peaks at ``v_max`` [m/s] (Eqs. 7, 9)."""
        return cls(Poly7Law.for_segment(length, v_max))

    @property
    def duration(self) -> float:
        return self.profile.t_half

    @property
    def peak_speed(self) -> float:
        """The profile's speed at t_f/2 [m/s]."""
        return float(self.profile.sample(np.array([self.profile.t_half]))[1, 0])

    def _rates(self, t: FloatArray, scale: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """Distance [m] and s, v, a, jerk of the start-up half at ``t`` [s], the last four in canonical units."""
        s, v, a, j = self.profile.sample(t)
        distance = s
        if scale != 1.0:
            s, v, a, j = s / scale, v / scale, a / scale, j / scale
        return distance, s, v, a, j


@dataclass(frozen=True)
class StartUp(HalfProfile):
    """The start-up half [0, t_f/2] of ``profile``: from rest to its peak speed over the segment."""

    @property
    def v_start(self) -> float:
        return 0.0

    @property
    def v_end(self) -> float:
        return self.peak_speed

    def sample(self, elapsed: FloatArray, remaining: FloatArray, scale: float) -> LawSample:
        return LawSample(*self._rates(elapsed, scale))


@dataclass(frozen=True)
class Braking(HalfProfile):
    """The braking half [t_f/2, t_f] of ``profile``: from its peak speed to rest at the segment's end. Evaluated
    as the start-up half run backwards from the end (the profile is antisymmetric in a about t_f/2), so the stop is
    exact: distance still to go s(t_rem), speed v(t_rem), acceleration −a(t_rem), jerk j(t_rem)."""

    from_end: ClassVar[bool] = True

    @property
    def v_start(self) -> float:
        return self.peak_speed

    @property
    def v_end(self) -> float:
        return 0.0

    def sample(self, elapsed: FloatArray, remaining: FloatArray, scale: float) -> LawSample:
        distance, s, v, a, j = self._rates(remaining, scale)
        return LawSample(distance, s, v, -a, j)
