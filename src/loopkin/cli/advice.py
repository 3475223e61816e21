"""A command that works, for a refusal: computed from ``loopkin fit`` on the user's own options, not a fixed string.

Where an arm's motion exceeds a joint limit, :func:`working_options` fits the fastest feasible speed with the same
options; where no speed is feasible because the acceleration jumps on a jerk-limited joint (an impulse in jerk), it
fits again with clothoid transitions (acceleration continuous). The speed it proposes is the fit's, rounded down to
three significant digits, and :func:`working_hint` checks it by solving before it proposes it.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from typing import Any

from loopkin.errors import LoopkinError


@dataclass(frozen=True)
class Working:
    """Options that make one arm's motion feasible: ``options`` (flag, value) pairs to add to the user's own,
    ``vmax`` [m/s] the speed proposed, ``fitted`` [m/s] the fastest feasible speed ``loopkin fit`` found there."""

    arm: str
    options: tuple[tuple[str, str], ...]
    vmax: float
    fitted: float

    def command(self, command: str) -> str:
        """``loopkin <command> --arm <arm> <options>``."""
        flags = " ".join(f"{flag} {value}" for flag, value in self.options)
        return f"loopkin {command} --arm {self.arm} {flags}"


def round_down(value: float, digits: int = 3) -> float:
    """``value`` > 0 rounded down to ``digits`` significant digits (0.14561 → 0.145).

    >>> round_down(0.1456172)
    0.145
    """
    scale = 10.0 ** (digits - 1 - math.floor(math.log10(value)))
    return math.floor(value * scale * (1 + 1e-12)) / scale


def _with(args: argparse.Namespace, **changes: Any) -> argparse.Namespace:
    return argparse.Namespace(**{**vars(args), **changes})


def working_options(args: argparse.Namespace, arm: str) -> Working | None:
    """Options that make ``arm``'s motion feasible with the user's other options ``args`` (the parsed plan and arm
    options of a command): the fitted speed, after clothoid transitions where jerk impulses forbid every speed.
    None when no such change is found (an unreachable point, a fit that finds no speed either)."""
    from loopkin import api
    from loopkin.cli.common import solve_request

    one = _with(args, arm=arm) if args.urdf is None else args  # fit and solve both take the arm options
    options: list[tuple[str, str]] = []
    (fit,) = api.fit(solve_request(one, validate=False))[:1]
    if not fit.feasible and fit.binding.impulse and solve_request(one).path.transition != "clothoid":
        one = _with(one, transition="clothoid")
        options.append(("--transition", "clothoid"))
        (fit,) = api.fit(solve_request(one, validate=False))[:1]
    if not fit.feasible or not fit.v_max > 0:
        return None
    v = round_down(fit.v_max)
    options.append(("--vmax", f"{v:g}"))
    return Working(arm=arm, options=tuple(options), vmax=v, fitted=float(fit.v_max))


def working_hint(command: str, args: argparse.Namespace, error: LoopkinError) -> str | None:
    """For a joint-limit refusal of one arm: "this works: `loopkin …`" with options checked by solving them, or None
    (another kind of error, or nothing found)."""
    from loopkin import api
    from loopkin.cli.common import solve_request

    arm = error.slower_arm
    if arm is None:  # not a limit a lower speed can cure
        return None
    try:
        working = working_options(args, arm)
        if working is None:
            return None
        changes = {"arm": arm, "vmax": working.vmax}
        if ("--transition", "clothoid") in working.options:
            changes["transition"] = "clothoid"
        result = api.solve(solve_request(_with(args, **changes)), keep_going=True)
    except LoopkinError:
        return None
    if result.failed or not result.passed:
        return None
    return (
        f"this works, your other options kept (loopkin fit: {working.fitted:.4g} m/s at most): "
        f"`{working.command(command)}`"
    )
