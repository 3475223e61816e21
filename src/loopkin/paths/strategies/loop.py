"""The ``loop`` corner strategy: the paper's loop (§2.2, Eqs. 4-12), on past the corner point along the incoming
leg's extension, round an arc of angle β = π + ∠(BME), back through the point onto the outgoing leg, at v_max.

Without a clothoid transition it is the paper's own construction (:func:`loopkin.geometry.corner_geometry`, sized
by Δ or R); with one, the clothoid–arc–clothoid :func:`~loopkin.paths.corners.turn` the long way round, sized so
|M centre| = Δ (or of the given R)."""

from __future__ import annotations

from typing import ClassVar

from loopkin.errors import InvalidInput
from loopkin.geometry import CornerGeometry, corner_geometry
from loopkin.inputs import FloatArray
from loopkin.paths.corners import loop_pieces, size_for, turn
from loopkin.paths.path import Piece
from loopkin.paths.segments import Line
from loopkin.paths.strategies.base import DEFAULT_DELTA, BuiltCorner, CornerSite, CornerStrategy, Variant
from loopkin.paths.strategies.transition import (
    check_turnable,
    clothoid_length_rule,
    smallest_radius,
    turn_angle,
    turn_pieces,
)
from loopkin.paths.timing import Constant

_LOOP_SIZE = ("delta", "radius")


class Loop(CornerStrategy):
    """Through the corner point twice, round a loop at v_max (the paper's corner)."""

    name: ClassVar[str] = "loop"
    parameters: ClassVar[tuple[str, ...]] = (*_LOOP_SIZE, "transition", "clothoid_length", "jerk_max")
    variants: ClassVar[tuple[Variant, ...]] = (
        Variant("loop", "none", _LOOP_SIZE),
        Variant("clothoid_loop", "clothoid", (*_LOOP_SIZE, "clothoid_length", "jerk_max")),
    )

    def leg_speed(self, v_max: float) -> float:
        return v_max

    def passages(self, built: BuiltCorner, times: FloatArray) -> tuple[float, ...]:
        return (float(times[0]), float(times[-1]))  # t_M1 and t_M2: the loop's span

    def build(self, site: CornerSite) -> BuiltCorner:
        if site.fitted is not None:  # the paper's loop, fitted (and checked) by its caller
            return self._plain(site, site.fitted)
        check_turnable(site, self.name)
        options, v, name = site.options, site.v_max, site.name
        plain = options.transition == "none"
        try:
            if site.size is not None:
                R, L = site.size
                how = "radius" if plain else None
            else:
                R, L, how = self._resolve(site)
            if how is not None:  # the paper's own fit, by Δ or R
                size = R if how == "radius" else (DEFAULT_DELTA if options.delta is None else options.delta)
                return self._plain(site, corner_geometry(site.before, site.point, site.after, **{how: size}))
            t = turn(site.point, site.a_hat, site.e_hat, R, L, long_way=True)
        except InvalidInput as error:  # say which corner
            raise site.located(error) from None
        curve = turn_pieces(site, t)
        if t.x_M > 0.0:
            raise InvalidInput(
                "clothoid_length",
                f"corner {name} (waypoint {site.waypoint}): with L={t.L:.6g} m the "
                "loop's tangent points fall before the corner point",
                "a shorter clothoid or a larger radius",
            )
        reach = -t.x_M
        pieces: list[Piece] = [
            Piece(f"{site.prefix}MT1", Line.between(t.M, t.TS, site.a_hat, reach), Constant(v, reach)),
            *curve,
            Piece(f"{site.prefix}T2M", Line.between(t.ST, t.M, site.e_hat, reach), Constant(v, reach)),
        ]
        record = t.record() | {"delta": t.centre_distance, "miss": t.miss}
        return BuiltCorner(
            tuple(pieces), site.point, site.point, (t.R, t.L), record, {name: site.point, f"{name}.O": t.centre}
        )

    @staticmethod
    def _plain(site: CornerSite, g: CornerGeometry) -> BuiltCorner:
        """The paper's own loop of geometry ``g`` at ``site`` (Eqs. 4-12)."""
        record = {
            "R": g.R,
            "delta": g.delta,
            "beta": g.beta,
            "beta_b": g.beta_b,
            "O1": g.O1.tolist(),
            "T1": g.T1.tolist(),
            "T2": g.T2.tolist(),
        }
        return BuiltCorner(
            tuple(loop_pieces(g, site.v_max, site.prefix)),
            site.point,
            site.point,
            (g.R, 0.0),
            record,
            {site.name: site.point, f"{site.name}.O1": g.O1},
        )

    @staticmethod
    def _resolve(site: CornerSite) -> tuple[float, float, str | None]:
        """(R, L, how): how is "delta"/"radius" for a plain loop (the paper's own fit), None for a turn."""
        options = site.options
        if options.transition == "none":
            return (options.radius, 0.0, "radius") if options.radius is not None else (0.0, 0.0, "delta")
        L_of_R = clothoid_length_rule(options, site.v_max, turn_angle(site, True))
        if options.radius is not None:
            R = options.radius
        else:
            target = DEFAULT_DELTA if options.delta is None else options.delta
            R = size_for(target, "delta", site.a_hat, site.e_hat, L_of_R, True, smallest_radius(options))
        return R, float(L_of_R(R)), None
