"""The feasibility findings of one path, together: the fits, the base placements, the corner strategies compared
and the loop radius swept, as one record (the demo's ``feasibility.json``)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from loopkin.feasibility.compare import Comparison
from loopkin.feasibility.fit_result import Fit
from loopkin.feasibility.place import PlaceResult
from loopkin.feasibility.sweep import RadiusSweep
from loopkin.inputs import FloatArray


@dataclass(frozen=True)
class LawProfile:
    """The tool speed along one arm's path under the paper's law and under the fastest law (issue 24's figure).

    ``paper_distance``, ``paper_speed``: (N,) distance along the path [m] and tool speed |v| [m/s] of the paper's
    law at its fastest feasible constant speed ``paper_v`` [m/s] (:class:`~loopkin.feasibility.Fit`; all None when
    no constant speed is feasible: ``paper_binding`` then says why), its cycle ``paper_cycle_time`` [s], the joint
    and limit that bind it (``paper_binding``) at ``paper_binding_distance`` [m]; ``distance``, ``speed``, ``t``:
    (M,) the same of the fastest law (``t`` [s] its times), its ``cycle_time`` [s] and ``binding``, per limit
    active somewhere its ``joint``, ``quantity``, ``limit`` and ``stretches`` [[s0, s1], …] of distance [m]."""

    arm: str
    paper_v: float | None
    paper_cycle_time: float | None
    paper_binding: str
    paper_binding_distance: float | None
    paper_distance: FloatArray | None
    paper_speed: FloatArray | None
    cycle_time: float
    t: FloatArray
    distance: FloatArray
    speed: FloatArray
    binding: tuple[Mapping[str, Any], ...]

    def __post_init__(self) -> None:
        if self.t.shape != self.distance.shape or self.t.shape != self.speed.shape or self.t.ndim != 1:
            raise ValueError(
                f"LawProfile: t, distance, speed must be (M,) alike, got {self.t.shape}, "
                f"{self.distance.shape}, {self.speed.shape}"
            )
        if self.paper_distance is not None and (
            self.paper_speed is None or self.paper_distance.shape != self.paper_speed.shape
        ):
            raise ValueError("LawProfile: paper_distance and paper_speed must be (N,) alike")

    @property
    def ratio(self) -> float | None:
        """The fastest law's cycle time over the paper's law's (None: no constant speed is feasible)."""
        return None if self.paper_cycle_time is None else self.cycle_time / self.paper_cycle_time

    def record(self) -> dict[str, Any]:
        """The entry of ``speed_laws.json``: both laws' cycle times and bindings (SI units; no samples)."""
        return {
            "arm": self.arm,
            "paper": {
                "v_max": self.paper_v,
                "cycle_time": self.paper_cycle_time,
                "binding": self.paper_binding,
                "binding_distance": self.paper_binding_distance,
            },
            "fastest": {
                "cycle_time": self.cycle_time,
                "binding": [dict(b) for b in self.binding],
                "tool_speed_peak": float(np.max(self.speed)),
            },
            "ratio": self.ratio,
        }


@dataclass(frozen=True)
class FeasibilityReport:
    """What :func:`~loopkin.feasibility.fit`, :func:`~loopkin.feasibility.place`,
    :func:`~loopkin.feasibility.compare` and :func:`~loopkin.feasibility.radius_sweep` found on one path.

    ``fits`` one per arm; ``placements`` one per arm; ``comparison`` every strategy on every arm, each at its own
    fastest feasible speed and all at ``common_speed`` [m/s]; ``sweeps`` per arm the loop's fastest speed against
    its radius (empty when no loop was swept) around ``loop_radius`` [m] (the compared loop's radius, None when
    none was swept); ``budget`` one line saying how small a search the placements ran (shown with them); ``laws``
    per arm the tool speed along the path under both speed laws (:class:`LawProfile`; empty: not computed).
    """

    fits: tuple[Fit, ...]
    placements: tuple[PlaceResult, ...]
    comparison: Comparison
    sweeps: tuple[RadiusSweep, ...]
    loop_radius: float | None
    common_speed: float
    budget: str
    laws: tuple[LawProfile, ...] = ()

    def record(self) -> dict[str, Any]:
        """The document ``{"fit": [...], "place": [...], "compare": {...}, "radius_sweep": [...]}`` (SI units)."""
        return {
            "fit": [f.record() for f in self.fits],
            "place": [p.record() for p in self.placements],
            "compare": self.comparison.record(),
            "radius_sweep": [s.record() for s in self.sweeps],
        }
