"""A held corner speed (``corner_speed`` V, ``corner_hold`` D): the stretches of arc length where x = ṡ² = V² is
fixed, at every loop corner M (passed twice) — the last D metres of the leg into M and the first D metres of the
leg out of it (u = 0 there, so the tool speed is V exactly). Read by both laws: :mod:`loopkin.speedlaw.solver`
(second order) and :mod:`loopkin.speedlaw.jerk` (jerk-limited)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from loopkin.errors import InvalidInput
from loopkin.inputs import as_positive
from loopkin.paths.segments import Line
from loopkin.speedlaw.joint_path import PathPlan


@dataclass(frozen=True)
class CornerHold:
    """Stretches [m] of arc length where x = V² is fixed: ``stretches`` ((start, end), …), ``speed`` V [m/s]."""

    speed: float
    stretches: tuple[tuple[float, float], ...]


def held_stretches(plan: PathPlan, corner_speed: float | None, hold: float | None) -> CornerHold | None:
    """The held stretches of ``plan`` for ``corner_speed`` V [m/s] and ``hold`` D [m] (see the module docstring).

    Raises :class:`InvalidInput` naming ``corner_speed`` (not positive and finite, or the plan has no loop corner)
    or ``corner_hold`` (given without a corner speed, not positive, or longer than a leg next to M).
    """
    if corner_speed is None:
        if hold is not None:
            raise InvalidInput("corner_hold", "given without corner_speed", "corner_speed V with corner_hold D")
        return None
    speed = as_positive("corner_speed", corner_speed, "m/s")
    d = 0.0 if hold is None else as_positive("corner_hold", hold, "m")
    loops = [m for m in plan.marks if len(m.passages) == 2]
    if not loops:
        raise InvalidInput("corner_speed", "the path has no loop corner", "a path with at least one loop corner")
    path = plan.path
    starts = path.starts
    stretches: list[tuple[float, float]] = []
    for mark in loops:
        s1, s2 = (float(v) for v in plan.sample(np.array([t for _, t in mark.passages])).distance)
        into = int(np.argmin(np.abs(starts[1:] - s1)))  # the piece that ends at the first passage
        out = int(np.argmin(np.abs(starts[:-1] - s2)))  # the piece that starts at the second
        for k, label in ((into, "into"), (out, "out of")):
            segment = path.pieces[k].segment
            if d > 0.0 and (not isinstance(segment, Line) or segment.length < d):
                raise InvalidInput(
                    "corner_hold",
                    f"{d:g} m is longer than the straight leg {label} {mark.label} ({segment.length:.6g} m)",
                    f"corner_hold <= {segment.length:.6g} m",
                )
        stretches += [(s1 - d, s1), (s2, s2 + d)]
    return CornerHold(speed=speed, stretches=tuple(stretches))
