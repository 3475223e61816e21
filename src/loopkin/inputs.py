"""Input validation at the API boundary: finite, right shape, positive. Each failure is an :class:`InvalidInput`."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from loopkin.errors import InvalidInput

FloatArray = NDArray[np.float64]

#: The largest coordinate or length loopkin accepts [m] (and speed [m/s]): far beyond any robot cell, far below
#: where squares and ninth powers of the plan overflow.
MAX_MAGNITUDE = 1e6


def as_point(parameter: str, value: Any) -> FloatArray:
    """Return ``value`` as a finite ``(3,)`` float array [m], or raise :class:`InvalidInput` naming ``parameter``."""
    try:
        point = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInput(parameter, f"{value!r} is not numeric", "three numbers x,y,z [m]") from None
    if point.shape != (3,):
        raise InvalidInput(parameter, f"got {point.size} value(s) with shape {point.shape}", "three numbers x,y,z [m]")
    if not np.all(np.isfinite(point)):
        raise InvalidInput(parameter, f"{point.tolist()} is not finite", "three finite numbers x,y,z [m]")
    if np.abs(point).max() > MAX_MAGNITUDE:
        raise InvalidInput(parameter, f"{point.tolist()} is out of range", f"coordinates within ±{MAX_MAGNITUDE:g} m")
    return point


def as_positive(parameter: str, value: Any, unit: str) -> float:
    """Return ``value`` as a finite float in (0, :data:`MAX_MAGNITUDE`], or raise :class:`InvalidInput` naming
    ``parameter``."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InvalidInput(parameter, f"{value!r} is not a number", f"a finite number > 0 [{unit}]") from None
    if not math.isfinite(number) or number <= 0.0:
        raise InvalidInput(parameter, f"{number!r} is not a finite positive number", f"a finite number > 0 [{unit}]")
    if number > MAX_MAGNITUDE:
        raise InvalidInput(parameter, f"{number!r} is out of range", f"a number in (0, {MAX_MAGNITUDE:g}] [{unit}]")
    return number
