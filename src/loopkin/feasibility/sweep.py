"""The effect of loop size: the fastest feasible speed and cycle time of an arm against the loop radius
(:func:`radius_sweep`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from loopkin.feasibility.fit import fit
from loopkin.feasibility.fit_result import json_number
from loopkin.inputs import FloatArray, renamed_keyword
from loopkin.paths.plan import Plan
from loopkin.robots import Arm

if TYPE_CHECKING:
    from loopkin.ik.tasks import Orientation


@dataclass(frozen=True)
class RadiusSweep:
    """The fastest feasible speed ``v_max`` (R,) [m/s] and ``cycle_time`` (R,) [s] of ``arm`` against the loop
    radius ``radius`` (R,) [m] (NaN where the loop cannot be planned or no speed is feasible; ``binding`` says)."""

    arm: str
    radius: FloatArray
    v_max: FloatArray
    cycle_time: FloatArray
    binding: tuple[str, ...]

    def record(self) -> dict[str, Any]:
        return {
            "arm": self.arm,
            "radius": self.radius.tolist(),
            "v_max": [json_number(v) for v in self.v_max],
            "cycle_time": [json_number(c) for c in self.cycle_time],
            "binding": list(self.binding),
        }


@renamed_keyword("samples", "fit_samples")
def radius_sweep(
    plan_with_radius: Callable[[float], Plan],
    arm: Arm,
    radii: Any,
    *,
    branch: str | None = None,
    fit_samples: int = 600,
    ik: str | None = None,
    orientation: Orientation | str | None = None,
) -> RadiusSweep:
    """:func:`fit` of ``plan_with_radius(R)`` (a loop of radius R [m]) for each of ``radii`` on ``arm``, on a grid
    of ``fit_samples`` (``samples``: its old name, deprecated; ``ik`` and ``orientation`` as for
    :func:`~loopkin.pipeline.solve_arm`)."""
    from loopkin.errors import LoopkinError

    radii = np.asarray(radii, dtype=float)
    v, cycle, binding = np.full(radii.size, np.nan), np.full(radii.size, np.nan), []
    for k, radius in enumerate(radii):
        try:
            result = fit(
                plan_with_radius(float(radius)), arm, branch, fit_samples=fit_samples, ik=ik, orientation=orientation
            )
        except LoopkinError as error:
            binding.append(f"not planned: {error}")
            continue
        if result.feasible:
            v[k], cycle[k] = result.v_max, result.cycle_time
        binding.append(f"{result.binding.joint} {result.binding.quantity}" + ("" if result.feasible else " (any v)"))
    return RadiusSweep(arm.name, radii, v, cycle, tuple(binding))
