"""A library error as plain data (``kind``, ``parameter``, ``problem``, ``expected``, ``message`` and the numbers behind
it), as the service answers it."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from loopkin.errors import (
    InvalidInput,
    JointLimitExceeded,
    LoopkinError,
    SingularConfiguration,
    TrajectoryError,
    UnknownName,
    UnreachablePoint,
)

if TYPE_CHECKING:
    pass


def error_fields(error: LoopkinError) -> dict[str, Any]:
    """The parts of ``error`` as plain data: ``kind`` (the class), ``parameter``, ``problem``, ``expected`` (what
    would be valid, or what to do), ``message``; for a failure at one sample also ``sample``, ``t`` [s] and, where
    the error has them, ``arm``, ``quantity``, ``joint``, ``value`` and ``limit``."""
    out: dict[str, Any] = {"kind": type(error).__name__, "parameter": error.parameter}
    if isinstance(error, InvalidInput):
        out["problem"], out["expected"] = error.problem, error.valid
    elif isinstance(error, UnknownName):
        out["problem"] = f"unknown {error.parameter} {error.name!r}"
        out["expected"] = "one of: " + ", ".join(error.available)
        out["available"] = list(error.available)
    else:  # "<parameter>: <problem>; <what to do>"
        text = error.message
        if error.parameter and text.startswith(f"{error.parameter}: "):
            text = text[len(error.parameter) + 2 :]
        problem, _, hint = text.rpartition("; ")
        out["problem"], out["expected"] = (problem, hint) if problem else (text, None)
    if isinstance(error, TrajectoryError):
        out["sample"], out["t"] = error.sample, error.t
    if isinstance(error, JointLimitExceeded):
        out.update(arm=error.arm, quantity=error.quantity, joint=error.joint, value=error.value, limit=error.limit)
    elif isinstance(error, UnreachablePoint):
        out.update(
            arm=error.arm,
            quantity="distance outside the workspace",
            joint=None,
            value=error.distance,
            limit=0.0,
            point=list(error.point),
        )
    elif isinstance(error, SingularConfiguration):
        out.update(
            arm=error.arm, quantity="Jacobian condition number", joint=None, value=error.condition, limit=error.limit
        )
    elif isinstance(error, TrajectoryError) and hasattr(error, "arm"):
        out["arm"] = error.arm
    out["message"] = error.message
    return out
