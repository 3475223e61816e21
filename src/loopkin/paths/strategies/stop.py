"""The ``stop`` corner strategy: the tool comes to rest at the corner point (the legs brake to it and start up
from it); no pieces of its own."""

from __future__ import annotations

from typing import ClassVar

from loopkin.inputs import FloatArray
from loopkin.paths.strategies.base import BuiltCorner, CornerSite, CornerStrategy, Variant


class Stop(CornerStrategy):
    """Come to rest exactly at the corner point."""

    name: ClassVar[str] = "stop"
    variants: ClassVar[tuple[Variant, ...]] = (Variant("stop", "none", ()),)

    def leg_speed(self, v_max: float) -> float:
        return 0.0

    def passages(self, built: BuiltCorner, times: FloatArray) -> tuple[float, ...]:
        return (float(times[0]),)  # at rest at the point, where the next leg starts

    def build(self, site: CornerSite) -> BuiltCorner:
        return BuiltCorner((), site.point, site.point, None, {}, {site.name: site.point})
