"""The feasibility findings of one path, together: the fits, the base placements, the corner strategies compared
and the loop radius swept, as one record (the demo's ``feasibility.json``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from loopkin.feasibility.compare import Comparison
from loopkin.feasibility.fit import Fit
from loopkin.feasibility.place import PlaceResult
from loopkin.feasibility.sweep import RadiusSweep


@dataclass(frozen=True)
class FeasibilityReport:
    """What :func:`~loopkin.feasibility.fit`, :func:`~loopkin.feasibility.place`,
    :func:`~loopkin.feasibility.compare` and :func:`~loopkin.feasibility.radius_sweep` found on one path.

    ``fits`` one per arm; ``placements`` one per arm; ``comparison`` every strategy on every arm, each at its own
    fastest feasible speed and all at ``common_speed`` [m/s]; ``sweeps`` per arm the loop's fastest speed against
    its radius (empty when no loop was swept) around ``loop_radius`` [m] (the compared loop's radius, None when
    none was swept); ``budget`` one line saying how small a search the placements ran (shown with them).
    """

    fits: tuple[Fit, ...]
    placements: tuple[PlaceResult, ...]
    comparison: Comparison
    sweeps: tuple[RadiusSweep, ...]
    loop_radius: float | None
    common_speed: float
    budget: str

    def record(self) -> dict[str, Any]:
        """The document ``{"fit": [...], "place": [...], "compare": {...}, "radius_sweep": [...]}`` (SI units)."""
        return {"fit": [f.record() for f in self.fits], "place": [p.record() for p in self.placements],
                "compare": self.comparison.record(), "radius_sweep": [s.record() for s in self.sweeps]}  # fmt: skip
