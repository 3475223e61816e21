"""The transition of a curved corner (loop or blend): a plain arc, or clothoid–arc–clothoid so the acceleration
is continuous (``transition="clothoid"``). Shared by :mod:`~loopkin.paths.strategies.loop` and
:mod:`~loopkin.paths.strategies.blend`: the clothoid length rule, the turn's angle, the refusal of collinear legs
and the pieces of a :class:`~loopkin.paths.corners.Turn`."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from loopkin.errors import DegenerateCorner, InvalidInput
from loopkin.paths.corners import MIN_CORNER_SINE, TRANSITIONS, Turn, check_bounded, corner_sine
from loopkin.paths.path import Piece
from loopkin.paths.strategies.base import CornerSite, PolylineOptions
from loopkin.paths.timing import Constant

__all__ = ["TRANSITIONS", "check_turnable", "clothoid_length_rule", "smallest_radius", "turn_angle", "turn_pieces"]


def clothoid_length_rule(options: PolylineOptions, v: float, angle: float) -> Callable[[float], float]:
    """L [m] as a function of R [m] for this plan's transition options at speed ``v`` [m/s] on a turn of
    ``angle`` Θ [rad]: 0 without clothoids, the given length, the length whose peak jerk is ``jerk_max``, or
    the default min(R, R Θ / 2)."""
    if options.transition == "none":
        return lambda R: 0.0
    if options.clothoid_length is not None:
        length = options.clothoid_length
        return lambda R: length
    if options.jerk_max is not None:
        J = options.jerk_max

        def from_jerk(R: float) -> float:
            # Peak jerk on a clothoid at speed v: v³ √(1/(R L)² + 1/R⁴) = J  →  L = 1 / (R √(J²/v⁶ − 1/R⁴)).
            excess = (J / v**3) ** 2 - 1.0 / R**4
            if excess <= 0.0:
                raise InvalidInput(
                    "jerk_max",
                    f"jerk_max={J:g} m/s³ is below v³/R² = {v**3 / R**2:.6g} m/s³, the jerk of the arc itself",
                    f"jerk_max > {v**3 / R**2:.6g} m/s³, a larger radius or a lower vmax",
                )
            return 1.0 / (R * math.sqrt(excess))

        return from_jerk

    def default(R: float) -> float:
        return min(R, 0.5 * R * angle)

    return default


def smallest_radius(options: PolylineOptions) -> float:
    """Below this radius [m] no clothoid keeps the peak jerk within ``jerk_max`` (the arc alone has v³/R²)."""
    return 0.0 if options.jerk_max is None else math.sqrt(options.v_max**3 / options.jerk_max)


def turn_angle(site: CornerSite, long_way: bool) -> float:
    """Heading change Θ [rad] of the turn at ``site``: the deflection (a blend) or 2π minus it (a loop)."""
    deflection = math.acos(float(np.clip(site.a_hat @ site.e_hat, -1.0, 1.0)))
    return 2 * math.pi - deflection if long_way else deflection


def check_turnable(site: CornerSite, strategy: str) -> None:
    """Refuse (anti)parallel legs, where no loop or blend can be fitted (:class:`DegenerateCorner`)."""
    a_hat, e_hat = site.a_hat, site.e_hat
    if corner_sine(a_hat, e_hat) < MIN_CORNER_SINE:
        straight = a_hat @ e_hat > 0
        raise DegenerateCorner(
            "corners",
            f"corner {site.name} (waypoint {site.waypoint}): the legs are collinear ("
            + ("the path runs straight on" if straight else "a full reversal")
            + f"), so a {strategy} cannot be fitted",
            f"a stop at {site.name}, or waypoint {site.waypoint} off the line",
        )


def turn_pieces(site: CornerSite, t: Turn) -> list[Piece]:
    """The curved part of turn ``t`` at ``site`` as pieces at v_max: [clothoid1,] arc[, clothoid2], after
    refusing derived points out of range."""
    name = site.name
    check_bounded(
        "corners",
        {f"{name} centre": t.centre, f"{name} TS": t.TS, f"{name} ST": t.ST},
        "a corner that is not nearly straight or reversed",
    )
    v = site.v_max
    return [Piece(f"{site.prefix}{label}", seg, Constant(v, seg.length)) for label, seg in t.segments()]
