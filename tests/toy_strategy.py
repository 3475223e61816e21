"""A corner strategy defined outside loopkin, to show that adding one is one class plus one registration: ``dwell``
stops at the corner point like ``stop`` and then waits there for ``DWELL`` seconds before the next leg starts."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from loopkin.paths.path import Piece
from loopkin.paths.segments import Line
from loopkin.paths.strategies import BuiltCorner, CornerSite, CornerStrategy
from loopkin.paths.timing import LawSample, SpeedLaw

#: How long the tool waits at the corner [s].
DWELL = 0.0125


@dataclass(frozen=True)
class Wait(SpeedLaw):
    """At rest for ``seconds`` [s]: no distance, no rates."""

    seconds: float

    @property
    def duration(self) -> float:
        return self.seconds

    @property
    def v_start(self) -> float:
        return 0.0

    @property
    def v_end(self) -> float:
        return 0.0

    def sample(self, elapsed, remaining, scale):
        zero = np.zeros_like(elapsed)
        return LawSample(zero, zero, 0.0, 0.0, 0.0)


class Dwell(CornerStrategy):
    """Come to rest at the corner point and wait there :data:`DWELL` seconds."""

    name: ClassVar[str] = "dwell"

    def leg_speed(self, v_max: float) -> float:
        return 0.0

    def passages(self, built, times):
        return (float(times[0]), float(times[-1]))  # arrives, leaves

    def build(self, site: CornerSite) -> BuiltCorner:
        still = Line.between(site.point, site.point, site.a_hat, 0.0)
        return BuiltCorner(
            (Piece(f"{site.prefix}dwell", still, Wait(DWELL)),),
            site.point,
            site.point,
            None,
            {"dwell": DWELL},
            {site.name: site.point},
        )
