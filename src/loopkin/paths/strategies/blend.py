"""The ``blend`` corner strategy: the circular fillet (with clothoid transitions: clothoid–arc–clothoid) tangent
to both legs, at v_max; it misses the corner point by the tolerance ε and cuts the legs short at its tangent
points."""

from __future__ import annotations

import math
from typing import Any, ClassVar

from loopkin.errors import InvalidInput
from loopkin.inputs import FloatArray
from loopkin.paths.corners import size_for, turn
from loopkin.paths.strategies.base import DEFAULT_TOLERANCE, BuiltCorner, CornerSite, CornerStrategy, Variant
from loopkin.paths.strategies.transition import (
    check_turnable,
    clothoid_length_rule,
    smallest_radius,
    turn_angle,
    turn_pieces,
)


class Blend(CornerStrategy):
    """Round the corner on a fillet within ``tolerance`` of it, at v_max."""

    name: ClassVar[str] = "blend"
    parameters: ClassVar[tuple[str, ...]] = ("tolerance", "radius", "transition", "clothoid_length", "jerk_max")
    variants: ClassVar[tuple[Variant, ...]] = (Variant("blend", "none", ("tolerance",)),)
    cuts_legs: ClassVar[bool] = True

    def leg_speed(self, v_max: float) -> float:
        return v_max

    def passages(self, built: BuiltCorner, times: FloatArray) -> tuple[float, ...]:
        arc = len(built.pieces) // 2  # [clothoid1,] arc[, clothoid2]: the middle piece
        return (float(times[arc] + 0.5 * built.pieces[arc].duration),)  # closest to the corner point

    def size_text(self, geometry: dict[str, Any]) -> str:
        return super().size_text(geometry) + f"  misses it by {geometry['miss']:.6g} m"

    def build(self, site: CornerSite) -> BuiltCorner:
        check_turnable(site, self.name)
        try:
            R, L = site.size if site.size is not None else self._resolve(site)
            t = turn(site.point, site.a_hat, site.e_hat, R, L, long_way=False)
        except InvalidInput as error:  # say which corner
            raise site.located(error) from None
        pieces = turn_pieces(site, t)
        record = t.record() | {"delta": t.centre_distance, "miss": t.miss}
        return BuiltCorner(
            tuple(pieces), t.TS, t.ST, (t.R, t.L), record, {site.name: site.point, f"{site.name}.O": t.centre}
        )

    @staticmethod
    def _resolve(site: CornerSite) -> tuple[float, float]:
        """(R, L) [m] of the blend the options ask for."""
        options = site.options
        angle = turn_angle(site, False)
        L_of_R = clothoid_length_rule(options, site.v_max, angle)
        if options.radius is not None:
            R = options.radius
        else:
            target = DEFAULT_TOLERANCE if options.tolerance is None else options.tolerance
            if options.transition == "none":
                # A plain fillet: |M centre| − R = ε with |M centre| = R / cos(Θ/2)  →  R = ε cos(Θ/2) / (1 − cos(Θ/2)).
                half = math.cos(0.5 * angle)
                R = target * half / (1.0 - half)
            else:
                R = size_for(target, "miss", site.a_hat, site.e_hat, L_of_R, False, smallest_radius(options))
        return R, float(L_of_R(R))
