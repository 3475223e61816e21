"""Input validation at the API boundary: real, finite, right shape, in range. Each failure is an
:class:`~loopkin.errors.InvalidInput` naming the parameter.

Only real numbers pass: booleans (``True`` is not a speed), complex numbers (the imaginary part would be dropped),
strings and other objects are refused rather than converted.
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Callable
from typing import Any, ParamSpec, TypeVar

import numpy as np
from numpy.typing import NDArray

from loopkin.errors import InvalidInput

FloatArray = NDArray[np.float64]

_P = ParamSpec("_P")
_R = TypeVar("_R")

#: The largest coordinate or length loopkin accepts [m] (and speed [m/s]): far beyond any robot cell, far below
#: where squares and ninth powers of the plan overflow.
MAX_MAGNITUDE = 1e6

_REAL_KINDS = frozenset("iuf")  # numpy dtype kinds of real numbers: signed, unsigned, floating (not bool 'b')


def _describe(value: Any) -> str:
    """A short repr for messages (long arrays are cut)."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def as_real_array(parameter: str, value: Any, valid: str) -> FloatArray:
    """``value`` as a float array of any shape, if it holds real numbers only (no bool, complex, str, object);
    else :class:`InvalidInput` naming ``parameter`` and ``valid``. Finiteness and shape are the caller's."""
    if isinstance(value, (str, bytes)):
        raise InvalidInput(parameter, f"{_describe(value)} is text, not numeric", valid)
    try:
        array = np.asarray(value)
    except (TypeError, ValueError):  # ragged nesting, objects that refuse conversion
        raise InvalidInput(parameter, f"{_describe(value)} is not numeric", valid) from None
    if array.dtype.kind not in _REAL_KINDS:
        kind = {"b": "booleans", "c": "complex numbers", "U": "text", "S": "text"}.get(
            array.dtype.kind, "non-numeric values"
        )
        raise InvalidInput(parameter, f"{_describe(value)} holds {kind}", valid)
    return np.asarray(array, dtype=float)


def as_number(parameter: str, value: Any, unit: str) -> float:
    """``value`` as a finite real float [``unit``], or :class:`InvalidInput` naming ``parameter``."""
    valid = f"a finite number [{unit}]"
    number = as_real_array(parameter, value, valid)
    if number.shape != ():
        raise InvalidInput(parameter, f"got shape {number.shape}", valid)
    result = float(number)
    if not math.isfinite(result):
        raise InvalidInput(parameter, f"{result!r} is not finite", valid)
    return result


def as_positive(parameter: str, value: Any, unit: str) -> float:
    """Return ``value`` as a finite float in (0, :data:`MAX_MAGNITUDE`], or raise :class:`InvalidInput` naming
    ``parameter``."""
    valid = f"a finite number > 0 [{unit}]"
    number = as_real_array(parameter, value, valid)
    if number.shape != ():
        raise InvalidInput(parameter, f"got shape {number.shape}", valid)
    result = float(number)
    if not math.isfinite(result) or result <= 0.0:
        raise InvalidInput(parameter, f"{result!r} is not a finite positive number", valid)
    if result > MAX_MAGNITUDE:
        raise InvalidInput(parameter, f"{result!r} is out of range", f"a number in (0, {MAX_MAGNITUDE:g}] [{unit}]")
    return result


def as_points(parameter: str, value: Any, *, min_count: int = 1) -> FloatArray:
    """``value`` as ``(N, 3)`` finite points [m] within ±:data:`MAX_MAGNITUDE` (one point (3,) becomes (1, 3)),
    N ≥ ``min_count``; else :class:`InvalidInput` naming ``parameter``."""
    valid = f"an (N, 3) array of points x,y,z [m] with N ≥ {min_count}"
    points = as_real_array(parameter, value, valid)
    if points.shape == (3,):
        points = points[None, :]
    if points.ndim != 2 or points.shape[1] != 3 or points.shape[0] < min_count:
        raise InvalidInput(parameter, f"got shape {points.shape}", valid)
    if points.size and np.abs(points).max() <= MAX_MAGNITUDE:  # all finite and in range (NaN fails the test)
        return points
    bad = ~np.isfinite(points).all(axis=1)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise InvalidInput(parameter, f"point {k} {points[k].tolist()} is not finite", "finite coordinates [m]")
    far = np.abs(points).max(axis=1) > MAX_MAGNITUDE
    if far.any():
        k = int(np.flatnonzero(far)[0])
        raise InvalidInput(
            parameter, f"point {k} {points[k].tolist()} is out of range", f"coordinates within ±{MAX_MAGNITUDE:g} m"
        )
    return points


def as_point(parameter: str, value: Any) -> FloatArray:
    """Return ``value`` as a finite ``(3,)`` float array [m] within ±:data:`MAX_MAGNITUDE`, or raise
    :class:`InvalidInput` naming ``parameter``."""
    valid = "three numbers x,y,z [m]"
    point = as_real_array(parameter, value, valid)
    if point.shape != (3,):
        raise InvalidInput(parameter, f"got {point.size} value(s) with shape {point.shape}", valid)
    if not np.all(np.isfinite(point)):
        raise InvalidInput(parameter, f"{point.tolist()} is not finite", "three finite numbers x,y,z [m]")
    if np.abs(point).max() > MAX_MAGNITUDE:
        raise InvalidInput(parameter, f"{point.tolist()} is out of range", f"coordinates within ±{MAX_MAGNITUDE:g} m")
    return point


def as_times(parameter: str, value: Any, *, within: tuple[float, float] | None = None) -> FloatArray:
    """``value`` as a finite ``(N,)`` float array of times [s] (a scalar becomes (1,)), all inside ``within`` (lo,
    hi) when given; else :class:`InvalidInput` naming ``parameter``."""
    valid = (
        "a 1-D array of finite times [s]" if within is None else f"finite times in [{within[0]:.6g}, {within[1]:.6g}] s"
    )
    times = np.atleast_1d(as_real_array(parameter, value, valid))
    if times.ndim != 1:
        raise InvalidInput(parameter, f"times have shape {times.shape}", valid)
    if not np.all(np.isfinite(times)):
        raise InvalidInput(parameter, "some times are not finite", valid)
    if within is not None and times.size and (times.min() < within[0] or times.max() > within[1]):
        raise InvalidInput(parameter, "times outside the plan", valid)
    return times


def require_shape(parameter: str, array: Any, shape: tuple[int | None, ...]) -> None:
    """Raise :class:`InvalidInput` unless ``array`` has ``shape`` (``None`` matches any length on that axis).

    For the shape checks of the frozen dataclasses passed between stages."""
    actual = array.shape if isinstance(array, np.ndarray) else tuple(np.shape(array))
    if len(actual) != len(shape) or any(
        want is not None and got != want for got, want in zip(actual, shape, strict=True)
    ):
        expected = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
        raise InvalidInput(parameter, f"got shape {actual}", f"shape {expected}")


def renamed_keyword(old: str, new: str) -> Callable[[Callable[_P, _R]], Callable[_P, _R]]:
    """A decorator: the function also takes its keyword ``new`` under its old spelling ``old`` for one release,
    with a :class:`DeprecationWarning` naming ``new``; both at once is :class:`InvalidInput` naming ``new``.

    The signature (and so the documentation and type checking) shows ``new`` only.

    Examples
    --------
    >>> import warnings
    >>> @renamed_keyword("v_max", "vmax")
    ... def speed(*, vmax: float) -> float:
    ...     return vmax
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     speed(v_max=0.25), str(caught[0].message)
    (0.25, 'v_max= is now vmax= (the old spelling goes in the next release)')
    """

    def decorate(function: Callable[_P, _R]) -> Callable[_P, _R]:
        @functools.wraps(function)
        def wrapper(*args: _P.args, **kwargs: _P.kwargs) -> _R:
            if old in kwargs:
                if new in kwargs:
                    raise InvalidInput(new, f"given twice ({new} and its old name {old})", new)
                warnings.warn(
                    f"{old}= is now {new}= (the old spelling goes in the next release)",
                    DeprecationWarning,
                    stacklevel=2,
                )
                kwargs[new] = kwargs.pop(old)
            return function(*args, **kwargs)

        return wrapper

    return decorate
